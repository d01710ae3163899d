# docs/extending.md's task: the new law (joint_damped), detector kind (settle) and skill
# (slot_scan) together. The hole is within 3 mm of its nominal place, the peg starts 7 mm
# beside it in x: the scan along x finds it.
name: extending-example
robot: adeptone
controller:
  type: joint_damped
  joint_damping: 1.5
  stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}
  damping:   {x: 300 N*s/m, y: 300 N*s/m, z: 600 N*s/m, rz: 2 N*m*s/rad}
scene:
  fixture: peg_in_hole
  seed: 1
  params: {peg_diameter: 51 mm, hole_diameter: 58 mm, position_uncertainty: 3 mm}
task_frame: {origin: [0.55 m, 0.25 m, 0.40 m]}
start: {x: -7 mm, z: 20 mm}                       # beside the hole: the scan must find it
variables: {z0: 0 mm}

detectors:
  resting:    {settle: fz, at: 15 N, within: 3 N, hold: 50 ms}   # the new kind
  found_hole: {signal: fz, below: 2 N, hold: 30 ms}
  inserted:   {signal: z0 - z, above: 8 mm}
  too_long:   {after: 30 s}

initial: approach
states:
  approach:
    behaviour: {skill: press, params: {axis: z, force: -15 N}}
    transitions:
      - {on: resting, do: [z0 = z], to: search}
      - {on: too_long, to: fault}
  search:
    behaviour:
      skill: slot_scan                                            # the new skill
      params: {axis: x, amplitude: 12 mm, speed: 10 mm/s, cycles: 2}
      force: {z: -10 N}
    transitions:
      - {on: found_hole, do: [z0 = z], to: insert}
      - {on: done, to: fault}
  insert:
    behaviour: {skill: press, params: {axis: z, force: -20 N}}
    transitions:
      - {on: inserted, to: accept}
      - {on: too_long, to: fault}
  accept: {final: true}
  fault: {final: true}

scenarios:
  - name: nominal
    seeds: [1, 2, 3]
    expect: {outcome: accept, time_below: 10 s, peak_force_below: 60 N,
             events: [resting, found_hole, inserted], visited: [approach, search, insert, accept]}
