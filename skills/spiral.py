"""Archimedean spiral search in the task x-y plane (004 §4.3: "the search in x-y
coordinates is conducted as a spiral, so as to avoid wasting search time due to
accelerations and decelerations of a raster pattern").

r = a·θ with a = pitch / 2π. Every point of the disc lies within pitch/2 of the path, so a
hole whose centre may sit anywhere is visited when pitch/2 is below the radial clearance
(hole radius − peg radius). By default pitch = 1.5 × clearance: a 25 % margin for the
attractor-to-part lag of soft springs. The attractor moves at a constant path speed.
"""

import math

import numpy as np

from .base import Param, Skill


def _arc_length(a: float, th: float) -> float:
    """Arc length of r = a·θ from 0 to θ."""
    return 0.5 * a * (th * math.sqrt(1.0 + th * th) + math.asinh(th))


class Spiral(Skill):
    name = "spiral"
    params = {
        "clearance": Param("length", None, "radial clearance, hole radius minus peg radius"),
        "pitch": Param("length", 0.0, "distance between turns; 0: 1.5 × clearance"),
        "speed": Param("speed", 0.01, "attractor speed along the path"),
        "max_radius": Param("length", None, "search ends (done) at this radius"),
    }

    def _begin(self):
        pitch = self.p["pitch"] or 1.5 * self.p["clearance"]
        if pitch <= 0:
            raise ValueError("spiral pitch must be positive")
        self.a = pitch / (2 * math.pi)
        self.theta = 0.0

    def _theta_at(self, s: float) -> float:
        # Newton on arc_length(θ) = s, warm-started from the last θ: two steps suffice
        # at 1 kHz because θ changes little per tick.
        th = self.theta or math.sqrt(2.0 * s / self.a)
        for _ in range(3):
            th -= (_arc_length(self.a, th) - s) / (self.a * math.sqrt(1.0 + th * th))
            th = max(th, 0.0)
        return th

    def offset(self, s: float) -> tuple[float, float, float, float]:
        """Point (dx, dy) from the centre and velocity (vx, vy) at arc length ``s``;
        marks the skill done past max_radius."""
        self.theta = th = self._theta_at(s)
        r = self.a * th
        if r >= self.p["max_radius"]:
            self.done = True
        c, si = math.cos(th), math.sin(th)
        # d/dt of (aθ cosθ, aθ sinθ) with dθ/dt = v / (a sqrt(1+θ²))
        dth = self.p["speed"] / (self.a * math.sqrt(1.0 + th * th))
        return r * c, r * si, self.a * (c - th * si) * dth, self.a * (si + th * c) * dth

    def attractor(self):
        dx, dy, vx, vy = self.offset(self.p["speed"] * self.elapsed)
        pose = self.origin.copy()
        pose[0] += dx
        pose[1] += dy
        vel = np.zeros_like(pose)
        vel[0], vel[1] = vx, vy
        return pose, vel
