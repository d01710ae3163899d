"""Raster: a zigzag over a rectangle centred where the skill starts (the industrial
suites' "zigzag" search; 004 §4.3 prefers a spiral to a raster for its turns).

The attractor first goes straight to the rectangle's corner (-width/2, -height/2), then
walks rows along x, alternately +x and -x, each ``width`` long, moving +y between rows.
The rows are evenly spaced, at most ``step`` apart, and the first and last lie on the
rectangle's edges, so every point of the rectangle lies within step/2 of the path: a
hole is passed over when step/2 is below its capture radius (radial clearance plus
chamfer; step = 1.5 × clearance leaves a margin for the lag of a soft spring). The
attractor moves at ``speed`` along the path and is done at the end of the last row.
Everything is closed form in the arc length: a tick costs the same at any row.
"""

import math

from .base import Param
from .search_moves import _PlanarPath


class Raster(_PlanarPath):
    name = "raster"
    params = {
        "width": Param("length", None, "side of the rectangle along x (rows run along x)", positive=True),
        "height": Param("length", None, "side of the rectangle along y", positive=True),
        "step": Param("length", None, "largest distance between rows (about 1.5 × radial clearance)",
                      positive=True),
        "speed": Param("speed", 0.01, "attractor speed along the path", positive=True),
    }

    def _begin(self):
        w, h, step = self.p["width"], self.p["height"], self.p["step"]  # positive: Skill.__init__
        self.rows = math.ceil(h / step - 1e-9) + 1
        self.dy = h / (self.rows - 1)
        self.lead = math.hypot(w, h) / 2
        self.length = self.lead + self.rows * w + (self.rows - 1) * self.dy

    def point(self, s):
        w, h = self.p["width"], self.p["height"]
        x0, y0 = self.at[0], self.at[1]
        if s < self.lead:  # from the start point to the corner (-w/2, -h/2)
            ux, uy = -w / (2 * self.lead), -h / (2 * self.lead)
            return x0 + ux * s, y0 + uy * s, ux, uy
        if s >= self.length:
            self.done = True
            s = self.length
        s -= self.lead
        k = min(int(s // (w + self.dy)), self.rows - 1)  # row, from the bottom
        r = s - k * (w + self.dy)
        sign = 1.0 if k % 2 == 0 else -1.0  # even rows run +x
        y = y0 - h / 2 + k * self.dy
        if r <= w or k == self.rows - 1:
            return x0 + sign * (r - w / 2), y, sign, 0.0
        return x0 + sign * w / 2, y + (r - w), 0.0, 1.0  # up to the next row
