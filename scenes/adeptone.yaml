# AdeptOne: identified parameters (004 ch. 3), i.e. what a controller may know.
# Kept apart from adeptone.xml (the simulated plant's truth) even where the numbers agree,
# so identification can later overwrite this file without touching the plant.
# SI units; one entry per joint j1..j4 (N m for revolute, N for the prismatic j3).
robot: adeptone
joints: [j1, j2, j3, j4]
friction: [8.0, 4.5, 12.0, 0.37]        # Coulomb friction, for feed-forward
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
