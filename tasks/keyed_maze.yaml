# yaml-language-server: $schema=../runs/task.schema.json
# 004 §5.6: a keyed peg through a maze of loose layers of three kinds: C (74 mm circle),
# SS (58 mm circle, one small slot: 5° of turn), DS (58 mm circle, two opposing 90° slots),
# in an order the program does not know, C on top and at the bottom, slots along x.
# The multi-tier program (Fig. 5.10: SEARCH and MOVE reused through `layer`, found hole
# records z0 and is checked by the next contact, holes aligned from position) gains:
#  - layer identification: on each new layer the key sits inside the layer just passed;
#    turning it until it is stopped (a torque against the turn) measures the free turn: about 5° in
#    an SS slot, about 65° in a DS slot, unbounded in a C. Its middle is the slot's
#    direction.
#  - memory: `seen` lists the kinds identified, top down; `above`, `heading`, `amp` are
#    what the search of the next layer needs from it.
#  - rotational search: the key sweeps a band about `heading` while the peg walks a
#    rectangular search in x-y; below a C both bands, about 0° and 180°, are tried.
#  - backtracking: below a DS the key can only turn within the slot it came down; when
#    that band holds no slot (an SS facing the other way), the peg goes back up into
#    the C above, turns half a turn and comes down the DS's other slot.
# z points up (004's points down): "went down" is z0 - z > 0.
name: keyed-maze
robot: adeptone
controller:
  type: nac
  stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}
  damping:   {x: 300 N*s/m, y: 300 N*s/m, z: 600 N*s/m, rz: 2 N*m*s/rad}

scene:
  fixture: keyed_maze            # scenes/keyed_maze.py
  seed: 1
  params:
    layer_thickness: 11 mm
    small_hole: 58 mm
    large_hole: 74 mm
    peg_diameter: 51 mm
    key_width: 13 mm
    key_thickness: 9 mm
    slot_tolerance: 5 deg
    double_slot_width: 90 deg
    layer_code: 0                # 0: the order from the seed (scenarios fix one)
    jammed_layer: 0
    layers: 0                    # 0: as many as the maze has (its counts or layer_code)
task_frame: {origin: [0.55 m, 0.25 m, 0.40 m]}   # container centre on the top layer: layer 1's hole
start: {x: 40 mm, y: 0 mm, z: 30 mm, rz: 0 deg}   # lands on layer 1 beside its known hole, key along +x

variables:
  layer: 1                       # the layer being searched (S_layer) or reached (M_layer)
  layers: {scene: layers}       # how many the maze has (its counts or layer_code)
  thickness: 11 mm
  z0: 0 mm                       # height at the last found hole
  zl: 0 mm                       # height where the peg met the layer being searched
  zb: 0 mm                       # height where a backtrack began
  sx: 0 mm                       # where the peg met this layer (x-y)
  sy: 0 mm
  cx: 0 mm                       # where the searches start: the container's nominal centre
  cy: 0 mm                       #   (the task frame's origin), near which the holes lie
  seen: []                       # memory: kinds of the layers identified, top down
  above: free                    # kind of the layer the key is in: free, C, SS, DS
  identified: true               # the layer the key is in is known (layer 1: nothing above)
  flipped: false                 # backtracked already on this layer
  fell: false                    # the peg fell past a layer since its last contact
  heading: 0 deg                 # centre of the rotational search's band
  amp: 12 deg                    #   and its half-width
  rz_hi: 0 deg                   # where the key was stopped turning up
  reach: 10 mm                   # x-y search: half side of the rectangle
  key_turn: 70 deg               # a turn this far unstopped: a C (a DS slot allows ~65°)
  dir: 1                         # identification turns this way first (+1 up, -1 down)
  turn: 180 deg                  # the backtrack's half turn, +-180 deg: where the wrist has room
  push: {robot: max_force.z.down}  # what the arm can press down with at the start pose
  lift: {robot: max_force.z.up}    #   and lift with (a small arm's shoulder holds it up)
  room_up: {robot: rz_range.up}    # the wrist's turn each way from the start pose: the
  room_down: {robot: rz_range.down}  #   backtrack's half turn and re-entry band fit inside

