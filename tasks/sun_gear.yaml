# yaml-language-server: $schema=../runs/task.schema.json
# 004 §4.4: a helical sun gear into three planets held by their confining ring, on a
# simulated AdeptOne. The planets' rotation is unknown (up to a full tooth pitch) and
# they float radially; the sun must find the phase, then go in turning with its helix.
# The strategy is 004's: a light downward force while hunting in z rotation, +1 tooth
# pitch then -2 pitches, repeated; when a forward (+rz) turn brings a descent in z, stop
# hunting and finish with rotation coordinated with descent; light forces and
# reversals clear jams. Inserted is seen from the height alone.
# z points up here (004's points down), so 004's "clockwise" is +rz and "went down"
# is z0 - z > 0.
name: sun-gear
robot: adeptone
controller:
  type: nac                  # nac | implicit
  stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}
  damping:   {x: 300 N*s/m, y: 300 N*s/m, z: 600 N*s/m, rz: 2 N*m*s/rad}

scene:
  fixture: sun_gear          # scenes/sun_gear.py
  seed: 1
  params:
    sun_teeth: 15
    planet_teeth: 15
    module: 2.5 mm
    helix_angle: 15 deg
    backlash: 0.8 mm
    radial_play: 0.3 mm
    position_uncertainty: 0.5 mm
    confining_ring: 1
    burr: 0 mm               # planet 0 made too thick (the jammed scenario)
    phase_fraction: -1       # -1: the planets' phase drawn from the seed (scenarios fix it)
    radial_fraction: -2      # -2: each planet's radial float drawn from the seed
    tooth_pitch: 0 deg       # 0: derived, 360 deg / sun_teeth
    turn_per_mm: 0 deg       # 0: derived, the helix's turn per mm of descent

task_frame: {origin: [0.55 m, 0.25 m, 0.40 m]}   # nominal gear centre, top of the planets
start: {x: 0 mm, y: 0 mm, z: 6 mm, rz: 0 deg}

variables:
  z0: 0 mm                   # height of the sun's bottom when it met the planets
  pitch: {scene: tooth_pitch}  # the design's (360 deg / sun teeth)
  lead: {scene: turn_per_mm}   # the helix turns the sun this much per mm of descent
  wrist: {robot: rz_range.down}  # the hunt drifts to -rz: the wrist's room that way
  depth: 8 mm                # the sun's bottom this far below the planets' top, sensed: in
                             # (the fixture's truth asks 7.5 mm of its 10 mm face in mesh)
  engage: 1.5 mm             # a forward turn that brings this much descent: meshed
  jams: 0

detectors:
  contact:   {signal: fz, above: 6 N, hold: 20 ms}
  meshed:    {signal: z0 - z, above: engage, hold: 30 ms}
  inserted:  {signal: z, below: -depth}     # below the planets' nominal top: in
  # wind-up: the rz spring loads the sun while it does not turn (tz is the environment's
  # torque on the sun, against the attractor's pull)
  wound_up:  {signal: abs(tz), above: 1.2 N*m, hold: 50 ms}
  stuck:     {stall: "abs(vz)", below: 0.5 mm/s, force: abs(tz), above: 0.6 N*m, hold: 400 ms}
  pressed:   {signal: fz, above: 10 N, hold: 50 ms}
  overload:  {signal: abs(tz), above: 3 N*m, hold: 20 ms}   # dangerous torque: stop
  too_long:  {after: 20 s}                  # in any one state

