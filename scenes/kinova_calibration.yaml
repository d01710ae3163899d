# Kinova Gen3 Lite calibration (002 ch. 2), written by `chamfer calibrate --robot
# kinova`; loaded by hardware/kinova.py. arm: which simulated arm (its seed).
# ratio: A per N m; friction: A (Coulomb, as current); com_offset: m, added to the
# nominal COM of each link, in the link's frame.
arm: 0
ratio: [1.0779, 0.301289, 1.0779, 1.93613, 1.94098, 1.93856]
friction: [0.526893, 1.32482, 0.605102, 0.263156, 0.327024, 0.666579]
com_offset:
  upper_wrist: [0.006847, 0.00884361, 0.0]
  lower_wrist: [-0.00573811, -0.0072769, 0.0]
  forearm: [-0.0368741, 0.0, 0.0]
  arm: [0.0321377, 0.0, 0.0]
