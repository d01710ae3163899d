# Tuned values for tasks/forward_clutch.yaml (`--set-file`), from the study in
# docs/tuning.md (candidate 24 of 30, tuning seeds 1..5), as that page gives them (three
# figures). behaviours.twist.params.turn_speed replaces the variable `turn` (TURN's rate,
# which the states' entries scale by the robot's wrist stiffness) with a constant.
behaviours.spiral_search.params.speed: 16.9 mm/s
behaviours.spiral_search.params.max_rate: 51.8 rad/s
behaviours.spiral_search.params.pitch: 0.310 mm
behaviours.spiral_search.params.turn_speed: 3.59 rad/s
behaviours.twist.params.turn_speed: 5.11 rad/s
behaviours.spiral_search.force.z: -42.1 N
behaviours.twist.force.z: -25.9 N
detectors.centred.above: 1.27 mm
