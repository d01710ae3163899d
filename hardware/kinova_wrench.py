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

from chamfer.model_terms import ModelTerms
from chamfer.jit import arrays, kernel


class WrenchObserver:
    """The momentum observer of the module doc and the wrench from its residual. One
    tick's arithmetic is ``observer_step``, a plain-float kernel (chamfer/jit.py),
    compiled by numba or run as Python, the same numbers either way. ``terms``
    (chamfer/model_terms.py) gives it the momentum M(q) q̇, Cᵀ(q, q̇) q̇, g(q) and the
    tool Jacobian, which the kinematics and the law read again at the same q."""

    def __init__(self, model: pin.Model, tool_frame: int, friction: np.ndarray, dt: float,
                 gain: float = 40.0, velocity_threshold: float = 0.002, terms: ModelTerms | None = None):
        self.model = model
        self.terms = terms if terms is not None else ModelTerms(model, tool_frame)
        self.fid = tool_frame
        self.F = np.asarray(friction, float)
        self.dt = dt
        self.K = gain
        self._inv_vt = 1.0 / velocity_threshold
        self.r = np.zeros(model.nv)
        self.integral = None   # ∫ (τ_m + τ_f + Cᵀ q̇ − g + r) dt (None: start anew)
        self.p0 = None
        self._zero = np.zeros(model.nv)
        self._ones = [1.0] * model.nv
        self._ratio_key = self._ratio_arr = None
        n = model.nv
        self._step = OBSERVER.resolve()
        self._compiled = OBSERVER.compiled
        # the kernel's parameters and state: dt, K, 1/threshold, F; ∫, r, p0 (one row each)
        par = [float(dt), float(gain), self._inv_vt, *self.F.tolist()]
        if self._compiled:
            self._par, self._st = np.array(par), np.zeros((3, n))
            self._a, self._w = np.zeros((n, n)), np.zeros(n)
            self._rows = (self._st[0], self._st[1])   # ∫ and r, the views taken once
        else:
            self._par, self._st = par, [[0.0] * n for _ in range(3)]
            self._a, self._w = [[0.0] * n for _ in range(n)], [0.0] * n

    def reset(self) -> None:
        self.integral = None

    def joint_residual(self, q, dq, tau_m, ratio=None) -> np.ndarray:
        """r at (q, q̇) under the motor torques ``tau_m``; with ``ratio`` (a list),
        ``tau_m`` is the motor currents and the torques are tau_m / ratio."""
        self._advance(q, dq, tau_m, ratio, None)
        return self.r

    def update(self, q, dq, tau_m, ratio=None) -> np.ndarray:
        """The residual r (``self.r``) and the environment's wrench on the tool."""
        self._advance(q, dq, tau_m, ratio, True)
        w = self._w
        return w.copy() if self._compiled else np.array(w)

    def _advance(self, q, dq, tau_m, ratio, wrench) -> None:
        terms = self.terms
        if wrench:   # M q̇, Cᵀ q̇, g and J at the same q, one call
            p, ctq, g, J = terms.observed(q, dq)
        else:
            p, ctq = terms.momentum(q, dq)
            g, J = terms.gravity(q), None
        st = self._st
        ratio = self._ones if ratio is None else ratio
        if self._compiled:
            c = tau_m if isinstance(tau_m, np.ndarray) else np.array(tau_m, float)
            if ratio is not self._ratio_key:   # the adapter's list, the same every tick
                self._ratio_key, self._ratio_arr = ratio, np.array(ratio, float)
            ratio = self._ratio_arr
        else:
            g, p, ctq, dq = g.tolist(), p.tolist(), ctq.tolist(), dq.tolist()
            c = tau_m.tolist() if isinstance(tau_m, np.ndarray) else list(tau_m)
            J = None if J is None else J.tolist()
        if self.integral is None:
            for k in range(len(st[0])):
                st[0][k] = st[1][k] = 0.0
                st[2][k] = p[k]
            self.p0 = np.array(st[2], float)
        self._step(c, ratio, g, p, ctq, dq, J if J is not None else st, self._par, st, self._a, self._w,
                   J is not None)
        if self._compiled:
            self.integral, r = self._rows
            self.r = r.copy()
        else:
            self.integral, self.r = st[0], np.array(st[1], float)


