"""The safety supervisor: limits checked every tick, above the task program.

A violation sends the automaton to ``fault`` (where the robot holds still) and is
recorded as an event with its reason. It reads only sensed values, like the detectors:
the raw reading of the tick (all six channels: a non-finite one faults on the tick it
arrives, before any filter; a force over ``max_raw_force`` at once, so a one-tick spike
the filter would hide still stops the arm) and the filtered signals (``max_force``,
held for more than a tick by its nature, and the workspace), then the joint state.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np


@dataclass
class Limits:
    max_force: float = 200.0  # N, |f| of the filtered contact force
    # N, |f| of one raw reading: above the filtered limit, so the sensor's noise and the
    # ticks of a stiff impact do not trip it, well below what breaks a part or a sensor
    max_raw_force: float = 400.0
    workspace: float = 0.25  # m, half-width of the box around the task-frame origin
    # a joint this near its position limit (fraction of its range: 1.5° of the Kinova's
    # ±149° wrist, 1 mm of the AdeptOne's quill) faults: the real arm's hard stop or its
    # firmware's limit would stop it there, so a run that leans on the limit is no success
    joint_margin: float = 0.005


class SafetySupervisor:
    def __init__(self, limits: Limits | None = None, joint_limits=None, joint_names=(),
                 prismatic=()):
        """``joint_limits``: (lower, upper) positions per joint, or None (not checked);
        ``prismatic``: which joints are (their positions print in mm, the others in deg)."""
        self.limits = limits or Limits()
        self._lo = self._hi = None
        if joint_limits is not None:
            lo, hi = (np.asarray(a, float) for a in joint_limits)
            finite = np.isfinite(lo) & np.isfinite(hi)
            margin = self.limits.joint_margin * np.where(finite, hi - lo, 0.0)
            self._lo = np.where(finite, lo + margin, -np.inf)
            self._hi = np.where(finite, hi - margin, np.inf)
            self._lo_v, self._hi_v = self._lo.tolist(), self._hi.tolist()
            self._names = list(joint_names) or [f"joint {k + 1}" for k in range(len(lo))]
            self._prismatic = list(prismatic) or [False] * len(lo)
            self._joint_limits = (lo, hi)

    def check(self, signals: dict[str, float], q: np.ndarray, dq: np.ndarray,
              raw: np.ndarray | None = None) -> str | None:
        """The reason to stop, or None when everything is within limits.

        Reads the tick's raw wrench reading in task axes (fx fy fz tx ty tz), its signal
        set (filtered force, task-frame pose) and the joint state.
        """
        if raw is not None:
            reason = self._reading(raw)
            if reason:
                return reason
        f = signals["f_norm"]
        # Plain floats: a handful of joints, where each numpy call costs more than the test.
        qv = q.tolist()
        # NaN or inf anywhere survives a sum (and the force norm): one test on the good path.
        if not (math.isfinite(f) and math.isfinite(sum(qv) + sum(dq.tolist()))):
            if not math.isfinite(f):
                return "non-finite force/torque reading"
            return "non-finite joint state"
        if f > self.limits.max_force:
            return f"contact force {f:.1f} N above the limit {self.limits.max_force:.0f} N"
        if self._lo is not None:
            if _outside(qv, self._lo_v, self._hi_v):
                out = (q < self._lo) | (q > self._hi)
                k = int(np.argmax(out))
                limit = self._joint_limits[1 if q[k] > self._hi[k] else 0][k]
                scale, unit = (1e3, "mm") if self._prismatic[k] else (180 / math.pi, "deg")
                return (f"{self._names[k]} at {q[k] * scale:.1f} {unit}, at its limit "
                        f"({limit * scale:.1f} {unit})")
        x, y, z = signals["x"], signals["y"], signals["z"]
        # the sum, not the max: max() of a NaN and numbers is whichever comes first
        if not math.isfinite(x + y + z):
            return "non-finite tool pose"
        reach = max(abs(x), abs(y), abs(z))
        if reach > self.limits.workspace:
            return f"tool {reach * 1000:.0f} mm from the task frame, beyond the workspace limit"
        return None

    def _reading(self, raw: np.ndarray) -> str | None:
        fx, fy, fz, tx, ty, tz = raw.tolist()
        f = math.sqrt(fx * fx + fy * fy + fz * fz)
        if not math.isfinite(f + tx + ty + tz):
            k = int(np.argmax(~np.isfinite(raw)))
            return f"non-finite force/torque reading ({_WRENCH[k]} = {raw[k]})"
        if f > self.limits.max_raw_force:
            return (f"contact force reading {f:.1f} N above the raw limit "
                    f"{self.limits.max_raw_force:.0f} N")
        return None


_WRENCH = ("fx", "fy", "fz", "tx", "ty", "tz")


def _outside(values, lo, hi) -> bool:
    """Any value outside [lo, hi] (a loop: any() over a generator costs more here)."""
    for x, a, b in zip(values, lo, hi):
        if x < a or x > b:
            return True
    return False
