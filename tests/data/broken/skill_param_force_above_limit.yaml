# expect: 13:49: press force -300 N: 300 N is above the safety limit of 200 N
robot: adeptone
controller:
  type: nac
  stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}
  damping: {x: 300 N*s/m, y: 300 N*s/m, z: 600 N*s/m, rz: 2 N*m*s/rad}
variables: {z0: 0 mm, depth: 9 mm, layer: 1, tops: []}
detectors:
  contact: {signal: fz, above: 8 N, hold: 20 ms}
  dropped: {signal: fz, below: 2 N, hold: 30 ms}
  inserted: {signal: z0 - z, above: depth}
behaviours:
  push: {skill: press, params: {axis: z, force: -300 N}}
initial: approach
states:
  approach:
    behaviour: push
    transitions:
      - {on: contact, to: search}
  search:
    initial: spiral
    states:
      spiral:
        behaviour:
          skill: spiral
          params: {clearance: 3.5 mm, speed: 15 mm/s, max_radius: 23 mm}
          force: {z: -10 N}
        transitions:
          - {on: done, to: fault}
    transitions:
      - {on: dropped, do: [z0 = z, layer += 1], to: insert}
  insert:
    behaviour: {use: push, params: {force: -20 N}}
    transitions:
      - {on: inserted, to: accept}
      - {on: contact, if: abs(z0 - z) < 2 mm, to: search, resume: true}
  accept: {final: true}
  fault: {final: true}
