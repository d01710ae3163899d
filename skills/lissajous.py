"""Lissajous search: x = A sin(2π f_x t), y = B sin(2π f_y t + φ) about where the skill
starts (ABB's sums of FCRefSin: two sinusoids at different frequencies sweep a
rectangle of half-sides A and B without stopping).

With f_y / f_x = (N + 1) / N the figure closes after N periods of x, and every point of
the rectangle then lies within about 1.06·max(A, B)/N of the path (measured for N = 4
to 12; the phase does not change it), so N ≥ 1.1·max(A, B)/capture radius covers it.
An irrational-looking ratio never closes and fills the rectangle ever more densely.
The path speed is not constant: it peaks at 2π·max(A f_x, B f_y) and slows at the
rectangle's edges, where a sinusoid turns.

With φ ≠ 0 the figure starts at (0, B sin φ): the attractor is first led there in a
straight line at the figure's peak speed, so it never jumps. Done after ``cycles``
periods of the slower axis (after the lead-in). Closed form: a tick costs two sines.
"""

import math

import numpy as np

from .base import Param, Skill


class Lissajous(Skill):
    name = "lissajous"
    params = {
        "amplitude_x": Param("length", None, "half-side of the swept rectangle along x", nonnegative=True),
        "amplitude_y": Param("length", None, "half-side of the swept rectangle along y", nonnegative=True),
        "freq_x": Param("frequency", 0.1, "frequency of the x sinusoid", positive=True),
        "freq_y": Param("frequency", 0.11, "frequency of the y sinusoid (ratio (N+1)/N: closes after N cycles)",
                        positive=True),
        "phase": Param("angle", 0.0, "phase of y against x (φ)"),
        "cycles": Param("number", 10.0, "done after this many periods of the slower axis", positive=True),
    }

    def _begin(self):
        p = self.p
        if not p["amplitude_x"] + p["amplitude_y"] > 0:  # each >= 0, frequencies > 0: Skill.__init__
            raise ValueError("lissajous amplitudes must not be negative, and one must be positive")
        self.wx, self.wy = 2 * math.pi * p["freq_x"], 2 * math.pi * p["freq_y"]
        self.y_start = p["amplitude_y"] * math.sin(p["phase"])
        peak = max(p["amplitude_x"] * self.wx, p["amplitude_y"] * self.wy)
        self.lead = abs(self.y_start) / peak
        self.lead_v = math.copysign(peak, self.y_start)
        self.t_end = self.lead + p["cycles"] / min(p["freq_x"], p["freq_y"])

    def attractor(self):
        p = self.p
        pose = self.origin.copy()
        vel = self.still.copy()  # zeros (np.zeros_like costs five times more)
        t = self.elapsed
        if t < self.lead:
            pose[1] += self.lead_v * t
            vel[1] = self.lead_v
            return pose, vel
        if t >= self.t_end:
            self.done = True
            t = self.t_end
        t -= self.lead
        ax, ay = self.wx * t, self.wy * t + p["phase"]
        pose[0] += p["amplitude_x"] * math.sin(ax)
        pose[1] += p["amplitude_y"] * math.sin(ay)
        if not self.done:
            vel[0] = p["amplitude_x"] * self.wx * math.cos(ax)
            vel[1] = p["amplitude_y"] * self.wy * math.cos(ay)
        return pose, vel
