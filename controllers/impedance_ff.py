"""Impedance control with force feedback: inertia shaping (001 eq. 15.13 / 15.16).

With f = the robot's force on the environment (= −wrench):

    Γ = Jᵀ Λ_x(q) { Ẍd + Λ⁻¹ [B (Ẋd − Ẋ) + K (Xd − X) − f] } + Ĥ(q, q̇) + Jᵀ f

so that, the model being right, Λ Ẍ = K (Xd − X) + B (Ẋd − Ẋ) + wrench: the designed
mass-spring-damper with the *designed* inertia Λ (diagonal, per axis), whatever the
robot's own task inertia Λ_x (which it decouples). The sensed wrench appears twice: fed
forward through Jᵀ and fed back with gain Jᵀ Λ_x Λ⁻¹ (with Λ = Λ_x it cancels). Ĥ is
pinocchio's nonlinear effects (Coriolis, centrifugal, gravity); the J̇ q̇ term is left
out (quasi-static, 15.16). On a redundant arm Λ_x uses the M-weighted inverse, so
Â J⁻¹ = Jᵀ Λ_x, and a nullspace damper keeps the rest of the arm still.

Parameter ``inertia``: Λ per task axis (kg, kg·m²), one value or one per axis; default:
the diagonal of Λ_x at reset.
"""

import numpy as np
import pinocchio as pin

from .base import Controller, Param, per_axis


class ImpedanceForceFeedback(Controller):
    name = "impedance_ff"
    default_friction_mode = "blend"

    def __init__(self, model, kin, dt, friction, effort_limit, *, inertia=None,
                 nullspace_damping=1.0, **params):
        super().__init__(model, kin, dt, friction, effort_limit, **params)
        self._inertia = inertia
        self.inv_inertia = None
        self.redundant = model.nv > self.n_axes
        self.dn = per_axis(nullspace_damping, model.nv, "nullspace_damping")

    def reset(self, q, dq):
        super().reset(q, dq)
        if self._inertia is None:
            Lam, _ = self.task_inertia(q, self.kin.J)
            inertia = np.diag(Lam).copy()
        else:
            inertia = per_axis(self._inertia, self.n_axes, "inertia")
        self.inertia = inertia
        self.inv_inertia = 1.0 / inertia

    def compute(self, q, dq, wrench, behaviour, load=None):
        kin = self.kin
        J = kin.J
        Lam, Minv = self.task_inertia(q, J)
        f = behaviour.virtual_force(kin.pose, kin.velocity)
        acc = (f + wrench) * self.inv_inertia
        acc += behaviour.attractor_acceleration
        tau = J.T @ (Lam @ acc - wrench)
        if self.redundant:
            tau += self.nullspace(J, Lam, Minv, -self.dn * dq)
        if self.friction_mode != "none":
            tau += self.friction_compensation(J.T @ np.where(behaviour.force_axis, 0.0, f), dq)
        tau += pin.nonLinearEffects(self.model, self.data, q, dq)
        return self.clip(tau)
    cite = "001 eq. 15.13/15.16"
    params = {
        "nullspace_damping": Param("rot_damping", 1.0, "posture damper of a redundant arm's null space"),
    }
