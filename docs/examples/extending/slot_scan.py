"""Slot scan: the attractor sweeps back and forth along x or y at a constant speed,
±``amplitude`` about where the skill starts, for ``cycles`` full sweeps (a 1-D search
for a slot whose position is known in the other direction)."""

import numpy as np

from chamfer.skills import Param, Skill


class SlotScan(Skill):
    name = "slot_scan"
    params = {
        "axis": Param("choice", "x", "the task axis to sweep along", ("x", "y")),
        "amplitude": Param("length", None, "half-width of the sweep", positive=True),
        "speed": Param("speed", 10e-3, "attractor speed along the axis", positive=True),
        "cycles": Param("number", 3.0, "done after this many sweeps out and back", positive=True),
    }

    def _begin(self):
        self.row = ("x", "y").index(self.p["axis"])  # x and y lead every robot's task axes

    def attractor(self):
        a, v = self.p["amplitude"], self.p["speed"]
        s = v * self.elapsed                   # the path length so far
        if s >= self.p["cycles"] * 4 * a:      # back where it started, cycles times
            self.done = True
            return self.origin, self.still
        u = s % (4 * a)                        # 0 -> +a -> -a -> 0 along the axis
        offset, rate = (u, v) if u < a else (2 * a - u, -v) if u < 3 * a else (u - 4 * a, v)
        pose, vel = self.origin.copy(), np.zeros_like(self.origin)
        pose[self.row] += offset
        vel[self.row] = rate
        return pose, vel
