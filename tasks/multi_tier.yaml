# yaml-language-server: $schema=../runs/task.schema.json
# 004 ch. 5: a peg through six loose, stacked layers, each with a hole at an unknown
# place, programmed as Fig. 5.10 codes it: two behaviours, SEARCH and MOVE, reused for
# every layer through the variable `layer`. SEARCH has the three substates of Fig. 5.5
# (boundary location, search initialisation, rectangular search); boundary location
# runs at most once, never on layer 1 (condition P), where the hole's position is known.
# A found hole records z0 = Z and advances `layer`; the next contacted layer checks it:
# the peg went down a layer (Z - z0 ≈ 11 mm) -> a fresh search of the next layer, else
# the hole was false -> layer-- and back to the suspended search, which continues where
# it stopped (Fig. 5.8). Holes aligned is seen from position alone (Fig. 5.9).
# z points up here (004's points down), so "went down" is z0 - z > 0.
name: multi-tier
robot: adeptone
controller:
  type: nac
  stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}
  damping:   {x: 300 N*s/m, y: 300 N*s/m, z: 600 N*s/m, rz: 2 N*m*s/rad}

scene:
  fixture: multi_tier            # scenes/multi_tier.py
  seed: 1
  params:
    layers: 6
    layer_thickness: 11 mm
    small_hole: 58 mm
    large_hole: 74 mm
    peg_diameter: 51 mm
    container_width: 190 mm
    container_depth: 200 mm
    max_hole_offset: 27.5 mm     # in its layer; with the 15 mm play: 004's 42.5 mm eccentricity
    min_eccentricity: 0 mm       # worst cases: lower holes at least this far off centre
    large_hole_fraction: 0.5     # chance a lower layer's hole is 74 mm rather than 58 mm
task_frame: {origin: [0.55 m, 0.25 m, 0.40 m]}   # container centre on the top layer: layer 1's hole
start: {x: 40 mm, y: 0 mm, z: 30 mm, rz: 0 deg}   # M1 lands on layer 1, beside its known hole

variables:
  layer: 1                       # the layer being searched (S_layer) or reached (M_layer)
  layers: {scene: layers}        # the stack as designed: `--set scene.params.layers=4`
  thickness: {scene: layer_thickness}
  z0: 0 mm                       # height at the last found hole
  located: false                 # boundary location done (it runs once)
  hole_x: 0 mm                   # the search starts here: layer 1's known hole, then
  hole_y: 0 mm                   #   the container's centre once located
  xmin: 0 mm
  xmax: 0 mm
  ymin: 0 mm
  ymax: 0 mm
  tops: []                       # memory of the heights where holes were found (§5.6)
  push_x: {robot: max_force.x}   # what the arm can push with across the search at the start
  push_y: {robot: max_force.y}   #   pose: AdeptOne 86 N and 53 N, Gen3 Lite 19.1 N and 18.6 N
  lead: 10 mm                    # the attractor's lead over a held peg the spring is sized for
                                 #   (it runs up to ~14 mm past one the holes above stop at ±16 mm)
  # the search's press, 20 N (004 §5.5.1: "kept at a minimum to avoid excessive frictional
  # forces ... which would affect the searching movement"), at most half of what the arm
  # can push across with (approach's entry): 20 N on the AdeptOne, 9.27 N on the Gen3 Lite.
  # There the sliding peg's friction (its tip on the searched layer, the layers above
  # dragged along by its shaft) leans it on the wrist the law holds with a spring: 2 deg
  # at 14.8 N (seed 602), its low edge 0.35 mm under the searched layer's top over the
  # hole, where it meets the hole's wall and drags the layer out of the peg's reach
  # (seeds 130, 602). A real catch, not MuJoCo's: 0.016 mm deep at both ccd tolerances.
  press: 20 N

