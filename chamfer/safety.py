"""The safety supervisor: limits checked every tick, above the task program.

A violation sends the automaton to ``fault`` (where the robot holds still) and is
recorded as an event with its reason. It reads only sensed values, like the detectors:
the raw reading of the tick (all six channels: a non-finite one faults on the tick it
arrives, before any filter; a force over ``max_raw_force`` at once, so a one-tick spike
the filter would hide still stops the arm) and the filtered signals (``max_force``,
held for more than a tick by its nature, and the workspace), then the joint state: each
joint off its position limits and no faster than its speed limit (the robot's published
speed: a sensed speed beyond it is no motion the real arm can make, e.g. the simulator's
contact solver throwing a joint, so what follows it is no evidence for an event).
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np

from chamfer.jit import arrays, kernel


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
    # a joint faults above this multiple of its speed limit (the robot's published speed,
    # its MJCF's velocity_limit). Not 1: the simulated Gen3 Lite's light wrist (joint 6,
    # 3.2 rad/s) passes its limit for some ticks in nominal runs (to 4.2 rad/s in
    # peg_in_hole, past 6.4 in forward_clutch: the law on that joint, which the real arm would
    # not do), and a peg_in_hole seed that assembles takes a one-tick 3.3x throw of
    # joint 5; the contact solver's throw at the too-tight hole's edge (joints 4-6 at
    # 7-11 rad/s, joint 5 5.5x) faults, as a wrist at 40 rad/s (12.7x) does
    joint_speed_factor: float = 3.5


class SafetySupervisor:
    def __init__(self, limits: Limits | None = None, joint_limits=None, joint_names=(),
                 prismatic=(), joint_speeds=None):
        """``joint_limits``: (lower, upper) positions per joint, or None (not checked);
        ``joint_speeds``: each joint's speed limit (rad/s, m/s), or None (not checked);
        ``prismatic``: which joints are (their positions print in mm, the others in deg)."""
        self.limits = limits or Limits()
        self._lo = self._hi = self._vmax = None
        self._bounds = None  # (lo, hi, vmin, vmax) for limits_broken, at the first check
        self._broken = BROKEN.resolve()
        self._compiled = BROKEN.compiled
        n = len(joint_limits[0]) if joint_limits is not None else (
            len(joint_speeds) if joint_speeds is not None else 0)
        self._names = list(joint_names) or [f"joint {k + 1}" for k in range(n)]
        self._prismatic = list(prismatic) or [False] * n
        if joint_speeds is not None:
            self._vmax = self.limits.joint_speed_factor * np.asarray(joint_speeds, float)
        if joint_limits is not None:
            lo, hi = (np.asarray(a, float) for a in joint_limits)
            finite = np.isfinite(lo) & np.isfinite(hi)
            margin = self.limits.joint_margin * np.where(finite, hi - lo, 0.0)
            self._lo = np.where(finite, lo + margin, -np.inf)
            self._hi = np.where(finite, hi - margin, np.inf)
            self._joint_limits = (lo, hi)

    def check(self, signals: dict[str, float], q: np.ndarray, dq: np.ndarray,
              raw: np.ndarray | None = None) -> str | None:
        """The reason to stop, or None when everything is within limits.

        Reads the tick's raw wrench reading in task axes (fx fy fz tx ty tz), its signal
        set (filtered force, task-frame pose) and the joint state; ``q``, ``dq`` and
        ``raw`` are float64 arrays, as the robot reads them (the compiled kernel refuses
        a list or another dtype with a TypeError).

        One pass (``limits_broken``, a kernel: numba's on the arrays, or plain floats):
        the good path is a few comparisons; only a violation builds its message
        (``_why``).
        """
        lim = self.limits  # read each tick: a test may lower a limit on a made run
        if self._bounds is None:
            self._bounds = self._joint_bounds(len(q))
        if self._compiled:  # the robot's own float64 arrays, as the compilation takes them
            lo, hi, vmin, vmax = self._bounds
            # the call written out (no argument tuples made and unpacked): it runs every tick
            code = self._broken(_NO_READING if raw is None else raw, q, dq, signals["f_norm"], signals["x"],
                                signals["y"], signals["z"], lim.max_raw_force, lim.max_force, lim.workspace,
                                lo, hi, vmin, vmax)
        else:  # as Python, on lists (``_broken`` is limits_broken itself)
            code = self._broken(_NO_READING_V if raw is None else raw.tolist(), q.tolist(), dq.tolist(),
                                signals["f_norm"], signals["x"], signals["y"], signals["z"],
                                lim.max_raw_force, lim.max_force, lim.workspace, *self._bounds_v)
        return None if code == OK else self._why(code, signals, q, dq, raw)

    def _joint_bounds(self, n: int) -> tuple:
        """lo, hi, vmin, vmax per joint for ``limits_broken`` (infinite where not checked)."""
        inf = np.full(n, np.inf)
        lo, hi = (-inf, inf) if self._lo is None else (self._lo, self._hi)
        vmin, vmax = (-inf, inf) if self._vmax is None else (-self._vmax, self._vmax)
        bounds = (lo, hi, vmin, vmax)  # float64 already (__init__'s arrays, infinities)
        self._bounds_v = tuple(a.tolist() for a in bounds)
        return bounds

    def _why(self, code: int, signals, q, dq, raw) -> str:
        lim = self.limits
        if code == RAW:
            return self._reading(raw)
        if code == FORCE_NOT_FINITE:
            return "non-finite force/torque reading"
        if code == JOINTS_NOT_FINITE:
            return "non-finite joint state"
        if code == FORCE:
            f = signals["f_norm"]
            return f"contact force {f:.1f} N above the limit {lim.max_force:.0f} N"
        if code == POSITION:
            return self._position(q)
        if code == SPEED:
            return self._speed(dq)
        if code == POSE_NOT_FINITE:
            return "non-finite tool pose"
        reach = max(abs(signals["x"]), abs(signals["y"]), abs(signals["z"]))
        return f"tool {reach * 1000:.0f} mm from the task frame, beyond the workspace limit"

    def _position(self, q) -> str:
        out = (q < self._lo) | (q > self._hi)
        k = int(np.argmax(out))
        limit = self._joint_limits[1 if q[k] > self._hi[k] else 0][k]
        scale, unit = (1e3, "mm") if self._prismatic[k] else (180 / math.pi, "deg")
        return (f"{self._names[k]} at {q[k] * scale:.1f} {unit}, at its limit "
                f"({limit * scale:.1f} {unit})")

    def _speed(self, dq) -> str:
        k = int(np.argmax(np.abs(dq) > self._vmax))
        unit = "m/s" if self._prismatic[k] else "rad/s"
        return (f"{self._names[k]} moving at {abs(dq[k]):.2f} {unit}, above its speed "
                f"limit {self._vmax[k]:.2f} {unit}")

    def _reading(self, raw: np.ndarray) -> str:
        """Why ``limits_broken`` refused the raw reading: a non-finite channel, else (a
        force so large its norm overflows, too) a force over the raw limit."""
        finite = np.isfinite(raw)
        if not finite.all():
            k = int(np.argmax(~finite))
            return f"non-finite force/torque reading ({_WRENCH[k]} = {raw[k]})"
        fx, fy, fz = raw.tolist()[:3]
        f = math.sqrt(fx * fx + fy * fy + fz * fz)  # as limits_broken computes it
        return f"contact force reading {f:.1f} N above the raw limit {self.limits.max_raw_force:.0f} N"


_WRENCH = ("fx", "fy", "fz", "tx", "ty", "tz")


# what ``limits_broken`` finds, in the order it looks
OK, RAW, FORCE_NOT_FINITE, JOINTS_NOT_FINITE, FORCE, POSITION, SPEED, POSE_NOT_FINITE, WORKSPACE = range(9)
_NO_READING_V = [0.0] * 6   # check() without a raw reading: nothing to find in it
_NO_READING = np.zeros(6)


def limits_broken(raw, q, dq, f, x, y, z, max_raw_force, max_force, workspace, lo, hi, vmin, vmax):
    """Which limit the tick breaks first (``OK``: none), for ``SafetySupervisor.check``:
    the raw reading (a non-finite channel or a force over ``max_raw_force``), the
    filtered force ``f``, the joint state (finite, ``lo``..``hi``, ``vmin``..``vmax``),
    the tool's task-frame position ``x``, ``y``, ``z`` (finite, within ``workspace``).
    A kernel (chamfer/jit.py): plain floats, NaN or inf anywhere surviving a sum."""
    fx, fy, fz = raw[0], raw[1], raw[2]
    fr = math.sqrt(fx * fx + fy * fy + fz * fz)
    if not math.isfinite(fr + raw[3] + raw[4] + raw[5]) or fr > max_raw_force:
        return RAW
    sq = 0.0
    for k in range(len(q)):
        sq += q[k]
    sd = 0.0
    for k in range(len(dq)):
        sd += dq[k]
    if not math.isfinite(f):
        return FORCE_NOT_FINITE
    if not math.isfinite(sq + sd):
        return JOINTS_NOT_FINITE
    if f > max_force:
        return FORCE
    for k in range(min(len(q), len(lo))):  # the joints both have (zip's)
        if q[k] < lo[k] or q[k] > hi[k]:
            return POSITION
    for k in range(min(len(dq), len(vmin))):
        if dq[k] < vmin[k] or dq[k] > vmax[k]:
            return SPEED
    # the sum, not the max: max() of a NaN and numbers is whichever comes first
    if not math.isfinite(x + y + z):
        return POSE_NOT_FINITE
    if max(abs(x), abs(y), abs(z)) > workspace:
        return WORKSPACE
    return OK


BROKEN = kernel(limits_broken, signature=lambda t: t.int64(*arrays(t, "r1 r1 r1"), *[t.float64] * 7,
                                                           *arrays(t, "r1 r1 r1 r1")))