detectors:
  contacted_layer: {signal: fz, above: 25 N, hold: 10 ms}        # MOVE presses 30 N
  force_dropped:   {edge: fz, falls_from: 15 N, to: 3 N, hold: 20 ms}
  sank:            {change: z, from: entry, by: -3 mm}
  found_hole:      {any: [force_dropped, sank]}
  holes_aligned:   {signal: z0 - z, above: thickness + 2 mm}      # position alone
  # the key stopped by a slot's wall: the torque against the turn rises (signed, so the
  # torque left from the stop the other way does not count)
  stopped_up:      {signal: dir * tz, below: -0.8 N*m, hold: 10 ms}
  stopped_down:    {signal: dir * tz, above: 0.8 N*m, hold: 10 ms}
  lifted:          {change: z, from: entry, by: thickness + 2 mm}
  # down the DS's other slot the key may line up with the layer below's slot too (the SS
  # that sent it back): the peg falls past it, half a layer or more under zb, position alone
  passed_below:    {signal: zb - z, above: thickness / 2}
  too_long:        {after: 240 s}

behaviours:
  move_down: {skill: press, params: {axis: z, force: "-min(30 N, 0.8 * push)"}}   # 20 % in hand
  turn:      {skill: rotational_search, params: {heading: rz + dir * key_turn, rate: 60 deg/s}, force: {z: -20 N}}
  band:
    skill: rotational_search
    params: {heading: heading, amplitude: amp, rate: 90 deg/s, step: 4 mm, speed: 8 mm/s,
             max_half_side: reach}
    force: {z: -20 N}
    stiffness: {x: 4000 N/m, y: 4000 N/m}
  resweep:                       # the backtrack's sweep over the DS's other slot
    skill: rotational_search
    params: {heading: heading + turn, amplitude: "clip(0.85 * max(room_up, room_down) - 180 deg, 0 deg, 30 deg)",
             rate: 60 deg/s, sweeps: 3}   # 15 % of the wrist's room to spare
    force: {z: -20 N}

