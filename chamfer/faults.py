"""Faults a scenario injects into what the robot senses (``inject:`` in a scenario).

The injector rewrites the raw sensed wrench, in task axes, before the run loop filters
it: a dropout (``value: 0 N``), a spike (``add: 40 N``), a dead channel (``value: nan``).
The program sees it only through its detectors, as it would a real sensor fault.
"""

from __future__ import annotations

import math

from chamfer.automata.loader import WRENCH_SIGNALS


class Injector:
    def __init__(self, injections, dt: float):
        # (start, end, wrench index, value or None, add or None); a zero duration is one tick
        self.items = [(i.at, i.at + max(i.duration, dt), WRENCH_SIGNALS.index(i.signal), i.value, i.add)
                      for i in injections]
        self.end = max((it[1] for it in self.items), default=-math.inf)

    def __call__(self, t: float, wrench) -> None:
        if t >= self.end:
            return
        for start, end, k, value, add in self.items:
            if start <= t < end:
                wrench[k] = value if value is not None else wrench[k] + add
