"""Cartesian impedance without force feedback (001 eq. 15.9; Hogan's first family).

    τ = Jᵀ [B (Ẋd − Ẋ) + K (Xd − X)] + Q  (+ friction compensation, 002 §3.3)

A PD law in the task space: the compliance centre sits at the attractor, the closed
loop is the robot's own task-space inertia Λ(q) on the designed spring and damper (no
inertia shaping: that needs force feedback, see impedance_ff). On a force axis the
spring gives way to the setpoint (Behaviour.virtual_force). Joint friction is
compensated by default (blended, 002 Fig. 3.4): without it this is implicit force
control (implicit.py).
"""

import numpy as np

from .base import Controller


class CartesianImpedance(Controller):
    name = "impedance"
    default_friction_mode = "blend"

    def compute(self, q, dq, wrench, behaviour, load=None):
        kin = self.kin
        f = behaviour.virtual_force(kin.pose, kin.velocity)
        tau = kin.J.T @ f
        if self.friction_mode != "none":
            tau += self.friction_compensation(
                kin.J.T @ np.where(behaviour.force_axis, 0.0, f), dq)
        tau += self.gravity(q)
        return self.clip(tau)
    cite = "001 eq. 15.9"
