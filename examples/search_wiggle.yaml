# Peg-in-hole with a raster search: the built-in fixture (a 51 mm peg, a 58 mm hole
# somewhere within ±15 mm of the nominal centre), searched by a zigzag over the square
# of the uncertainty instead of a spiral. Rows step = 1.5 × the 3.5 mm radial clearance
# apart (docs/choosing-a-search.md: a hole is passed over when step/2 is below the
# clearance; the margin is for the spring's lag).
name: search-raster
robot: adeptone
controller:
  type: nac
  stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}
  damping:   {x: 300 N*s/m, y: 300 N*s/m, z: 600 N*s/m, rz: 2 N*m*s/rad}

scene:
  fixture: peg_in_hole
  seed: 1
  params:
    peg_diameter: 51 mm
    hole_diameter: 51.6 mm
    plate_thickness: 11 mm
    position_uncertainty: 2 mm

task_frame:
  origin: [0.55 m, 0.25 m, 0.40 m]
start: {x: 0 mm, y: 0 mm, z: 25 mm, rz: 0 deg}

variables:
  z0: 0 mm
  depth: 9 mm

detectors:
  contact:       {signal: fz, above: 8 N, hold: 20 ms}
  force_dropped: {signal: fz, below: 2 N, hold: 30 ms}
  inserted:      {signal: z0 - z, above: depth}
  in_hole:       {signal: z, below: -depth}
  too_long:      {after: 60 s}

initial: approach
states:
  approach:
    behaviour: {skill: press, params: {axis: z, force: -15 N}, damping: {z: 1500 N*s/m}}
    transitions:
      - {on: contact, do: [z0 = z], to: search}
      - {on: in_hole, to: accept}
      - {on: too_long, to: fault}
  search:
    behaviour:
      skill: raster              # the square of the uncertainty, rows along x
      params: {width: 6 mm, height: 6 mm, step: 0.45 mm, speed: 8 mm/s}
      force: {z: -10 N}
    transitions:
      - {on: force_dropped, do: [z0 = z], to: insert}
      - {on: done, to: fault}    # the square is covered: no hole in it
  insert:
    behaviour: {skill: press, params: {axis: z, force: -20 N}, wiggle: {axis: rz, amplitude: 2 deg, frequency: 3 Hz}}
    transitions:
      - {on: inserted, to: accept}
      - {on: contact, if: abs(z0 - z) < 2 mm, to: search, resume: true}   # false found hole
      - {on: too_long, to: fault}
  accept: {final: true}
  fault: {final: true}

scenarios:
  - name: nominal
    seeds: [1, 2, 3, 4, 5, 6, 7, 8]
    expect: {outcome: accept}
