"""The Gen3 Lite's calibration plan (002 ch. 2, §5.1) on the pieces of calibration.py.

Sweeps (joint index: held posture, deg), chosen so each stage's COM coordinates change
the phases independently (their phase sensitivities, mrad per mm, are 2-21):

    4: (0, 0, 0, 90, 0, 0)                upper wrist x, y
    3: (0, 0, 90, 0, q5, 0), q5 = 0, +-90  upper and lower wrist x, y
    2: (0, 0, 0, 0, 0, 0), (0, 0, 0, 90, 90, 0)     forearm x
    1: (0, 0, -132, 0, 0, 0), (0, 0, -132, 90, 90, 0)   arm x (elbow folded: stretched,
       gravity (9.6 N m) and friction (up to 5.8) exceed the 14 N m the shoulder has)
    0, 5: (0, 0, 0, 0, 0, 0)                no gravity torque: friction only

Stages, last link back: the wrist and forearm coordinates from the sweeps of joints 4, 3
and 2; then the arm from joint 1's. The wrist cannot be a stage of its own: without the
ratio, joints 4 and 3 see the wrist's moments only up to a common scale (every phase and
scale ratio stays when all of them grow together), and it is the forearm's own, nominal
moment in joint 2's sweeps that fixes the scale. Then eq. 2.7 for joints 1-4 on the
corrected model, and 002 §2.4 for the two joints without gravity torque: joint 0's ratio
is joint 2's (medium actuators), joint 5's the mean of joints 3 and 4 (small ones).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .calibration import JointServo, correct_com, fit_ratio_friction, sweep
from .current_mode import CurrentModeArm
from .kinova import apply_com_offsets

D = math.pi / 2
SWEEPS = ((4, (0, 0, 0, D, 0, 0)),
          (3, (0, 0, D, 0, 0, 0)), (3, (0, 0, D, 0, D, 0)), (3, (0, 0, D, 0, -D, 0)),
          (2, (0, 0, 0, 0, 0, 0)), (2, (0, 0, 0, D, D, 0)),
          (1, (0, 0, -2.3, 0, 0, 0)), (1, (0, 0, -2.3, D, D, 0)),
          (0, (0, 0, 0, 0, 0, 0)), (5, (0, 0, 0, 0, 0, 0)))
STAGES = (([("upper_wrist", 1), ("upper_wrist", 0), ("lower_wrist", 1), ("lower_wrist", 0),
           ("forearm", 0)], {4, 3, 2}),
          ([("arm", 0)], {1}))
GRAVITY_JOINTS = (1, 2, 3, 4)
SAME_SIZE = {0: (2,), 5: (3, 4)}   # 002 §2.4
# what the servo starts from: 002 Table 6.2's ratios (a guess is enough for tracking)
RATIO_GUESS = (1.03, 0.31, 1.03, 1.97, 1.97, 1.97)


@dataclass
class Calibration:
    ratio: np.ndarray
    friction: np.ndarray                       # A
    com_offset: dict = field(default_factory=dict)
    sweeps: list = field(default_factory=list)

    def as_yaml_dict(self, arm: int) -> dict:
        return {"arm": int(arm),
                "ratio": [float(f"{v:.6g}") for v in self.ratio],
                "friction": [float(f"{v:.6g}") for v in self.friction],
                "com_offset": {b: [float(f"{x:.6g}") for x in v] for b, v in self.com_offset.items()}}


def calibrate(arm: CurrentModeArm, model, speed: float = 0.5) -> Calibration:
    """Run the plan on ``arm`` (started here, stopped at the end) with ``model`` the
    nominal pinocchio model of the arm (not modified)."""
    servo = JointServo(model, RATIO_GUESS, arm.dt)
    arm.start()
    try:
        sweeps = [sweep(arm, servo, posture, j, speed) for j, posture in SWEEPS]
    finally:
        arm.stop()
    offsets = correct_com(model, STAGES, [s for s in sweeps if s.joint in GRAVITY_JOINTS],
                          apply_com_offsets)
    corrected = model.copy()
    apply_com_offsets(corrected, offsets)
    ratio, friction = np.zeros(6), np.zeros(6)
    for j in GRAVITY_JOINTS:
        ratio[j], friction[j] = fit_ratio_friction(corrected, [s for s in sweeps if s.joint == j])
    for j, like in SAME_SIZE.items():
        ratio[j] = float(np.mean(ratio[list(like)]))
        _, friction[j] = fit_ratio_friction(corrected, [s for s in sweeps if s.joint == j], ratio[j])
    return Calibration(ratio, np.abs(friction), offsets, sweeps)
