"""External hybrid control: a force outer loop around a position inner loop
(De Schutter; 001 §15.6.2, eq. 15.28, Fig. 15.14).

On each force axis the outer loop turns the force error into an offset of the inner
loop's position reference:

    dX_f = K̂e⁻¹ [f_d + K_f (f_d − f) + K_fi ∫(f_d − f)]                      (15.28)
    X_ref = X_0 + dX_f   (X_0: the pose where the axis became a force axis)

and the inner loop is the task-space PD of eq. 15.9 (the behaviour's stiffness and
damping) towards X_ref on force axes and the attractor on position axes, with gravity
and friction compensation. The integral makes the force error prevail over the position
error at steady state. f is the robot's force on the environment (−wrench).

Parameters: ``env_stiffness`` K̂e (N/m; default: the inner loop's stiffness on the
axis, so that f_d is fed forward exactly), ``force_gain`` K_f (default 0.5),
``force_integral`` K_fi (1/s, default 5), ``max_offset`` (m, rad; clamps dX_f: the
reference cannot run away in free space, default 0.05).
"""

import numpy as np

from .base import Controller, Param


class ExternalHybrid(Controller):
    name = "external"
    default_friction_mode = "blend"

    def __init__(self, model, kin, dt, friction, effort_limit, *, env_stiffness=None,
                 force_gain=0.5, force_integral=5.0, max_offset=0.05, **params):
        super().__init__(model, kin, dt, friction, effort_limit, **params)
        self.env_stiffness = env_stiffness
        self.kf = force_gain
        self.kfi_dt = force_integral * dt
        self.max_offset = max_offset
        n = self.n_axes
        self.integral = np.zeros(n)
        self.x0 = np.zeros(n)
        self._was_force = np.zeros(n, dtype=bool)

    def reset(self, q, dq):
        super().reset(q, dq)
        self.integral[:] = 0.0
        self._was_force[:] = False

    def compute(self, q, dq, wrench, behaviour, load=None):
        kin, b = self.kin, behaviour
        fa = b.force_axis
        if (fa != self._was_force).any():
            new = fa & ~self._was_force
            self.x0[new] = kin.pose[new]
            self.integral[~fa] = 0.0
            self._was_force[:] = fa
        ferr = b.force + wrench
        ke = b.stiffness if self.env_stiffness is None else self.env_stiffness
        integ = self.integral
        integ += ferr * self.kfi_dt * fa
        lim = self.max_offset * ke  # anti-windup: the integral alone cannot pass max_offset
        np.minimum(np.maximum(integ, -lim, out=integ), lim, out=integ)
        dx = (b.force + self.kf * ferr + integ) / ke
        np.minimum(np.maximum(dx, -self.max_offset, out=dx), self.max_offset, out=dx)
        ref = np.where(fa, self.x0 + dx, b.attractor)
        vref = np.where(fa, 0.0, b.attractor_velocity)
        f = b.stiffness * (ref - kin.pose) + b.damping * (vref - kin.velocity)
        tau = kin.J.T @ f
        if self.friction_mode != "none":
            tau += self.friction_compensation(kin.J.T @ np.where(fa, 0.0, f), dq)
        tau += self.gravity(q)
        return self.clip(tau)
    cite = "001 eq. 15.28"
    params = {
        "env_stiffness": Param("stiffness", None, "the environment's stiffness, if known"),
        "force_gain": Param("number", 0.5, "proportional gain on the force error"),
        "force_integral": Param("number", 5.0, "integral gain on the force error (1/s)"),
        "max_offset": Param("length", 0.05, "bound of the attractor offset the force loop makes"),
    }
