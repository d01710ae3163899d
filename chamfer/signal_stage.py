"""The signal stage of the tick: what the robot sensed, as the flat signal set the
detectors read (DESIGN.md "One tick", step 3; ``automata/signals.py`` names the signals).

    wrench (world) → task frame → injected sensor faults → low-pass filter ─┐
    pose, velocity (task frame) ────────────────────────────────────────────┼→ signals
    joint state, Jacobian → the wrist's turning room (rz_room_up/down) ─────┘

The filter is first order (contact forces of a stiff simulated contact, like a real F/T
sensor's, are noisy at 1 kHz). A reading that is not finite never enters it: the filter
keeps its last value, and the supervisor faults on the raw reading of that very tick
(``raw``). The attractor the behaviour chose joins the set after the controller phase,
so the detectors of the next tick see it. The filter, the law's rows, f_norm and the
wrist's room are one kernel (``stage``, chamfer/jit.py): numba's on the arrays, or plain
floats on lists, the same numbers.

The same class serves the run loop and the tests of the automata (no filter, no frame).
"""

from __future__ import annotations

import math

import numpy as np

from chamfer.automata.signals import WRENCH, attractor_name, signal_names, velocity_name
from chamfer.jit import arrays, kernel

from .faults import Injector


class SignalStage:
    """Fills one signal dict in place, tick by tick.

    ``signals``: the dict to fill (the executor's environment in a run, so nothing is
    copied); a new one when None. ``rotation``: the 6×6 world-to-task rotation of the
    wrench (None: the wrench is given in task axes). ``cutoff``: the filter's corner
    frequency (Hz) at period ``dt`` (None: no filter). ``inject``: the scenario's sensor
    faults (``inject:``). ``joint_limits``: (lower, upper) joint positions, for the
    wrist's room (None: no rz_room signals are computed). ``law_rows``: the rows of the
    filtered reading the control law reads (the robot's task rows), as ``law_wrench``.
    """

    def __init__(self, axes, *, signals: dict | None = None, rotation=None,
                 cutoff: float | None = None, dt: float = 1e-3, inject=(), joint_limits=None,
                 law_rows=None):
        self.axes = tuple(axes)
        if signals is None:
            signals = dict.fromkeys(signal_names(self.axes), 0.0)
            del signals["t_state"]  # the executor's own
        self.signals = signals
        self.R6t = None if rotation is None else np.asarray(rotation, float)
        if self.R6t is not None and self.R6t.tolist() == np.eye(6).tolist():
            self.R6t = None  # an unturned task frame: the reading is in task axes already
        self.alpha = None if cutoff is None else 1.0 - math.exp(-2 * math.pi * cutoff * dt)
        self.injector = Injector(inject, dt) if inject else None
        self.raw = np.zeros(6)      # this tick's reading in task axes, injected faults included
        # the kernel's output: the filtered reading (the filter's state: what detectors and
        # laws see, ``wrench``), f_norm, rz_room_up and rz_room_down
        self._stage, self._compiled = STAGE.resolve(), STAGE.compiled
        self._vals = np.zeros(9)
        self.wrench = self._vals[:6]
        # its task rows for the law: one array, rewritten each tick (a law reads it in its
        # compute and keeps no reference; controllers/base.py)
        self._rows = np.array(range(6) if law_rows is None else law_rows, dtype=np.intp)
        self.law_wrench = np.zeros(len(self._rows))
        self.contact = np.zeros(3)  # the filtered true force, while faults are injected
        self.peak = 0.0             # N, of the filtered contact force (without injected faults)
        self._vel = [velocity_name(a) for a in self.axes]
        self._set_attractor = stores(attractor_name(a) for a in self.axes)
        self._room = _WristRoom(self.axes, joint_limits) if joint_limits is not None else None
        # the wrist, the rz row and the wrist's limits, for the kernel (wrist -1: none)
        self._wrist = np.array([-1.0, 0.0, 0.0, 0.0])
        self._has_wrist = False
        self._no_q, self._no_J = np.zeros(1), np.zeros((1, 1))
        self._filled(False)
        if not self._compiled:   # as Python, on lists: their state, the arrays written from it
            self._vals_v, self._rows_v, self._law_v = [0.0] * 9, self._rows.tolist(), [0.0] * len(self._rows)

    def _filled(self, room: bool) -> None:
        """The names the pose, the velocity and the kernel's output fill."""
        self._set = stores(self.axes, self._vel,
                           (*WRENCH, "f_norm", *(("rz_room_up", "rz_room_down") if room else ())))

    def start(self, t, pose, velocity, wrench, q=None, J=None) -> dict:
        """The first tick's signals: the reading unfiltered, the attractor at the tool."""
        self.raw[:] = self._task(wrench)
        if self._room is not None and self._room.find_wrist(J):
            r = self._room
            self._wrist[:] = (r.wrist, r.rz, r.lo[r.wrist], r.hi[r.wrist])
            self._has_wrist = True
            self._filled(True)
        self._run(self.raw, -1.0, q, J, t, pose, velocity)   # no filter: the reading itself
        self.attractor(pose)
        return self.signals

    def update(self, t, pose, velocity, wrench, q=None, J=None) -> dict:
        raw = self._task(wrench)
        if self.injector is not None:
            # the peak is the part's, not the faked sensor's: filter the truth too
            self.contact += self.alpha * (raw[:3] - self.contact)
            self.injector(t, raw)
        self.raw = raw
        f = self._run(raw, -1.0 if self.alpha is None else self.alpha, q, J, t, pose, velocity)
        if self.injector is not None:
            f = math.sqrt(self.contact @ self.contact)
        if f > self.peak:
            self.peak = f
        return self.signals

    def _run(self, raw, alpha, q, J, t, pose, velocity) -> float:
        """The kernel on this tick's reading, its output into the signals with ``t``, the
        pose and the velocity (lists or arrays). Returns f_norm."""
        if not self._has_wrist:
            q, J = self._no_q, self._no_J
        elif type(J) is not np.ndarray or type(q) is not np.ndarray:
            q, J = np.asarray(q, float), np.asarray(J, float)
        if self._compiled:
            self._stage(raw, alpha, self._vals, self._rows, self.law_wrench, q, J, self._wrist)
            v = self._vals.tolist()
        else:
            v = self._vals_v
            self._stage(np.asarray(raw, float).tolist(), alpha, v, self._rows_v, self._law_v,
                        np.asarray(q, float).tolist(), np.asarray(J, float).tolist(), self._wrist.tolist())
            self._vals[:] = v
            self.law_wrench[:] = self._law_v
        return self._fill(t, pose, velocity, v)

    def _fill(self, t, pose, velocity, v) -> float:
        s = self.signals
        s["t"] = t
        if type(pose) is not list:
            pose = np.asarray(pose, float).tolist()
        if type(velocity) is not list:
            velocity = np.asarray(velocity, float).tolist()
        self._set(s, pose, velocity, v)
        return v[6]

    def attractor(self, attractor) -> None:
        """The behaviour's attractor (an array, or a list of floats), as the signals
        ``a<axis>``."""
        if type(attractor) is not list:
            attractor = np.asarray(attractor, float).tolist()
        self._set_attractor(self.signals, attractor)

    def _task(self, wrench) -> np.ndarray:
        if self.R6t is not None:
            return self.R6t.dot(wrench)  # ndarray.dot: @'s BLAS call with less dispatch
        # the robot's reading itself (a new array each tick, RobotState), unless the
        # injected faults are to change it
        return np.asarray(wrench, float) if self.injector is None else np.array(wrench, float)