def observer_step(c, ratio, g, p, ctq, dq, J, par, st, a, w, wrench):
    """One tick of the observer (module doc), in plain floats: the integral and the
    residual (``st``: ∫, r, p0, rows of n), then, with ``wrench``, the environment's
    wrench ``w`` with Jᵀ w = r (J square on this arm), by Gaussian elimination with
    partial pivoting (``a`` its scratch matrix); where |det J| ≤ 1e-4, near a
    singularity, damped least squares, (J Jᵀ + 1e-6 I) w = J r.

    ``c`` the motor currents and ``ratio`` the calibrated current per torque (τ_m = c /
    ratio); ``g`` g(q), ``p`` the momentum M q̇, ``ctq`` Cᵀ q̇; ``par`` dt, K_O, the
    inverse threshold velocity, then F. Friction in the velocity direction when moving,
    the least external torque at rest (module doc), blended by w = min(|q̇| / t, 1)."""
    n = len(dq)
    dt, K, inv_vt = par[0], par[1], par[2]
    integral, r, p0 = st[0], st[1], st[2]
    for k in range(n):
        t = c[k] / ratio[k]
        v = dq[k]
        fk = par[3 + k]
        u = abs(v) * inv_vt
        u = 1.0 if u > 1.0 else u
        s = t - g[k]
        s = fk if s > fk else -fk if s < -fk else s
        sg = 1.0 if v > 0.0 else -1.0 if v < 0.0 else 0.0 if v == 0.0 else v
        ik = integral[k] + (t - (u * fk * sg + (1.0 - u) * s) + ctq[k] - g[k] + r[k]) * dt
        integral[k] = ik
        r[k] = K * (p[k] - p0[k] - ik)
    if not wrench:
        return
    for attempt in range(2):
        if attempt == 0:              # Jᵀ w = r
            for i in range(n):
                for j in range(n):
                    a[i][j] = J[j][i]
                w[i] = r[i]
        else:                         # (J Jᵀ + 1e-6 I) w = J r
            for i in range(n):
                x = 0.0
                for k in range(n):
                    x += J[i][k] * r[k]
                w[i] = x
                for j in range(n):
                    x = 0.0
                    for k in range(n):
                        x += J[i][k] * J[j][k]
                    a[i][j] = x + 1e-6 if i == j else x
        det = 1.0
        for k in range(n):            # elimination, the pivot the largest |a_ik|, i ≥ k
            p, big = k, abs(a[k][k])
            for i in range(k + 1, n):
                x = abs(a[i][k])
                if x > big:
                    p, big = i, x
            if p != k:
                for j in range(n):
                    a[k][j], a[p][j] = a[p][j], a[k][j]
                w[k], w[p] = w[p], w[k]
                det = -det
            piv = a[k][k]
            det *= piv
            if piv == 0.0:
                break
            for i in range(k + 1, n):
                m = a[i][k] / piv
                for j in range(k + 1, n):
                    a[i][j] -= m * a[k][j]
                w[i] -= m * w[k]
        if attempt == 0 and not abs(det) > 1e-4:
            continue
        if det == 0.0:                # singular even damped (a non-finite J): no wrench
            for i in range(n):
                w[i] = math.nan
            return
        for i in range(n - 1, -1, -1):
            x = w[i]
            for j in range(i + 1, n):
                x -= a[i][j] * w[j]
            w[i] = x / a[i][i]
        return


OBSERVER = kernel(observer_step, signature=lambda t: t.void(*arrays(t, "r1 r1 r1 r1 r1 r1 r2 r1 w2 w2 w1"),
                                                              t.boolean))
