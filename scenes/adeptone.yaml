# AdeptOne: identified parameters (004 ch. 3), i.e. what a controller may know.
# Kept apart from adeptone.xml (the simulated plant's truth) even where the numbers agree,
# so identification can later overwrite this file without touching the plant.
# SI units; one entry per joint j1..j4 (N m for revolute, N for the prismatic j3).
robot: adeptone
joints: [j1, j2, j3, j4]
# Coulomb friction in joint space, for the controller's feed-forward: each joint moving
# alone. Friction sits on the motors (motor_friction); rz alone also turns the nut
# (psi3 = z - J34 rz), so j4 = 0.37 + J34 * 12 N.
friction: [8.0, 4.5, 12.0, 0.419]
# Apparent inertia (kg m^2, kg for j3). j1 depends on q2: the value holds at nominal_q2
# (tool over (0.55, 0.25) m). Robot alone; the tool adds its own (the pinocchio model
# built from the scene includes it).
inertia: [6.5, 2.1, 18.0, 0.02]
nominal_q2: 1.433                       # rad
gravity_load: [0.0, 0.0, 51.0, 0.0]     # static joint load, robot alone (tool adds m g on j3)
# Command limits the controller must respect. j1, j2: 004's software saturation.
# j3: not reported in 004; nominal. j4: output saturates at 4.3 N m.
effort_limit: [38.0, 33.0, 200.0, 4.3]
# Task axes and their rows in the 6-D LOCAL_WORLD_ALIGNED Jacobian [vx vy vz wx wy wz].
axes: [x, y, z, rz]
axis_rows: [0, 1, 2, 5]
# Motor space (hardware/adeptone.py): z = psi3 + J34 psi4 with J34 = screw_lead / 2 pi.
# 0.21 N m of 004's J4 gravity load over J3's 51 N gives J34 = 4.1e-3 m/rad.
screw_lead: 0.02587176                # m per bolt turn
motors: [m1, m2, m3, m4]
motor_friction: [8.0, 4.5, 12.0, 0.37]  # each motor moving, the others locked
motor_gravity: [0.0, 0.0, 51.0, 0.21]
# Desired motor torques are clipped to this (j1, j2: 004's software saturation; m4: what
# the J4 amplifier can produce at all).
motor_limit: [38.0, 33.0, 200.0, 4.3]
# How each motor's output differs from its command; the adapter compensates with this.
actuators_file: adeptone_actuators.yaml
