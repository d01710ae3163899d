"""Passivity-based operational-space impedance with a nullspace posture task
(002 §3.2, eq. 3.11–3.14).

    f = Λ(q) ẍ_d − K e − D ė                 (3.11; e = x − x_d)
    τ = Jᵀ f + τ_g + N τ₂ + τ_friction        (3.13, 3.10; friction 002 §3.3)
    τ₂ = K_n (q_n − q) − D_n q̇               (3.14), N = I − Jᵀ J^{M+ T}  (3.8, W = M)

No force feedback, so the inertia is not shaped: the closed loop is Λ(q) ë + D ė + K e
= f_ext (3.12), a mass-spring-damper on the robot's own task inertia. The μ(q, q̇) ẋ_d
term of the "+" part is left out (slow attractors; it needs J̇). On a redundant arm the
posture task holds the joints near q_n (the configuration at reset) in the nullspace,
where it cannot disturb the task: it is what keeps a 6-DOF arm from drifting under a
4-axis task. Parameters: ``nullspace_stiffness`` (N·m/rad, default 5), and
``nullspace_damping`` (N·m·s/rad, default 1).
"""

import numpy as np

from .base import Controller, Param, per_axis


class OperationalSpaceImpedance(Controller):
    name = "opspace"
    default_friction_mode = "blend"

    def __init__(self, model, kin, dt, friction, effort_limit, *,
                 nullspace_stiffness=5.0, nullspace_damping=1.0, **params):
        super().__init__(model, kin, dt, friction, effort_limit, **params)
        self.redundant = model.nv > self.n_axes
        self.kn = per_axis(nullspace_stiffness, model.nv, "nullspace_stiffness")
        self.dn = per_axis(nullspace_damping, model.nv, "nullspace_damping")
        self.q_posture = np.zeros(model.nq)

    def reset(self, q, dq):
        super().reset(q, dq)
        self.q_posture[:] = q

    def compute(self, q, dq, wrench, behaviour, load=None):
        kin = self.kin
        J = kin.J
        Lam, Minv = self.task_inertia(q, J)
        f = behaviour.virtual_force(kin.pose, kin.velocity)
        if self.friction_mode != "none":
            tau_f = self.friction_compensation(J.T @ np.where(behaviour.force_axis, 0.0, f), dq)
        f += Lam @ behaviour.attractor_acceleration
        tau = J.T @ f
        if self.redundant:
            tau += self.nullspace(J, Lam, Minv, self.kn * (self.q_posture - q) - self.dn * dq)
        if self.friction_mode != "none":
            tau += tau_f
        tau += self.gravity(q)
        return self.clip(tau)
    cite = "002 eq. 3.11-3.14"
    params = {
        "nullspace_stiffness": Param("rot_stiffness", 5.0, "posture spring of a redundant arm's null space"),
        "nullspace_damping": Param("rot_damping", 1.0, "posture damper of a redundant arm's null space"),
    }
