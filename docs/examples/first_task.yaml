# My first task: find a 58 mm hole near the nominal position with a spiral, then press in.
name: first-task
robot: adeptone
controller:
  type: nac
  stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}
  damping:   {x: 300 N*s/m, y: 300 N*s/m, z: 600 N*s/m, rz: 2 N*m*s/rad}
scene:
  fixture: peg_in_hole
  seed: 1
  params: {peg_diameter: 51 mm, hole_diameter: 58 mm, position_uncertainty: 10 mm}
task_frame: {origin: [0.55 m, 0.25 m, 0.40 m]}   # nominal hole centre on the plate top
start: {z: 20 mm}                                 # 20 mm above the plate
variables: {z0: 0 mm}

detectors:
  contact:    {signal: fz, above: 8 N, hold: 20 ms}     # the peg is on the plate
  found_hole: {signal: fz, below: 2 N, hold: 30 ms}     # the force dropped away
  inserted:   {signal: z0 - z, above: 8 mm}             # 8 mm below where it was found
  too_long:   {after: 40 s}

initial: approach
states:
  approach:
    behaviour: {skill: press, params: {axis: z, force: -15 N}}
    transitions:
      - {on: contact, do: [z0 = z], to: search}
      - {on: too_long, to: fault}
  search:
    behaviour:
      skill: spiral
      params: {clearance: 3.5 mm, speed: 15 mm/s, max_radius: 18 mm}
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
    expect: {outcome: accept, time_below: 20 s, peak_force_below: 60 N,
             visited: [approach, search, insert, accept]}
  - name: hole too tight            # 0.2 mm over the peg: it never drops in, the spiral runs out
    seeds: [1]
    params: {hole_diameter: 51.2 mm}
    expect: {outcome: fault, events: [done], visited: [approach, search, fault]}
  - name: force reading lost        # one NaN reading of fz: the supervisor faults on that tick
    seeds: [1]
    inject: [{at: 1 s, for: 1 ms, signal: fz, value: .nan}]
    expect: {outcome: fault, time_below: 1.3 s}   # at 1.001 s, then 0.2 s holding still