max_time: 40 s
initial: approach
states:
  approach:
    behaviour: {skill: press, params: {axis: z, force: -15 N}, damping: {z: 1500 N*s/m}}
    transitions:
      - {on: contact, do: [z0 = z], to: hunt}
      - {on: inserted, to: accept}                 # the phase happened to be right
      - {on: too_long, to: fault}

  hunt:                      # light downward force, +1 / -2 pitches
    behaviour:
      skill: gear_hunt
      params: {pitch: pitch, speed: 30 deg/s, forward: 1, back: 2, max_turn: "min(150 deg, wrist - 14 deg)"}
      force: {z: -12 N}
    transitions:
      - {on: meshed, to: insert}
      - {on: inserted, to: accept}
      - {on: wound_up, do: [jams += 1], to: reverse}
      - {on: overload, to: fault}
      - {on: done, to: fault}                       # flange limit reached: no mesh
      - {on: too_long, to: fault}

  insert:                    # rotation coordinated with descent, on springs
    behaviour:
      skill: screw_insert
      params: {depth: depth + 2 mm + z, turn: (depth + 2 mm + z) / 1 mm * lead, speed: 5 mm/s}
    transitions:
      - {on: inserted, to: accept}
      - {on: stuck, do: [jams += 1], to: unscrew}
      - {on: pressed, if: z > -1 mm, do: [z0 = z], to: hunt}   # false mesh: still on the tips
      - {on: overload, to: fault}
      - {on: done, do: [jams += 1], to: unscrew}    # the attractor got there, the sun did not
      - {on: too_long, to: fault}

  unscrew:                   # reversal: back out along the helix, then go in again
    behaviour:
      skill: screw_insert
      params: {depth: -1.5 mm, turn: -1.5 * lead, speed: 5 mm/s}
    transitions:
      - {on: done, if: jams < 6, to: insert}
      - {on: done, if: jams >= 6, to: fault}
      - {on: inserted, to: accept}
      - {on: overload, to: fault}
      - {on: too_long, to: fault}

  reverse:                   # a wound-up hunt: relieve the spring, lift, hunt afresh
    behaviour:
      skill: screw_insert
      params: {depth: -1 mm, turn: 0 deg, speed: 5 mm/s}
    transitions:
      - {on: done, if: jams < 6, to: hunt}
      - {on: done, if: jams >= 6, to: fault}
      - {on: overload, to: fault}
      - {on: too_long, to: fault}

  accept: {final: true}
  fault: {final: true}

scenarios:
  # `chamfer test tasks/sun_gear.yaml --robot kinova`: the kinova values where a value
  # is given per robot (bounds about 1.5x that robot's slowest seed).
  # The nominal seeds take two paths, the same on both robots (traced with `chamfer run
  # tasks/sun_gear.yaml --scenario nominal --seed N --json [--robot kinova]`): seed 2
  # drops straight into mesh from the approach, seeds 1 and 3 hunt first. Each is held
  # to its own whole path (`paths`), so a false mesh's recovery (hunt, insert, hunt,
  # insert) on any seed fails.
  - name: nominal
    seeds: [1, 2, 3]
    expect: {outcome: accept, time_below: {adeptone: 5 s, kinova: 3 s}, peak_force_below: 60 N,
             visited: [approach, accept],
             paths: {1: [approach, hunt, insert, accept], 2: [approach, accept],
                     3: [approach, hunt, insert, accept]}}
  - name: worst phase and play       # teeth tip on tip, every planet pushed in to its play
    seeds: [4]
    params: {phase_fraction: 0.5, radial_fraction: -1}
    expect: {outcome: accept, time_below: {adeptone: 3.5 s, kinova: 3 s}, peak_force_below: 60 N,
             events: [contact, meshed, inserted],
             visited: [approach, hunt, insert, accept], exact: true}
  # 004 Fig. 5.11 for gears: a 40 N spike on the way down fires contact 4 mm too high;
  # the light hunt force carries the sun down, which reads as meshed; the insertion then
  # presses on the tips (tip on tip phase): false mesh, hunt again. The Kinova cannot
  # hold the approach's 1500 N*s/m on its light arm (controllers/current_impedance.py
  # caps it at 400 N*s/m along z here): it comes down nearly four times as fast, and
  # at 150 ms its sun is already on the planets (z0 0.3 mm; the AdeptOne's 4.6 mm above
  # them). The spike is then the true contact and the hunt meshes at 1.3 s: on the
  # Kinova this scenario shows that a spike at contact is harmless, not the false
  # mesh's recovery.
  - name: false contact
    seeds: [5, 6]
    params: {phase_fraction: 0.5}
    inject: [{at: 150 ms, for: 40 ms, signal: fz, add: 40 N}]
    expect: {outcome: accept, time_below: {adeptone: 7 s, kinova: 4 s}, peak_force_below: 80 N,
             visited: {adeptone: [approach, hunt, insert, hunt, insert, accept],
                       kinova: [approach, hunt, insert, accept]}, exact: {adeptone: true, kinova: false},
             events: {adeptone: [contact, meshed, pressed, inserted], kinova: [contact, meshed, inserted]}}
  - name: jammed                     # a burr on a planet: the teeth cannot pass; retries
    seeds: [6]                       # run out and the program faults, the sun held still
    params: {burr: 4 mm}
    expect: {outcome: fault, time_below: {adeptone: 29 s, kinova: 15 s}, peak_force_below: 80 N,
             visited: [approach, hunt, insert, hunt, fault], exact: true}
