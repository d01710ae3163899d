"""Calibration of a current-driven arm against gravity (002 ch. 2).

Works on any ``CurrentModeArm`` and the nominal pinocchio model of the same arm; it
never sees the plant's truth. The pieces:

- ``sweep``: one joint driven at constant velocity from -100 deg to 100 deg and back, the
  others held at a posture (joint PID on nominal gains: the stand-in for the vendor's
  high-level velocity control 002 used); samples kept only within +-90 deg (the constant
  velocity part, eq. 2.2), both directions.
- ``fit_phase`` (eq. 2.10): the direction-averaged current as s sin(theta + delta); delta is
  ratio-free, so it can be compared with the model's before any ratio is known.
- ``correct_com``: COM coordinates moved until the model's phases match the measured
  ones, stage by stage from the last link back (002 §2.3): each stage's coordinates are
  fitted with the links after it already corrected.
- ``fit_ratio_friction`` (eq. 2.7): I = r tau + f dir by least squares, tau the corrected
  model's gravity torque at the measured q; with r given (joints without gravity torque,
  §2.4), f alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .current_mode import CurrentModeArm

DEG = math.pi / 180.0


@dataclass
class Sweep:
    joint: int
    posture: np.ndarray       # the held configuration (the swept joint's entry unused)
    q: np.ndarray             # (N, n) measured positions
    current: np.ndarray       # (N,) measured current of the swept joint
    direction: np.ndarray     # (N,) +1 / -1


class JointServo:
    """PID per joint in torque units with the nominal model's gravity fed forward, out
    through nominal current/torque ratios: tracking only needs to be good, not exact (the
    measurement is the current that really flowed, whatever produced it)."""

    def __init__(self, model: pin.Model, ratio_guess, dt: float, bandwidth: float = 4.0):
        self.model, self.data = model, model.createData()
        self.ratio = np.asarray(ratio_guess, float)
        self.dt = dt
        w = 2 * math.pi * bandwidth
        h = np.diag(pin.crba(model, self.data, pin.neutral(model)))
        # light joints get a floor on their gains: friction would otherwise leave them
        # radians off target (the wrist roll carries 2e-4 kg m^2)
        self.kp = np.maximum(h * w * w, 5.0)
        self.kd = np.minimum(np.maximum(2 * h * w, 0.05), 0.5 * h / dt + 0.05)
        self.ki = 3.0 * self.kp
        self._gains = list(zip(self.kp.tolist(), self.kd.tolist(), self.ki.tolist(), self.ratio.tolist()))
        self._sum = [0.0] * model.nv   # the integral of the error, per joint

    @property
    def integral(self) -> np.ndarray:
        return np.array(self._sum)

    def current(self, q, dq, q_ref, dq_ref) -> list:
        """The currents (a list) for measured ``q``, ``dq`` (arrays) and references
        ``q_ref``, ``dq_ref`` (sequences): per joint in plain floats, the arithmetic of
        ``ratio * (kp e + kd (dq_ref - dq) + ki integral + g(q))`` on arrays, in its order."""
        g = pin.computeGeneralizedGravity(self.model, self.data, q).tolist()
        dt, acc, out = self.dt, self._sum, []
        for i, (qi, dqi, qr, dqr, gi, (kp, kd, ki, r)) in enumerate(
                zip(q.tolist(), dq.tolist(), q_ref, dq_ref, g, self._gains)):
            e = qr - qi
            acc[i] = x = acc[i] + e * dt
            out.append(r * (kp * e + kd * (dqr - dqi) + ki * x + gi))
        return out


def _run(arm, servo, ref, ticks, record=None):
    for k in range(ticks):
        fb = arm.read()
        q_ref, dq_ref = ref(k)
        arm.write(servo.current(fb.q, fb.dq, q_ref, dq_ref))
        if record is not None:
            record(fb)
    return fb


def sweep(arm: CurrentModeArm, servo: JointServo, posture, joint: int, speed: float = 0.5,
          start: float = 100 * DEG, measure: float = 90 * DEG, settle: float = 0.5) -> Sweep:
    """Constant-velocity sweep of ``joint`` over [-start, start], both directions."""
    dt = arm.dt
    fb = arm.read()
    q_from = fb.q.copy()
    q_to = np.array(posture, float)
    q_to[joint] = -start
    T = max(1.0, float(np.abs(q_to - q_from).max()) / (0.5 * speed) * 0.5)
    n = int(T / dt)

    span = (q_to - q_from).tolist()
    start_q = q_from.tolist()

    def move(k):  # smooth point-to-point (minimum jerk) to the sweep's start
        s = min(k / n, 1.0)
        b = 10 * s**3 - 15 * s**4 + 6 * s**5
        db = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
        return [a + b * d for a, d in zip(start_q, span)], [db * d for d in span]

    _run(arm, servo, move, n + int(settle / dt))
    qs, cs, ds = [], [], []
    held = q_to.tolist()
    for sign in (1.0, -1.0):
        a = -sign * start
        m = int(2 * start / speed / dt)

        def ramp(k, a=a, sign=sign, m=m):
            q = list(held)
            q[joint] = a + sign * speed * dt * min(k, m)
            dq = [0.0] * len(q)
            dq[joint] = sign * speed if k < m else 0.0
            return q, dq

        def keep(fb, sign=sign):
            if abs(fb.q[joint]) <= measure and fb.dq[joint] * sign > 0.5 * speed:
                qs.append(fb.q)
                cs.append(fb.current[joint])
                ds.append(sign)

        _run(arm, servo, ramp, m + int(settle / dt), keep)
    return Sweep(joint, np.array(posture, float), np.array(qs), np.array(cs), np.array(ds))


# -- fits ------------------------------------------------------------------------------

def fit_phase(s: Sweep) -> tuple[float, float]:
    """Eq. 2.10 on both directions at once: I = a sin theta + b cos theta + c dir (the
    c column is the friction, cancelled as 002 does by averaging the two directions).
    Returns (scale s, phase delta) with I ~ s sin(theta + delta)."""
    th = s.q[:, s.joint]
    A = np.column_stack([np.sin(th), np.cos(th), s.direction])
    (a, b, _), *_ = np.linalg.lstsq(A, s.current, rcond=None)
    return math.hypot(a, b), math.atan2(b, a)


def model_phase(model: pin.Model, data, s: Sweep) -> tuple[float, float]:
    """(scale, phase) the model predicts for sweep ``s`` as torque (its gravity torque on
    the swept joint is a sin theta + b cos theta: two evaluations give it)."""
    q = s.posture.copy()
    q[s.joint] = 0.0
    b = pin.computeGeneralizedGravity(model, data, q)[s.joint]
    q[s.joint] = 0.5 * math.pi
    a = pin.computeGeneralizedGravity(model, data, q)[s.joint]
    return math.hypot(a, b), math.atan2(b, a)


def gravity_torque(model: pin.Model, s: Sweep) -> np.ndarray:
    data = model.createData()
    return np.array([pin.computeGeneralizedGravity(model, data, q)[s.joint] for q in s.q])


def fit_ratio_friction(model: pin.Model, sweeps: list[Sweep], ratio: float | None = None):
    """Eq. 2.7 over all sweeps of one joint: (r, f) minimising sum (I - (r tau + f dir))^2,
    or f alone for a given r."""
    tau = np.concatenate([gravity_torque(model, s) for s in sweeps])
    cur = np.concatenate([s.current for s in sweeps])
    dirs = np.concatenate([s.direction for s in sweeps])
    if ratio is None:
        (r, f), *_ = np.linalg.lstsq(np.column_stack([tau, dirs]), cur, rcond=None)
        return float(r), float(f)
    return float(ratio), float(np.mean((cur - ratio * tau) * dirs))


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def _signature(pairs, sweeps):
    """The ratio-free part of a stage's sweeps: every phase, and the log of each scale
    relative to the first sweep of the same joint (same actuator, so r cancels). Phases
    alone leave one direction unseen on the wrist (all moments scaled together keep
    every angle); the scale ratios see it."""
    out = [p for _, p in pairs]
    first: dict[int, float] = {}
    for (a, _), s in zip(pairs, sweeps):
        if s.joint in first:
            out.append(math.log(a / first[s.joint]))
        else:
            first[s.joint] = a
    return np.array(out)


def correct_com(model: pin.Model, stages, sweeps: list[Sweep], apply, iters: int = 10,
                step: float = 1e-4) -> dict:
    """Gauss-Newton on the sweeps' ratio-free signature (phases, eq. 2.10, and scale
    ratios), stage by stage. ``stages``: (coordinates [(body, axis)], joints whose sweeps
    see them), last link first; ``apply(model, {body: offset})`` moves COMs. Each stage
    is fitted with the stages before it already applied. Returns {body: offset} (m)."""
    offsets: dict[str, np.ndarray] = {}

    for coords, used in stages:
        mine = [s for s in sweeps if s.joint in used]
        n_phase = len(mine)
        measured = _signature([fit_phase(s) for s in mine], mine)

        def signature(x):
            extra: dict[str, np.ndarray] = {}
            for (b, a), v in zip(coords, x):
                extra.setdefault(b, np.zeros(3))[a] += v
            m = model.copy()
            apply(m, {b: offsets.get(b, np.zeros(3)) + extra.get(b, np.zeros(3))
                      for b in set(offsets) | set(extra)})
            d = m.createData()
            return _signature([model_phase(m, d, s) for s in mine], mine)

        def residual(x):
            r = measured - signature(x)
            r[:n_phase] = _wrap(r[:n_phase])
            return r

        x = np.zeros(len(coords))
        for _ in range(iters):
            r = residual(x)
            J = np.empty((len(r), len(coords)))
            for j in range(len(coords)):
                xp = x.copy()
                xp[j] += step
                J[:, j] = (r - residual(xp)) / step
            dx, *_ = np.linalg.lstsq(J, r, rcond=None)
            x += dx
            if np.abs(dx).max() < 1e-7:
                break
        for (b, a), v in zip(coords, x):
            offsets.setdefault(b, np.zeros(3))[a] += v
    return offsets
