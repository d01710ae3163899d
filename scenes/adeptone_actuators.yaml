# AdeptOne actuator characterisation: what each motor produces for a command, as the
# adapter believes it (hardware/actuators.py: produced = clip(scale * deadzone(command,
# dead_band) + offset, +-saturation)); the adapter compensates with the inverse.
# Written by `chamfer identify --robot adeptone` (the arm adeptone.yaml names).
# Units: N m (m1, m2, m4 on revolute motors), N (m3, the nut, in metres of quill travel).
actuators:
  m1: {dead_band: 3.07111, scale: 0.976343, offset: 0.002228, saturation: 0}
  m2: {dead_band: 2.15186, scale: 1.00954, offset: 0.004199, saturation: 0}
  m3: {dead_band: 0, scale: 1.4093, offset: 0.199372, saturation: 0}
  m4: {dead_band: 0, scale: 1.60861, offset: 0.280821, saturation: 4.39395}
