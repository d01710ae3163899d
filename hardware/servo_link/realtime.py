"""What a 1 kHz loop in CPython needs from the process: no collector pauses, tight sleeps,
and (optionally, where the OS allows it) real-time priority.

``RealtimeSection`` is entered when the loop starts and left when it ends, so the
collector is only off while the loop runs: a full collection of a process holding
MuJoCo and pinocchio objects takes milliseconds, more than a servo period. Objects that
exist at entry are frozen (never scanned); reference counting still frees the loop's
temporaries, and the few cycles it makes wait for the exit.
"""

from __future__ import annotations

import ctypes
import gc
import os
import time

PR_SET_TIMERSLACK = 29


def _set_timerslack(ns: int) -> bool:
    """Linux rounds every sleep up by the timer slack (50 µs by default): set it to ns."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(PR_SET_TIMERSLACK, ctypes.c_ulong(ns), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


class RealtimeSection:
    """Context manager; ``rt=True`` also asks for SCHED_FIFO (priority ``priority``).

    ``self.rt`` says whether real-time priority is on now, ``self.granted`` whether it
    was granted at entry (it needs CAP_SYS_NICE)."""

    def __init__(self, rt: bool = False, priority: int = 20):
        self.want_rt, self.priority = rt, priority
        self.rt = self.granted = False
        self._gc_was_enabled = True
        self._policy = None

    def __enter__(self):
        self._gc_was_enabled = gc.isenabled()
        gc.collect()
        gc.freeze()
        gc.disable()
        _set_timerslack(1)
        if self.want_rt and hasattr(os, "sched_setscheduler"):
            try:
                self._policy = (os.sched_getscheduler(0), os.sched_getparam(0))
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self.priority))
                self.rt = self.granted = True
            except (PermissionError, OSError):
                self.rt = False
        return self

    def __exit__(self, *exc):
        if self.rt and self._policy is not None:
            try:
                os.sched_setscheduler(0, self._policy[0], self._policy[1])
            except OSError:
                pass
            self.rt = False
        _set_timerslack(50_000)
        gc.unfreeze()
        if self._gc_was_enabled:
            gc.enable()
        return False


def wait_until(deadline: float, spin: float = 0.0002, clock=time.monotonic) -> None:
    """Sleep until ``spin`` s before ``deadline`` (clock seconds), then busy-wait the rest:
    a sleep can overshoot by tens of µs; the spin does not."""
    rest = deadline - clock()
    if rest > spin:
        time.sleep(rest - spin)
    while clock() < deadline:
        pass
