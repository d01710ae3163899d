# Kinova Gen3 Lite calibration (002 ch. 2), loaded by hardware/kinova.py.
# Placeholder: 002 Tables 6.2/6.3 averages, no COM corrections. `chamfer calibrate
# --robot kinova` overwrites it with what it measured on the arm.
arm: 0
ratio: [1.028151, 0.307416, 1.028151, 1.907429, 2.0373, 1.972365]     # A per N m
friction: [0.531819, 1.47759, 0.669460, 0.301255, 0.373231, 0.5923]    # A
com_offset: {}                                                           # m, link frames
