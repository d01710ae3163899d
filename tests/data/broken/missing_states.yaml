# expect: 1:1: task file needs 'initial'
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
  push: {skill: press, params: {axis: z, force: -15 N}}