detectors:
  contacted_layer: {signal: fz, above: 25 N, hold: 10 ms}        # MOVE presses 30 N
  # found hole: the SEARCH press falls away, or the peg sinks: dragged against the
  # walls of the holes above, a peg that has found its hole can slide down on friction
  # with the force never dropping cleanly (seen on seeds 5 and 6)
  # The press "drops to zero" (004 §5.5.2), yet with nothing under it the sinking peg still
  # feels the holes above drag on its shaft, and that drag is not a share of the press
  # (2.0 N under the Gen3 Lite's 9.27 N, seed 4): the edge falls from most of the press
  # to 3 N whatever the press. At 3 * press / 20 (1.39 N there) a peg sinking as the
  # search initialisation ended went unseen into the rectangular search, whose `sank`
  # counts from its own entry: z0 5.6 mm low, the next layer read as a false found hole.
  force_dropped:   {edge: fz, falls_from: 0.75 * press, to: 3 N, hold: 20 ms}  # 15 N, 3 N
  sank:            {change: z, from: entry, by: -3 mm}
  found_hole:      {any: [force_dropped, sank]}
  holes_aligned:   {signal: z0 - z, above: thickness + 2 mm}      # position alone
  # a wall across the sweep; an edge, so the wall the peg just left does not count
  wall_x:          {edge: abs(fx), rises_from: 5 N, to: 15 N, hold: 10 ms}
  wall_y:          {edge: abs(fy), rises_from: 5 N, to: 15 N, hold: 10 ms}
  too_long:        {after: 300 s}

behaviours:
  move_down:  {skill: press, params: {axis: z, force: -30 N}}
  wall_sweep: {skill: sweep, params: {direction: +x, speed: 20 mm/s, distance: 200 mm}}

initial: approach
states:
  approach:                      # M1: only contacted layer is possible
    entry: ["press = min(press, 0.5 * min(push_x, push_y))"]
    behaviour: move_down
    transitions:
      - {on: contacted_layer, to: search}
      - {on: too_long, to: fault}

  search:                        # SEARCH(layer)
    initial:
      - {if: layer > 1 and not located, to: boundary_location}     # condition P
      - {to: search_initialisation}
    transitions:
      - {on: too_long, to: fault}
    states:
      boundary_location:         # drag to each wall in turn; no downward force
        initial: to_xmax
        states:
          to_xmax:
            behaviour: {use: wall_sweep, params: {direction: +x}}
            transitions:
              - {on: wall_x, do: [xmax = x], to: to_xmin}
              - {on: done, to: fault}
          to_xmin:
            behaviour: {use: wall_sweep, params: {direction: -x}}
            transitions:
              - {on: wall_x, do: [xmin = x], to: to_ymax}
              - {on: done, to: fault}
          to_ymax:
            behaviour: {use: wall_sweep, params: {direction: +y}}
            transitions:
              - {on: wall_y, do: [ymax = y], to: to_ymin}
              - {on: done, to: fault}
          to_ymin:
            behaviour: {use: wall_sweep, params: {direction: -y}}
            transitions:
              - on: wall_y
                do: [ymin = y, located = true, hole_x = (xmin + xmax) / 2, hole_y = (ymin + ymax) / 2]
                to: search_initialisation
              - {on: done, to: fault}
      search_initialisation:     # lead the peg to where the search starts, pressing
        behaviour:
          skill: goto
          params: {x: hole_x, y: hole_y, speed: 10 mm/s}
          force: {z: -press}
        transitions:
          - {on: found_hole, do: [z0 = z, layer += 1, "tops = tops + [z]"], to: move}
          - {on: done, to: rectangular_search}
      rectangular_search:        # Fig. 5.6
        behaviour:
          skill: rect_search
          params: {step: 6 mm, speed: 25 mm/s, max_half_side: 30 mm}   # step < 2 x 3.5 mm clearance
          force: {z: -press}
          # stiff, for less lag behind the attractor at the turns; but where the holes above
          # stop the peg the spring asks stiffness x lead, and an arm asked more than it has
          # gives way on every axis, the press too (false found holes, dragged layers):
          # at most 80 % of what the arm can push with. Exactly 4000 N/m on the AdeptOne.
          stiffness: {x: "min(4000 N/m, 0.8 * push_x / lead)", y: "min(4000 N/m, 0.8 * push_y / lead)"}
        transitions:
          - {on: found_hole, do: [z0 = z, layer += 1, "tops = tops + [z]"], to: move}
          - {on: done, to: fault}        # searched the whole container: no hole

  move:                          # MOVE(layer)
    behaviour: move_down
    transitions:
      - {on: contacted_layer, if: layer > layers and z0 - z > 6 mm, to: accept}
      - on: contacted_layer                         # true found hole: search the next layer
        if: layer <= layers and z0 - z > 6 mm
        do: [reset(search)]
        to: search
      - on: contacted_layer                         # false found hole: back where it was
        if: z0 - z <= 6 mm
        do: [layer -= 1]
        to: search
        resume: true
      - {on: holes_aligned, do: [z0 = z0 - thickness, layer += 1], to: move}
      - {on: too_long, to: fault}

  accept: {final: true}
  fault: {final: true}

