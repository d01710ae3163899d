# A round peg into a chamfered bushing, both from STL files (examples/parts/make_parts.py).
# The 20 mm peg goes into the bushing's 21 mm bore (0.5 mm radial clearance, a 1.5 mm
# chamfer on its top edge); the bushing lies within ±4 mm of where the program expects it.
# The program is the peg-in-hole one: move down until contact, spiral with a light
# downward force until the force drops (the tip is in the chamfer or the bore), press
# down to the insertion depth.
name: round peg into a chamfered bushing
robot: adeptone
controller:
  type: nac
  stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}
  damping:   {x: 300 N*s/m, y: 300 N*s/m, z: 600 N*s/m, rz: 2 N*m*s/rad}

scene:
  seed: 1
  # the part's origin is its tip (the tool point), +z toward the flange (docs/parts.md)
  part:    {mesh: parts/round_peg.stl, units: mm, mass: 0.2 kg}
  # the bushing's origin is its bore's centre on the top face; it goes to the task
  # frame's origin + at + an offset drawn from the seed within the uncertainty
  fixture: {mesh: parts/bushing.stl, units: mm, at: [0 mm, 0 mm, 0 mm],
            uncertainty: {x: 4 mm, y: 4 mm, rz: 0 deg}}

task_frame:                       # nominal bore centre on the bushing's top, world axes
  origin: [0.55 m, 0.25 m, 0.40 m]
start: {x: 0 mm, y: 0 mm, z: 10 mm, rz: 0 deg}   # tool pose at t = 0, in the task frame

variables:
  z0: 0 mm                        # height recorded at contact / found hole
  depth: 10 mm                    # insertion depth that counts as assembled

detectors:
  contact:       {signal: fz, above: 8 N, hold: 20 ms}
  force_dropped: {signal: fz, below: 2 N, hold: 30 ms}
  in_hole:       {signal: z, below: -depth}          # the bushing's top is z = 0
  too_long:      {after: 40 s}

initial: approach
states:
  approach:
    behaviour: {skill: press, params: {axis: z, force: -15 N}, damping: {z: 1500 N*s/m}}
    transitions:
      - {on: contact, do: [z0 = z], to: search}
      - {on: in_hole, to: accept}                # the bore was right below: in, untouched
      - {on: too_long, to: fault}
  search:
    behaviour:
      skill: spiral
      params: {clearance: 1.5 mm, speed: 10 mm/s, max_radius: 7 mm}
      force: {z: -10 N}
    transitions:
      - {on: force_dropped, do: [z0 = z], to: insert}
      - {on: in_hole, to: accept}
      - {on: done, to: fault}                   # spiral exhausted: no bore found
  insert:
    behaviour: {skill: press, params: {axis: z, force: -20 N}}
    transitions:
      - {on: in_hole, to: accept}
      - {on: contact, if: abs(z0 - z) < 1 mm, to: search, resume: true}   # false found hole
      - {on: too_long, to: fault}
  accept: {final: true}
  fault: {final: true}

scenarios:
  # time_below: about 1.5x the slowest seed on the AdeptOne (`python bench/event_trace.py
  # record DIR --tasks examples/*.yaml`), the seed and its time beside each.
  # Seeds 2 and 5 leave the insert once before the bore (their event logs): fz stays
  # below 2 N for 30 ms mid-spiral, the press meets the bushing's face again 50 ms later
  # near z0 and the spiral resumes (a false found hole from the signal itself, 004 Fig.
  # 5.11); each seed is held to its own whole path.
  # On the Kinova every nominal seed takes the one path (traced with `python
  # bench/event_trace.py record DIR --tasks FILE --robot kinova --scenario nominal`): exact.
  - name: nominal
    seeds: [1, 2, 3, 4, 5]
    expect: {outcome: accept, time_below: 6 s, peak_force_below: 80 N,   # seed 4: 3.9 s
             visited: [approach, search, insert, accept], exact: {adeptone: false, kinova: true},
             paths: {adeptone: {1: [approach, search, insert, accept],
                                2: [approach, search, insert, search, insert, accept],
                                3: [approach, search, insert, accept], 4: [approach, search, insert, accept],
                                5: [approach, search, insert, search, insert, accept]}}}
