"""Position control baseline: joint-space computed torque (001 ch. 14; 000 ch. 7).

    τ = M(q) [ω² (q_d − q) + 2 ζ ω (q̇_d − q̇)] + h(q, q̇)

with q_d, q̇_d following the attractor (closed-loop IK, JointTarget): every joint a
critically damped second-order loop at ``bandwidth`` (Hz, default 5), the dynamics
cancelled by the model. It ignores force setpoints and the behaviour's stiffness: the
stiff, non-compliant baseline the compliant laws are compared with.
"""

import numpy as np
import pinocchio as pin

from .base import Controller, Param
from .kinematics import JointTarget


class PositionControl(Controller):
    name = "position"
    cite = "a computed-torque baseline"
    params = {
        "bandwidth": Param("frequency", 5.0, "the joint loop's bandwidth"),
        "damping_ratio": Param("number", 1.0, "the joint loop's damping ratio"),
    }

    def __init__(self, model, kin, dt, friction, effort_limit, *, bandwidth=5.0,
                 damping_ratio=1.0, **params):
        super().__init__(model, kin, dt, friction, effort_limit, **params)
        w = 2.0 * np.pi * bandwidth
        self.kp, self.kv = w * w, 2.0 * damping_ratio * w
        self.target = JointTarget(kin)

    def reset(self, q, dq):
        super().reset(q, dq)
        self.target.reset(q)

    def compute(self, q, dq, wrench, behaviour, load=None):
        t = self.target
        t.track(behaviour.attractor, behaviour.attractor_velocity)
        M = pin.crba(self.model, self.data, q)
        tau = M @ (self.kp * (t.q - q) + self.kv * (t.dq - dq))
        if self.friction_mode != "none":
            tau += self.friction_compensation(tau, dq)
        tau += pin.nonLinearEffects(self.model, self.data, q, dq)
        return self.clip(tau)