scenarios:
  # Layouts are random but always assemblable (scenes/multi_tier.py draws until every
  # lower hole is in reach of the peg through the holes above). `chamfer sweep
  # tasks/multi_tier.yaml --trials 20`: 20/20 accept, mean 24.8 s (σ 5.6), peak 53 N.
  # Seeds 5 and 6 failed before `sank` joined `found_hole`: kept as regressions.
  # `chamfer test tasks/multi_tier.yaml --robot kinova`: the kinova values where a value
  # is given per robot (bounds about 1.5x that robot's slowest seed).
  - name: nominal
    seeds: [1, 2, 5, 6]
    # The nominal seeds take four paths on the AdeptOne (they differ in which layers the
    # peg drops through one after another and which holes the search's initialisation
    # already finds): each seed is held to its own whole path, traced on its seed
    # (`chamfer run tasks/multi_tier.yaml --scenario nominal --seed N --json`). The
    # Kinova's four seeds take four paths of their own, none its AdeptOne seed's, traced
    # with the search's lighter press (9.27 N; the layer-1 hole found as the search
    # initialisation leads the peg to it) and the found-hole edge's 3 N, with `python
    # bench/event_trace.py record DIR --tasks tasks/multi_tier.yaml --robot kinova
    # --scenario nominal` and `python bench/event_trace.py paths DIR --robot kinova`.
    expect: {outcome: accept, time_below: {adeptone: 48 s, kinova: 42 s}, peak_force_below: 80 N,
             visited: [approach, search, search.search_initialisation, move,
                       search.boundary_location, move, accept],
             paths: {adeptone: {
               1: [approach, search, search.search_initialisation, search.rectangular_search,
                   move, search, search.boundary_location, search.boundary_location.to_xmax,
                   search.boundary_location.to_xmin, search.boundary_location.to_ymax,
                   search.boundary_location.to_ymin, search.search_initialisation,
                   search.rectangular_search, move, move, search, search.search_initialisation,
                   search.rectangular_search, move, search, search.search_initialisation,
                   search.rectangular_search, move, move, accept],
               2: [approach, search, search.search_initialisation, search.rectangular_search,
                   move, move, search, search.boundary_location, search.boundary_location.to_xmax,
                   search.boundary_location.to_xmin, search.boundary_location.to_ymax,
                   search.boundary_location.to_ymin, search.search_initialisation,
                   search.rectangular_search, move, search, search.search_initialisation, move,
                   move, search, search.search_initialisation, search.rectangular_search, move,
                   accept],
               5: [approach, search, search.search_initialisation, search.rectangular_search,
                   move, search, search.boundary_location, search.boundary_location.to_xmax,
                   search.boundary_location.to_xmin, search.boundary_location.to_ymax,
                   search.boundary_location.to_ymin, search.search_initialisation,
                   search.rectangular_search, move, search, search.search_initialisation,
                   search.rectangular_search, move, search, search.search_initialisation,
                   search.rectangular_search, move, search, search.search_initialisation,
                   search.rectangular_search, move, search, search.search_initialisation,
                   search.rectangular_search, move, accept],
               6: [approach, search, search.search_initialisation, search.rectangular_search,
                   move, search, search.boundary_location, search.boundary_location.to_xmax,
                   search.boundary_location.to_xmin, search.boundary_location.to_ymax,
                   search.boundary_location.to_ymin, search.search_initialisation,
                   search.rectangular_search, move, move, search, search.search_initialisation,
                   move, search, search.search_initialisation, search.rectangular_search, move,
                   search, search.search_initialisation, search.rectangular_search, move, accept]},
             kinova: {
               1: [approach, search, search.search_initialisation, move, search,
                   search.boundary_location, search.boundary_location.to_xmax,
                   search.boundary_location.to_xmin, search.boundary_location.to_ymax,
                   search.boundary_location.to_ymin, search.search_initialisation,
                   search.rectangular_search, move, search, search.search_initialisation, move,
                   search, search.search_initialisation, search.rectangular_search, move, search,
                   search.search_initialisation, search.rectangular_search, move, move, accept],
               2: [approach, search, search.search_initialisation, move, move, search,
                   search.boundary_location, search.boundary_location.to_xmax,
                   search.boundary_location.to_xmin, search.boundary_location.to_ymax,
                   search.boundary_location.to_ymin, search.search_initialisation,
                   search.rectangular_search, move, search, search.search_initialisation, move,
                   move, search, search.search_initialisation, search.rectangular_search, move,
                   accept],
               5: [approach, search, search.search_initialisation, move, search,
                   search.boundary_location, search.boundary_location.to_xmax,
                   search.boundary_location.to_xmin, search.boundary_location.to_ymax,
                   search.boundary_location.to_ymin, search.search_initialisation,
                   search.rectangular_search, move, search, search.search_initialisation, move,
                   search, search.search_initialisation, search.rectangular_search, move, search,
                   search.search_initialisation, search.rectangular_search, move, search,
                   search.search_initialisation, search.rectangular_search, move, accept],
               6: [approach, search, search.search_initialisation, move, search,
                   search.boundary_location, search.boundary_location.to_xmax,
                   search.boundary_location.to_xmin, search.boundary_location.to_ymax,
                   search.boundary_location.to_ymin, search.search_initialisation,
                   search.rectangular_search, move, move, search, search.search_initialisation,
                   move, search, search.search_initialisation, search.rectangular_search, move,
                   search, search.search_initialisation, search.rectangular_search, move, accept]}}}
  - name: worst-case eccentricity   # every lower hole 12-22 mm off the container's centre
    seeds: [4, 7]
    params: {min_eccentricity: 12 mm}
    expect: {outcome: accept, time_below: {adeptone: 52 s, kinova: 48 s}, peak_force_below: 80 N,
             visited: [approach, search, move, search.boundary_location, move, accept]}
  # 004 Fig. 5.11: a dropout mid-search of layer 2. The next contact is too high, so
  # layer -= 1 and the suspended search resumes (search -> rectangular_search, without
  # search_initialisation: the one step a nominal run of seed 1 does not take). Blind for
  # 80 ms, NAC presses on towards its 20 N and the layer meets it with 84 N (seed 1).
  # The AdeptOne's whole path, each layer's in turn; the Kinova's is not traced.
  - name: false found hole
    seeds: [1]
    inject: [{at: 14 s, for: 80 ms, signal: fz, value: 0 N}]
    expect: {outcome: accept, time_below: 32 s, peak_force_below: 120 N,
             visited: {adeptone: [approach, search, search_initialisation, rectangular_search, move,
                                  search, boundary_location, to_xmax, to_xmin, to_ymax, to_ymin,
                                  search_initialisation, rectangular_search, move,
                                  search, rectangular_search, move, move,
                                  search, search_initialisation, rectangular_search, move,
                                  search, search_initialisation, rectangular_search, move, move, accept],
                       kinova: [search.rectangular_search, move, search.rectangular_search, move, accept]},
             exact: {adeptone: true, kinova: false}}
  - name: hole too tight            # layer 1's hole 0.2 mm over the peg: it jams on the rim
    seeds: [1]                      # the search runs out and the program faults
    params: {small_hole: 51.2 mm, large_hole_fraction: 0, layers: 2}
    expect: {outcome: fault, time_below: 47 s, peak_force_below: 80 N, events: [done],
             visited: {adeptone: [approach, search, search_initialisation, rectangular_search, fault],
                       kinova: [approach, search, search.rectangular_search, fault]},
             exact: {adeptone: true, kinova: false}}
