"""The command guard: the checks of every tick between the automaton and ``robot.write``.

``behaviour`` checks what the active state asks (the attractor, its velocity, the force
setpoints): a non-finite one is a fault, and the loop holds instead of handing it on.

Nothing non-finite or over its limit reaches a motor. A command within the effort
limits passes unchanged (the laws clip at the same limits); a value over its limit is
clipped; a non-finite value is a fault, and the motors get the last command that passed
(zero before the first), which holds the arm for the tick the supervisor needs to take
over with its hold. The same pass counts the ticks each joint's command sat at its
limit (``Saturation``): one kernel over the joints (``command_pass``, chamfer/jit.py),
numba's on the arrays or plain floats, where a saturated joint (the AdeptOne's quill
carries its weight above the wrist's smallest limit) made it a Python loop every tick.
"""

from __future__ import annotations

import math

import numpy as np

from chamfer.jit import arrays, kernel


class Saturation:
    """How often each joint's command sat at its effort limit (within 0.1 %): a task
    asking more force than the arm has where it is. Counted by ``CommandGuard.check``
    on the command the motors get (in ``tally``: an int64 array when the guard's kernel
    is compiled, else a list)."""

    def __init__(self, joint_names):
        self.names = list(joint_names)
        self.tally = [0] * len(self.names)

    @property
    def counts(self) -> list[int]:
        """Ticks at the limit, per joint."""
        return [int(c) for c in self.tally]

    def fractions(self, ticks: int) -> dict[str, float]:
        """joint -> fraction of ticks at the limit (only the joints that ever were)."""
        return {n: c / ticks for n, c in zip(self.names, self.counts) if c and ticks}


class CommandGuard:
    def __init__(self, effort_limit, joint_names):
        self.limit = effort_limit  # the robot's own array (the laws clip at it too)
        self.names = list(joint_names)
        self.saturation = Saturation(joint_names)
        self._passed = False  # a command has passed (``_last`` holds the last one)
        self._force_ok = None  # the force setpoints last found finite
        self.attractor: list | None = None  # the last behaviour's attractor, as a list
        self._lim = None  # (limits, saturation levels), at the first check
        self._pass = PASS.resolve()
        self._compiled = PASS.compiled

    @property
    def last(self) -> np.ndarray | None:
        return np.array(self._last, float) if self._passed else None

    def behaviour(self, b, state: str | None) -> str | None:
        """Why the behaviour may not reach the law, or None."""
        # NaN or inf anywhere survives a sum; plain floats: cheaper than np.sum. A state's
        # force setpoints are one array while it is active: checked when it changes.
        if b.force is not self._force_ok:
            if not math.isfinite(sum(b.force.tolist())):
                return f"non-finite attractor or force setpoint in state {state!r}"
            self._force_ok = b.force
        # kept for the loop, which hands the attractor on to the signals as this list
        self.attractor = a = b.attractor.tolist()
        if math.isfinite(sum(a) + sum(b.attractor_velocity.tolist())):
            return None
        return f"non-finite attractor or force setpoint in state {state!r}"

    def _limits(self, n: int) -> None:
        # read when the run starts (a test may lower a limit on a made run first)
        lim = np.asarray(self.limit, float)
        at = 0.999 * lim
        if self._compiled:
            self._lim, self._last = (lim, at), np.zeros(n)
            self.saturation.tally = np.asarray(self.saturation.tally, np.int64)
        else:
            self._lim, self._last = (lim.tolist(), at.tolist()), [0.0] * n

    def check(self, tau) -> tuple[np.ndarray, str | None]:
        """(the command to write, the reason to fault or None)."""
        if type(tau) is not np.ndarray or tau.dtype != np.float64:
            tau = np.asarray(tau, float)
        if self._lim is None:
            self._limits(len(tau))
        lim, at = self._lim
        if self._compiled:
            code = self._pass(tau, at, lim, self.saturation.tally, self._last, self._passed)
        else:
            code = self._pass(tau.tolist(), at, lim, self.saturation.tally, self._last, self._passed)
        if code == PASSED:
            self._passed = True
            return tau, None
        if code == CLIPPED:
            self._passed = True
            return np.array(self._last, float), None
        k = int(np.argmax(~np.isfinite(tau)))
        name = self.names[k] if k < len(self.names) else f"joint {k + 1}"
        if not self._passed:
            return np.zeros_like(tau), f"non-finite torque command on {name} ({tau[k]})"
        return np.array(self._last, float), f"non-finite torque command on {name} ({tau[k]})"


PASSED, CLIPPED, NOT_FINITE = range(3)   # what ``command_pass`` found


def command_pass(tau, at, lim, counts, last, passed):
    """The guard's pass over the command ``tau``: ``NOT_FINITE`` if a value is (NaN or
    inf anywhere survives the sum, taken in order as Python's ``sum``), then the joints
    at their saturation level ``at`` counted in ``counts`` (those of ``last``, the last
    command that passed, if one did: what the motors get instead); else the joints at
    ``at`` counted, ``tau`` copied into ``last``, clipped to ``lim`` where over it
    (``CLIPPED``) or as it is (``PASSED``). A kernel (chamfer/jit.py)."""
    n = len(last)
    s = 0.0
    for k in range(len(tau)):
        s += tau[k]
    if not math.isfinite(s):
        if passed:
            for k in range(n):
                x = last[k]
                if x >= at[k] or -x >= at[k]:
                    counts[k] += 1
        return NOT_FINITE
    code = PASSED
    for k in range(n):
        x, m = tau[k], lim[k]
        if x >= at[k] or -x >= at[k]:
            counts[k] += 1
            if x > m:
                x, code = m, CLIPPED
            elif x < -m:
                x, code = -m, CLIPPED
        last[k] = x
    return code


PASS = kernel(command_pass, signature=lambda t: t.int64(*arrays(t, "r1 r1 r1"), t.Array(t.int64, 1, "A"),
                                                          t.Array(t.float64, 1, "A"), t.boolean))
