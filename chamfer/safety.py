"""The safety supervisor: limits checked every tick, above the task program.

A violation sends the automaton to ``fault`` (where the robot holds still) and is
recorded as an event. It reads only sensed values, like the detectors.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np


@dataclass
class Limits:
    max_force: float = 200.0  # N, |f| of the sensed contact force
    workspace: float = 0.25  # m, half-width of the box around the task-frame origin


class SafetySupervisor:
    def __init__(self, limits: Limits | None = None):
        self.limits = limits or Limits()

    def check(self, signals: dict[str, float], q: np.ndarray, dq: np.ndarray) -> str | None:
        """The reason to stop, or None when everything is within limits.

        Reads the tick's signal set (filtered force, task-frame pose) and the joint state.
        """
        f = signals["f_norm"]
        # NaN or inf anywhere survives a sum (and the force norm): one test on the good path.
        if not (math.isfinite(f) and math.isfinite(q.sum() + dq.sum())):
            if not math.isfinite(f):
                return "non-finite force/torque reading"
            return "non-finite joint state"
        if f > self.limits.max_force:
            return f"contact force {f:.1f} N above the limit {self.limits.max_force:.0f} N"
        reach = max(abs(signals["x"]), abs(signals["y"]), abs(signals["z"]))
        if reach > self.limits.workspace:
            return f"tool {reach * 1000:.0f} mm from the task frame, beyond the workspace limit"
        return None
