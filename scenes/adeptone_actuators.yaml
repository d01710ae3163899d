# AdeptOne actuator characterisation: what each motor produces for a command, as the
# adapter believes it (hardware/actuators.py: produced = clip(scale * deadzone(command,
# dead_band) + offset, +-saturation)). The adapter compensates with the inverse.
# Written by `chamfer identify --robot adeptone`; until then 004 §3.1's values.
# Units: N m (m1, m2, m4 on revolute motors), N (m3, the nut, in metres of quill travel).
actuators:
  m1: {dead_band: 3.0, scale: 1.0, offset: 0.0, saturation: 0.0}
  m2: {dead_band: 2.0, scale: 1.0, offset: 0.0, saturation: 0.0}
  m3: {dead_band: 0.0, scale: 1.333333, offset: 0.0, saturation: 0.0}
  m4: {dead_band: 0.0, scale: 1.481481, offset: 0.3, saturation: 4.3}
