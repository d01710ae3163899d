# AdeptOne: identified parameters (004 ch. 3), i.e. what a controller may know: the
# output of `chamfer identify --robot adeptone` against the simulated arm `arm` (its
# hidden truth is drawn around adeptone.xml, the design, by hardware/adeptone_plant.py).
arm: 0
# SI units; one entry per joint j1..j4 (N m for revolute, N for the prismatic j3).
robot: adeptone
joints: [j1, j2, j3, j4]
# Coulomb friction in joint space, for the controller's feed-forward: each joint moving
# alone. Friction sits on the motors (motor_friction); rz alone also turns the nut
# (psi3 = z - J34 rz), so j4 = F_m4 + J34 * F_m3.
friction: [6.541, 4.371, 12.81, 0.4295]
# Apparent inertia of the design (kg m^2, kg for j3; 004's). j1 depends on q2: the value
# holds at nominal_q2 (tool over (0.55, 0.25) m). Robot alone; the tool adds its own (the
# pinocchio model built from the scene includes it). What identification measured is
# motor_inertia below; the controller's model keeps the design's inertias.
inertia: [6.5, 2.1, 18.0, 0.02]
nominal_q2: 1.433                       # rad
# Static joint load, robot alone (tool adds m g on j3): the identified load less the
# identification tool's weight. The controller's model carries it (its quill's mass).
gravity_load: [0, 0, 51.15, 0]
# Command limits the controller must respect. j1, j2: 004's software saturation.
# j3: not reported in 004; nominal. j4: where its output saturates (identified).
effort_limit: [38, 33, 200, 4.394]
# Motor space (hardware/adeptone.py): z = psi3 + J34 psi4 with J34 = screw_lead / 2 pi.
# 0.21 N m of 004's J4 gravity load over J3's 51 N gives J34 = 4.1e-3 m/rad (kinematics:
# the design's, not identified).
screw_lead: 0.02587176                # m per bolt turn
motors: [m1, m2, m3, m4]
motor_friction: [6.541, 4.371, 12.81, 0.3768]  # each motor moving, the others locked
motor_gravity: [0.09345, 0.003953, 54.4, 0.2235]
# Desired motor torques are clipped to this (j1, j2: 004's software saturation; m4: what
# the J4 amplifier can produce at all, its identified saturation).
motor_limit: [38, 33, 200, 4.394]
# How each motor's output differs from its command; the adapter compensates with this.
actuators_file: adeptone_actuators.yaml
motor_inertia: [6.693, 2.234, 18.74, 0.01904]  # with the tool, at the identification pose
