"""Parallel hybrid position/force control (Raibert–Craig, in the stable form of
Fisher–Mujtaba; 001 §15.6.1, eq. 15.21, 15.26, Fig. 15.13).

The selection matrix S (1 on position axes, 0 on force axes of the behaviour) lives in
the compliance (task) frame. Two loops, added as joint torques:

    position (joint-space PD, PCLJ):  Δq = (S J)⁺ S (Xd − X),  Δq̇ = (S J)⁺ S (Ẋd − Ẋ)
                                      τ_p = K_pj Δq + K_vj Δq̇            (15.26a)
    force:  τ_f = [(I − S) J]ᵀ [f_d + K_f (f_d − f) − K_fd Ẋ + K_fi ∫(f_d − f)]
                                                                         (15.21, 15.26b)
    τ = τ_p + τ_f + Q (+ friction compensation)

with f the robot's force on the environment (−wrench). The position loop is a set of
independent joint servos (Fig. 15.9): K_pj = ω² h, K_vj = 2 ζ ω h with h the diagonal of
the joint inertia at reset and ω = 2π ``position_bandwidth`` (Hz, default 4). The
pseudo-inverse is weighted by the same h (W = diag h, (SJ)⁺ = W⁻¹(SJ)ᵀ(SJ W⁻¹(SJ)ᵀ)⁻¹),
so that K_pj (SJ)⁺ S J is symmetric: the position loop is then a conservative
stiffness and cannot destabilise the arm, which is Fisher and Mujtaba's point (for
equal joint units it is the plain minimum-norm (SJ)⁺). K_fd is the behaviour's damping
on the force axes; the behaviour's stiffness is not used (the servos are stiff).
Parameters: ``force_gain`` K_f (default 0.5), ``force_integral`` K_fi (1/s, default 5),
``integral_limit`` (N, default 50).

``projection="jinv"`` gives the original Δq = J⁻¹ S ΔX (Fig. 15.9/15.10) that An and
Hollerbach showed unstable on revolute arms: kept for that demonstration only.
"""

import numpy as np
import pinocchio as pin

from .base import Controller, Param


class HybridPositionForce(Controller):
    name = "hybrid"
    default_friction_mode = "blend"

    def __init__(self, model, kin, dt, friction, effort_limit, *, projection="pinv",
                 position_bandwidth=4.0, position_damping=1.0, force_gain=0.5,
                 force_integral=5.0, integral_limit=50.0, singular_damping=1e-6, **params):
        super().__init__(model, kin, dt, friction, effort_limit, **params)
        if projection not in ("pinv", "jinv"):
            raise ValueError("projection must be 'pinv' ((SJ)+, 15.26) or 'jinv' (J^-1 S)")
        self.projection = projection
        self.kf = force_gain
        self.kfi_dt = force_integral * dt
        self.integral_limit = integral_limit
        self.integral = np.zeros(self.n_axes)
        self._lam = singular_damping
        self._w = 2.0 * np.pi * position_bandwidth
        self._zeta = position_damping
        self.kp = self.kv = self._inv_h = None

    def reset(self, q, dq):
        super().reset(q, dq)
        self.integral[:] = 0.0
        h = np.diag(pin.crba(self.model, self.data, q)).copy()
        self.kp = self._w ** 2 * h
        self.kv = 2.0 * self._zeta * self._w * h
        self._inv_h = 1.0 / h

    def compute(self, q, dq, wrench, behaviour, load=None):
        kin, b = self.kin, behaviour
        J = kin.J
        fa = b.force_axis
        s = np.where(fa, 0.0, 1.0)
        e = s * (b.attractor - kin.pose)
        de = s * (b.attractor_velocity - kin.velocity)
        if self.projection == "pinv":
            # (SJ)⁺ = (SJ)ᵀ (SJ (SJ)ᵀ)⁺; the zero rows of SJ get a 1 on the diagonal so
            # the matrix inverts, which leaves the (zero) force-axis entries of e at zero
            SJ = J * s[:, None]
            SJW = SJ * self._inv_h
            A = SJW @ SJ.T
            A.flat[:: len(s) + 1] += 1.0 - s + self._lam
            P = SJW.T @ np.linalg.inv(A)  # (SJ)⁺, W-weighted
        else:
            P = np.linalg.inv(J)
        dqe, dqv = P @ e, P @ de
        tau = self.kp * dqe + self.kv * dqv
        if self.friction_mode != "none":
            tau += self.friction_compensation(tau, dq)

        # force loop on the force axes; the integral runs only there (reset elsewhere)
        ferr = b.force + wrench  # f_d − f with f = −wrench
        integ = self.integral
        integ += ferr * self.kfi_dt
        integ *= fa
        np.minimum(np.maximum(integ, -self.integral_limit, out=integ), self.integral_limit, out=integ)
        fcmd = b.force + self.kf * ferr + integ - b.damping * kin.velocity
        tau += J.T @ (fcmd * fa)
        tau += self.gravity(q)
        return self.clip(tau)
    cite = "001 eq. 15.21, 15.26"
    params = {
        "projection": Param("choice", "pinv", "force/position selection through (SJ)+ (15.26) or J^-1 S",
                            ("pinv", "jinv")),
        "position_bandwidth": Param("frequency", 4.0, "the position loop's bandwidth"),
        "position_damping": Param("number", 1.0, "the position loop's damping ratio"),
        "force_gain": Param("number", 0.5, "proportional gain on the force error"),
        "force_integral": Param("number", 5.0, "integral gain on the force error (1/s)"),
        "integral_limit": Param("force", 50.0, "bound of the force error's integral"),
        "singular_damping": Param("number", 1e-6, "damping of the pseudo-inverse near a singularity"),
    }