initial: approach
states:
  approach:
    behaviour: move_down
    transitions:
      - {on: contacted_layer, do: [zl = z], to: search}
      - {on: too_long, to: fault}

  search:                        # SEARCH(layer)
    initial:
      - {if: layer == 1, to: known_hole}
      - {if: not identified, to: identify}
      - {to: band_a}
    transitions:
      - {on: too_long, to: fault}
    states:
      known_hole:                # S1: the top layer's hole is known (004 §5.5.1)
        behaviour:
          skill: goto
          params: {x: 0 mm, y: 0 mm, speed: 10 mm/s}
          force: {z: -20 N}
        transitions:
          - {on: found_hole, do: [z0 = z, layer += 1], to: move}
          - {on: done, to: band_a}
      identify:                  # which kind of layer is the key in?
        initial: turn_up
        # turn first the way the wrist has more room (rz_room_up/down: its turn left each
        # way to its joint limit; the AdeptOne's ±277° j4 has equal room at rz = 62°, the
        # Gen3 Lite's ±149° joint 6 at 83°): half its range or more, past key_turn
        entry: ["dir = 1 - 2 * clip((rz_room_down - rz_room_up) / (1 deg), 0, 1)"]
        states:
          turn_up:
            behaviour: turn
            transitions:
              - {on: found_hole, do: [z0 = z, layer += 1, "seen = seen + ['?']"], to: move}   # the
                                                   # turn found the slot below: the key dropped in
              - {on: stopped_up, do: [rz_hi = rz], to: turn_down}
              - on: done                                   # never stopped: a C
                do: [above = 'C', "seen = seen + ['C']", identified = true, heading = 0 deg, amp = 12 deg]
                to: centre
          turn_down:
            # back the other way, at most to 2° short of the wrist's limit that way (the
            # supervisor faults 1.5° short of it on the Gen3 Lite; the key, overdamped,
            # never passes its attractor), and held there a moment (a 0.5° band swept
            # three times, 0.1 s) so that a wall near the limit still raises the torque
            # the stop needs (0.8 N·m: 7° of the Gen3 Lite's 6.6 N·m/rad wrist). A slotted
            # layer stops the key within about 90° of rz_hi, the loose layer turned with
            # it, so a turn that runs out of room is no kind we know (done: fault below),
            # not a turn into the wrist's stop
            behaviour:
              use: turn
              params: {heading: "rz + clip(-dir * 2 * key_turn, min(0 deg, 2.5 deg - rz_room_down),
                                           max(0 deg, rz_room_up - 2.5 deg))",
                       amplitude: 0.5 deg, sweeps: 3}
            transitions:
              - {on: found_hole, do: [z0 = z, layer += 1, "seen = seen + ['?']"], to: move}
              - on: stopped_down
                if: dir * (rz_hi - rz) < 25 deg
                # the stops turn the loose layer a little: the free turn measures ~5-20 deg,
                # and the slot below lies somewhere in it
                do: [above = 'SS', "seen = seen + ['SS']", identified = true,
                     heading = (rz_hi + rz) / 2, "amp = max(4 deg, abs(rz_hi - rz) / 2)"]
                to: centre
              - on: stopped_down
                if: dir * (rz_hi - rz) >= 25 deg
                do: [above = 'DS', "seen = seen + ['DS']", identified = true,
                     heading = (rz_hi + rz) / 2, amp = 15 deg]
                to: centre
              - {on: done, to: fault}                      # stopped one way only: no kind we know
      centre:                    # to where the searches start
        behaviour:
          skill: goto
          params: {x: cx, y: cy, speed: 15 mm/s}
          force: {z: -20 N}
        transitions:
          - {on: found_hole, do: [z0 = z, layer += 1], to: move}
          - {on: done, to: band_a}
      band_a:                    # rotational search about heading
        behaviour: band
        transitions:
          - {on: found_hole, do: [z0 = z, layer += 1], to: move}
          - {on: done, if: above == 'C' or above == 'free', to: recentre}
          # the half turn goes the way the wrist has room for it (and the sweep after it)
          - {on: done, if: above == 'DS' and not flipped and rz_room_up >= rz_room_down, do: [turn = 180 deg], to: backtrack}
          - {on: done, if: above == 'DS' and not flipped and rz_room_up < rz_room_down, do: [turn = -180 deg], to: backtrack}
          - {on: done, if: above == 'SS' or above == 'DS' and flipped, to: fault}
      recentre:                  # back to where the searches start
        behaviour:
          skill: goto
          params: {x: cx, y: cy, speed: 15 mm/s}
          force: {z: -20 N}
        transitions:
          - {on: found_hole, do: [z0 = z, layer += 1], to: move}
          - {on: done, to: band_b}
      band_b:                    # below a C: the other direction
        behaviour: {use: band, params: {heading: heading + 180 deg}}
        transitions:
          - {on: found_hole, do: [z0 = z, layer += 1], to: move}
          - {on: done, to: fault}

  backtrack:                     # up into the C above the DS, half a turn (band_a sets
    initial: back                # turn), down its other slot
    # The way back is about position, not compliance: the loose DS stays where the peg
    # left it, and each state starts its attractor where the tool is, so a soft x-y
    # spring adds up every state's error on the way back (a sensorless arm's model error,
    # a few newtons: 4 mm at 2000 N/m, off the DS's 3.5 mm clearance).
    behaviour: {stiffness: {x: 8000 N/m, y: 8000 N/m}}
    transitions:
      - {on: too_long, to: fault}
    states:
      back:                      # to where the peg met this layer
        behaviour:
          skill: goto
          params: {x: sx, y: sy, speed: 10 mm/s}
          force: {z: -20 N}
        transitions:
          - {on: done, do: [zb = z], to: lift}
      lift:
        behaviour: {skill: press, params: {axis: z, force: "min(20 N, 0.8 * lift)"}}
        transitions:
          - {on: lifted, to: half_turn}
      half_turn:
        behaviour: {skill: rotational_search, params: {heading: heading + turn, rate: 60 deg/s}}
        transitions:
          - {on: done, to: redescend}
      redescend:
        behaviour: move_down
        transitions:
          - on: contacted_layer
            if: z - zb < 3 mm                              # back on the layer below the DS
            do: [flipped = true, heading = heading + turn, reset(search)]
            to: search
          - {on: contacted_layer, if: z - zb >= 3 mm, to: reenter}  # on the DS: key beside its slot
          # past the layer below as well: that layer's hole was found at zb (as holes_aligned)
          - {on: passed_below, do: [z0 = zb, layer += 1, "seen = seen + ['?']", fell = true], to: move}
      reenter:                   # sweep the key over the DS's other slot until it drops in
        behaviour: resweep
        transitions:
          - {on: found_hole, to: redescend}
          - {on: done, to: rewalk}
      rewalk:                    # the same sweep over a small x-y rectangle: the loose DS,
        # dragged by the peg in the layer below and back, can lie up to its clearance
        # (3.5 mm) off where the peg left it
        behaviour:
          use: resweep
          params: {rate: 90 deg/s, step: 2 mm, speed: 6 mm/s, max_half_side: reach}
        transitions:
          - {on: found_hole, to: redescend}
          - {on: done, to: fault}                          # the DS would not take the key

  move:                          # MOVE(layer)
    behaviour: move_down
    transitions:
      # 004 Fig. 5.11: a contact within 6 mm of the layer the peg met (zl) is a false found
      # hole. Not within 6 mm of z0: a found hole's z0 is where it fired, up to 6 mm below
      # the layer's top when the peg was already sinking, so the next layer (or the floor)
      # may lie less than 6 mm under it. After a fall past a layer by position
      # (holes_aligned) a contact is never a false found hole.
      - {on: contacted_layer, if: layer > layers and (zl - z > 6 mm or fell), to: accept}
      - on: contacted_layer                         # true found hole: the next layer
        if: layer <= layers and (zl - z > 6 mm or fell)
        do: [reset(search), identified = false, flipped = false, sx = x, sy = y, zl = z, fell = false]
        to: search
      - on: contacted_layer                         # false found hole: back where it was
        if: zl - z <= 6 mm and not fell
        do: [layer -= 1]
        to: search
        resume: true
      - {on: holes_aligned, do: [z0 = z0 - thickness, layer += 1, "seen = seen + ['?']", fell = true], to: move}
      - {on: too_long, to: fault}

  accept: {final: true}
  fault: {final: true}