def stage(raw, alpha, vals, rows, law, q, J, wrist):
    """The six channels ``raw`` through the first-order filter whose state (its last
    output) is ``vals[:6]``, in place, unless one is not finite (NaN or inf anywhere
    survives the sum): then it keeps its value and the filter never sees the reading
    (``alpha`` < 0: no filter, the reading itself). ``law``: the state's ``rows``.
    ``vals[6]``: f_norm; ``vals[7:9]``: rz_room_up, rz_room_down, the wrist joint's room
    (``q`` against its limits) over its share of the tool's yaw rate (``J``'s rz row),
    when ``wrist`` names one (its index, the rz row, the joint's limits; index -1: none).
    A kernel (chamfer/jit.py)."""
    if alpha < 0.0:
        for k in range(6):
            vals[k] = raw[k]
    else:
        s = raw[0] + raw[1] + raw[2] + raw[3] + raw[4] + raw[5]
        if math.isfinite(s):
            for k in range(6):
                vals[k] = vals[k] + alpha * (raw[k] - vals[k])
    for k in range(len(rows)):
        law[k] = vals[rows[k]]
    vals[6] = math.sqrt(vals[0] * vals[0] + vals[1] * vals[1] + vals[2] * vals[2])
    k = int(wrist[0])
    if k < 0:
        return
    rate = J[int(wrist[1])][k]
    if rate == 0.0:  # the wrist no longer turns the tool (a singular pose)
        vals[7], vals[8] = 0.0, 0.0
        return
    qk = q[k]
    up, down = wrist[3] - qk, qk - wrist[2]
    if rate < 0:
        up, down = down, up
    vals[7], vals[8] = up / abs(rate), down / abs(rate)


STAGE = kernel(stage, signature=lambda t: t.void(*arrays(t, "r1"), t.float64, *arrays(t, "w1 i1 w1 r1 r2 r1")))


class _WristRoom:
    """Which joint is the wrist (rz_room_up/down: the tool's turn about z left before its
    wrist meets a position limit, the wrist joint's room over its share of the tool's
    yaw rate, in ``stage``)."""

    def __init__(self, axes, joint_limits):
        self.rz = axes.index("rz") if "rz" in axes else None
        self.travel_rows = [i for i, a in enumerate(axes) if a in ("x", "y", "z")]
        self.lo, self.hi = (np.asarray(a, float).tolist() for a in joint_limits)
        self.wrist: int | None = None

    def find_wrist(self, J) -> bool:
        """The wrist: the joint with the most yaw per metre of tool travel (a SCARA's j1
        and j2 turn the tool too, but carry it round; the wrist turns it in place).
        Whether there is one."""
        if self.rz is None or J is None:
            return False
        J = np.asarray(J, float)
        travel = np.linalg.norm(J[self.travel_rows], axis=0)
        self.wrist = int(np.argmax(np.abs(J[self.rz]) / (travel + 1e-3)))
        return True


def stores(*groups):
    """``store(d, *lists)``: ``d[name] = lists[i][j]`` for the j-th name of ``groups[i]``,
    in order, as one function of constant stores made for these names. The signal set is
    filled twice a tick, where ``dict.update`` of zipped pairs costs about twice as much
    (a tuple made and taken apart per name)."""
    groups = [tuple(g) for g in groups]
    args = [f"v{i}" for i in range(len(groups))]
    body = [f"d[{name!r}] = {a}[{j}]" for a, names in zip(args, groups) for j, name in enumerate(names)]
    src = f"def store(d, {', '.join(args)}):\n    " + "\n    ".join(body or ["pass"]) + "\n"
    namespace: dict = {}
    exec(compile(src, "<signal stores>", "exec"), namespace)
    return namespace["store"]
