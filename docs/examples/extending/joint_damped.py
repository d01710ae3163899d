"""Joint-damped impedance: Cartesian impedance through the Jacobian transpose (001 eq.
15.9) with viscous damping on every joint added, and the base's Coulomb feed-forward on
the position axes (002 §3.3)."""

import numpy as np

from chamfer.controllers.base import Controller
from chamfer.params import Param


class JointDamped(Controller):
    name = "joint_damped"
    default_friction_mode = "blend"
    cite = "001 eq. 15.9, with joint damping"
    params = {
        "joint_damping": Param("number", 2.0, "viscous damping on every joint (N·m·s/rad, N·s/m)"),
    }

    def __init__(self, model, kin, dt, friction, effort_limit, *, joint_damping=2.0, **common):
        super().__init__(model, kin, dt, friction, effort_limit, **common)
        self.joint_damping = joint_damping

    def compute(self, q, dq, wrench, behaviour, load=None):
        kin = self.kin
        f = behaviour.virtual_force(kin.pose, kin.velocity)  # the attractor's spring and damper
        tau = kin.J.T @ f - self.joint_damping * dq + self.gravity(q)
        if self.friction_mode != "none":  # on the position axes only: not on a force axis
            tau += self.friction_compensation(kin.J.T @ np.where(behaviour.force_axis, 0.0, f), dq)
        return self.clip(tau)
