include: common.yaml
robot: adeptone
controller:
  type: nac
  stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}
  damping: {x: 300 N*s/m, y: 300 N*s/m, z: 600 N*s/m, rz: 2 N*m*s/rad}
variables: {layer: 2}              # overrides common.yaml's layer
initial: down
states:
  down:
    behaviour: move_down
    transitions:
      - {on: contact, if: layer > 1, to: accept}
      - {on: too_long, to: fault}
  accept: {final: true}
  fault: {final: true}