scenarios:
  # Orders are random but always passable (scenes/keyed_maze.py); `layer_code` fixes one
  # (digits top down: 1 C, 2 DS, 3 SS +x, 4 SS -x).
  # `chamfer test tasks/keyed_maze.yaml --robot kinova`: the kinova values where a value
  # is given per robot (bounds about 1.5x that robot's slowest seed).
  - name: nominal
    seeds: [3, 5]
    # The two nominal seeds take two paths on the AdeptOne (seed 3 backtracks once, seed 5
    # does not): each is held to its own whole path, traced on its seed (`chamfer run
    # tasks/keyed_maze.yaml --scenario nominal --seed N --json`). On the Kinova seed 3
    # backtracks once too (then falls past a layer by position and identifies the one
    # below), seed 5 does not; both robots traced with the key's rounded edges
    # (`python bench/event_trace.py record DIR --tasks tasks/keyed_maze.yaml [--robot kinova
    # --scenario nominal]`, then `python bench/event_trace.py paths DIR --robot ROBOT`).
    expect: {outcome: accept, time_below: {adeptone: 49 s, kinova: 65 s}, peak_force_below: 80 N,
             visited: [approach, search.known_hole, move, search.identify.turn_up, search.band_a, move, accept],
             paths: {adeptone: {
               3: [approach, search, search.known_hole, search.band_a, move, move, search,
                   search.identify, search.identify.turn_up, search.identify.turn_down,
                   search.centre, search.band_a, backtrack, backtrack.back, backtrack.lift,
                   backtrack.half_turn, backtrack.redescend, backtrack.reenter,
                   backtrack.redescend, search, search.band_a, move, search, search.identify,
                   search.identify.turn_up, search.identify.turn_down, search.centre,
                   search.band_a, move, search, search.identify, search.identify.turn_up,
                   search.identify.turn_down, move, move, accept],
               5: [approach, search, search.known_hole, search.band_a, move, search,
                   search.identify, search.identify.turn_up, search.centre, search.band_a,
                   move, move, move, search, search.identify, search.identify.turn_up,
                   search.identify.turn_down, move, move, accept]},
             kinova: {
               3: [approach, search, search.known_hole, search.band_a, move, search,
                   search.identify, search.identify.turn_up, search.centre, search.band_a,
                   move, search, search.identify, search.identify.turn_up,
                   search.identify.turn_down, search.centre, search.band_a, backtrack,
                   backtrack.back, backtrack.lift, backtrack.half_turn, backtrack.redescend,
                   backtrack.reenter, backtrack.redescend, move, move, search,
                   search.identify, search.identify.turn_up, search.identify.turn_down,
                   search.centre, search.band_a, move, move, accept],
               5: [approach, search, search.known_hole, search.band_a, move, search,
                   search.identify, search.identify.turn_up, search.centre, search.band_a,
                   move, move, move, search, search.identify, search.identify.turn_up, move,
                   move, accept]}}}
  - name: worst-case order          # C DS SS- C SS- C: the DS is entered by its +x slot,
    seeds: [1]                      # the SS- below needs the other: back to where the
    params: {layer_code: 124141}    # search began, up into the C, half a turn, down again
    expect: {outcome: accept, time_below: 82 s, peak_force_below: 80 N,
             visited: {adeptone: [approach, search, known_hole, band_a, move, move, search,
                                  identify, turn_up, turn_down, centre, band_a, backtrack,
                                  back, lift, half_turn, redescend, reenter, redescend,
                                  search, band_a, move, search, identify, turn_up, turn_down,
                                  centre, band_a, move, search, identify, turn_up, centre,
                                  band_a, recentre, band_b, move, move, accept],
                       kinova: [search.identify.turn_down, search.band_a, backtrack.back, backtrack.lift,
                                backtrack.half_turn, backtrack.redescend, search.band_a, move, accept]},
             exact: {adeptone: true, kinova: false},
             events: [stopped_up, stopped_down, lifted]}
  - name: both bands                # C SS+ C SS- DS C: below the second C the key still
    seeds: [2]                      # points along +x; the band about 0° runs out, the one
    params: {layer_code: 131421}    # about 180° finds the SS-
    expect: {outcome: accept, time_below: 55 s, peak_force_below: 80 N,
             visited: {adeptone: [approach, search, known_hole, band_a, move, search,
                                  identify, turn_up, centre, band_a, move, search, identify,
                                  turn_up, turn_down, centre, band_a, move, search, identify,
                                  turn_up, centre, band_a, recentre, band_b, move, move, move,
                                  accept],
                       kinova: [search.identify.turn_up, search.band_a, search.recentre, search.band_b,
                                move, accept]},
             exact: {adeptone: true, kinova: false}}
  - name: false found hole          # 004 Fig. 5.11: a -25 N spike on fz mid-search fires
    seeds: [5]                      # found hole; the next contact is near z0, so the hole
    inject: [{at: 9 s, for: 60 ms, signal: fz, add: -25 N}]   # was false: layer-- and the
    expect: {outcome: accept, time_below: {adeptone: 18 s, kinova: 16 s},  # band resumes
             peak_force_below: 80 N,
             visited: {adeptone: [approach, search, known_hole, band_a, move,
                                  search, identify, turn_up, centre, band_a, move,
                                  search, band_a, move,      # layer--: the band resumes
                                  move, move, search, identify, turn_up, turn_down, move, move,
                                  accept],
                       kinova: [search.band_a, move, search.band_a, move, accept]},
             exact: {adeptone: true, kinova: false}}
  - name: jammed layer              # layer 2's slot narrower than the key: both bands run
    seeds: [1]                      # out, the program faults, the peg held still
    params: {layer_code: 131241, jammed_layer: 2}
    expect: {outcome: fault, time_below: 64 s, peak_force_below: 80 N,
             visited: {adeptone: [approach, search, known_hole, band_a, move, search,
                                  identify, turn_up, centre, band_a, recentre, band_b, fault],
                       kinova: [search.identify.turn_up, search.band_a, search.recentre, search.band_b,
                                fault]},
             exact: {adeptone: true, kinova: false}}
