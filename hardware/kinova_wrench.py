"""Force without a sensor: the environment's wrench on the tool from motor currents.

A generalized-momentum observer (De Luca's residual) on the calibrated model:

    p = M(q) q̇,   ṗ = τ_m + τ_f + Cᵀ(q, q̇) q̇ − g(q) + τ_ext
    r = K_O (p − p₀ − ∫ (τ_m + τ_f + Cᵀ q̇ − g + r) dt)      ->  r ≈ τ_ext (first order, 1/K_O)

τ_m is the measured current over the calibrated ratio. It needs no acceleration, and the
arm's own inertia and Coriolis forces drop out, so moving without contact reads ~0.

Friction τ_f is the part a model cannot know: moving, it is −F sign(q̇) (calibrated F);
at rest it is anything in [−F, F]. Below the velocity threshold the estimate blends to
the least external torque consistent with the currents (static friction takes up to F of
the net torque; only the excess is the environment's), the same blend 002 §3.3 uses for
compensation. So a light arm at rest with friction compensation reads ~0, and pressing
on a surface reads the force it presses with.

The joint residual becomes a wrench through the tool Jacobian: τ_ext = Jᵀ w (6 x 6, square
on this arm; damped near singularities). w is the environment's force on the tool at the
tool point, world axes (the ``RobotState.wrench`` convention).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin


class WrenchObserver:
    def __init__(self, model: pin.Model, tool_frame: int, friction: np.ndarray, dt: float,
                 gain: float = 40.0, velocity_threshold: float = 0.002):
        self.model = model
        self.data = model.createData()
        self.fid = tool_frame
        self.F = np.asarray(friction, float)
        self._F = self.F.tolist()
        self._ones = [1.0] * model.nv
        self.dt = dt
        self.K = gain
        self._inv_vt = 1.0 / velocity_threshold
        self.r = np.zeros(model.nv)
        self.integral = None   # ∫ (τ_m + τ_f + Cᵀ q̇ − g + r) dt, a list (None: start anew)
        self.p0 = None
        self._damp = 1e-6 * np.eye(6)
        self._zero = np.zeros(model.nv)

    def reset(self) -> None:
        self.integral = None

    def joint_residual(self, q, dq, tau_m, ratio=None) -> np.ndarray:
        """r at (q, q̇) under the motor torques ``tau_m``; with ``ratio`` (a list),
        ``tau_m`` is the motor currents and the torques are tau_m / ratio."""
        model, data = self.model, self.data
        gv = pin.computeGeneralizedGravity(model, data, q).tolist()
        # p = M(q) q̇ as inverse dynamics at rest with q̇ for the acceleration: RNEA
        # (q, 0, q̇) = M q̇ + g, cheaper than assembling M
        hv = pin.rnea(model, data, q, self._zero, dq).tolist()
        ctv = pin.computeCoriolisMatrix(model, data, q, dq).T.dot(dq).tolist()
        tm = tau_m.tolist() if isinstance(tau_m, np.ndarray) else list(tau_m)
        if self.integral is None:
            self._p0 = [a - b for a, b in zip(hv, gv)]
            self.p0 = np.array(self._p0)
            self.integral = [0.0] * len(gv)
            self._r = [0.0] * len(gv)
        # Joint by joint in plain floats (six of them, where every numpy call costs more
        # than its arithmetic; the same operations in the same order as the array form):
        # friction in the velocity direction when moving, the least external torque at rest.
        dt, K, inv_vt = self.dt, self.K, self._inv_vt
        integral, r = [], []
        for c, n, gk, fk, v, cv, rk, ik, hk, p0k in zip(
                tm, self._ones if ratio is None else ratio, gv, self._F, dq.tolist(), ctv,
                self._r, self.integral, hv, self._p0):
            t = c / n   # x / 1.0 is x
            w = abs(v) * inv_vt
            w = 1.0 if w > 1.0 else w          # min(w, 1.0)
            static = t - gk
            static = fk if static > fk else -fk if static < -fk else static
            sign = 1.0 if v > 0.0 else -1.0 if v < 0.0 else 0.0 if v == 0.0 else v  # np.sign
            ik += (t - (w * fk * sign + (1.0 - w) * static) + cv - gk + rk) * dt
            integral.append(ik)
            r.append(K * ((hk - gk) - p0k - ik))
        self.integral, self._r = integral, r
        self.r = np.array(r)
        return self.r

    def update(self, q, dq, tau_m, ratio=None) -> np.ndarray:
        r = self.joint_residual(q, dq, tau_m, ratio)
        J = pin.computeFrameJacobian(self.model, self.data, q, self.fid,
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        # w = J^-T r (J is square on this arm); damped least squares near a singularity
        try:
            if abs(_det(J)) > 1e-4:
                return _solve(J.T, r, sum(self._r))
        except np.linalg.LinAlgError:
            pass
        return np.linalg.solve(J @ J.T + self._damp, J @ r)


try:  # numpy's own LAPACK kernels without the wrappers' checks (half the cost at 6 x 6)
    from numpy.linalg import _umath_linalg

    def _det(a):
        return _umath_linalg.det(a, signature="d->d")

    def _solve(a, b, b_sum=None):
        # Called where |det| > 1e-4 (update): a singular matrix is not expected, so no
        # np.errstate (4 µs a tick); one that were would come back non-finite from a
        # finite right-hand side, and is refused as np.linalg.solve refuses it.
        try:  # (a caller's np.errstate may still make it raise)
            x = _umath_linalg.solve1(a, b, signature="dd->d")
        except FloatingPointError:
            raise np.linalg.LinAlgError("Singular matrix") from None
        if not math.isfinite(sum(x.tolist())) and math.isfinite(sum(b.tolist()) if b_sum is None else b_sum):
            raise np.linalg.LinAlgError("Singular matrix")
        return x
except (ImportError, AttributeError):  # another numpy: the public functions, same numbers
    _det = np.linalg.det

    def _solve(a, b, b_sum=None):
        return np.linalg.solve(a, b)
