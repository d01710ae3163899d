"""Circle search: rings around where the skill starts, ``step`` apart, out to
``max_radius`` (ABB's FCRefCircle made a search: one circle after another).

- ``pattern: circles``: concentric circles of radius ½·step, 1½·step, 2½·step, ...;
  before each the attractor moves out along +x, then walks the circle counter-clockwise.
- ``pattern: hexagon``: the rings of a hexagonal lattice walk: concentric regular
  hexagons, each reached by a move out along +x to its corner, walked counter-clockwise.
  Straight sides, 60° turns. Their apothems are k·(1 + √3/2)/2·step (0.933·step apart):
  beside a corner a point is nearer the corner than the sides, and this spacing keeps it
  within step/2 there too.

Either way the centre and every point of the disc of radius ``max_radius`` lie within
step/2 of the path: a hole is passed over when step/2 is below its capture radius
(radial clearance plus chamfer; step = 1.5 × clearance leaves a margin for a soft
spring's lag). The attractor moves at ``speed``; the skill is done when the last ring
needed for ``max_radius`` is complete. The arc length inverts in closed form (rings of
linearly growing length: a quadratic), so a tick costs the same on any ring.
"""

import math

from .base import Param
from .search_moves import _PlanarPath

_HEX = [(math.cos(k * math.pi / 3), math.sin(k * math.pi / 3)) for k in range(7)]


class Circle(_PlanarPath):
    name = "circle"
    params = {
        "pattern": Param("choice", "circles", "circles (concentric circles) or hexagon (hexagonal rings)",
                         choices=("circles", "hexagon")),
        "step": Param("length", None, "every point of the disc lies within step/2 of the path "
                      "(about 1.5 × radial clearance)", positive=True),
        "max_radius": Param("length", None, "radius of the disc covered; done when it is", positive=True),
        "speed": Param("speed", 0.01, "attractor speed along the path", positive=True),
    }

    def _begin(self):
        step, reach = self.p["step"], self.p["max_radius"]  # positive: Skill.__init__
        # ring k (1-based) has radius (k - 1 + f)·D (a hexagon's: its corners'), a loop
        # of length lam times that, and a move out to it from ring k-1 (from the centre)
        if self.p["pattern"] == "hexagon":
            apothem = 0.5 * (1 + math.sqrt(3) / 2) * step
            self.D, self.f, self.lam = apothem * 2 / math.sqrt(3), 1.0, 6.0
            self.rings = max(1, math.ceil((reach - step / 2) / apothem - 1e-9))
        else:
            self.D, self.f, self.lam = step, 0.5, 2 * math.pi
            self.rings = max(1, math.ceil(reach / step - 1e-9))
        # arc length is counted from a virtual start (1 - f)·D inside the centre, so that
        # every move out is D long: ring k then starts at m·D + lam·D·(m²/2 + (f - 1/2)·m)
        self.shift = (1 - self.f) * self.D
        self.length = self._before(self.rings + 1) - self.shift

    def _before(self, k: int) -> float:
        m = k - 1
        return m * self.D + self.lam * self.D * (0.5 * m * m + (self.f - 0.5) * m)

    def _ring(self, u: float) -> int:
        # largest k with _before(k) <= u: the root of a quadratic, then a guard against rounding
        a, b = 0.5 * self.lam * self.D, self.D * (1 + self.lam * (self.f - 0.5))
        k = 1 + int((-b + math.sqrt(b * b + 4 * a * u)) / (2 * a))
        for _ in range(4):  # bounded: with a step too small for floats k + 1 == k
            if k > 1 and self._before(k) > u:
                k -= 1
            elif self._before(k + 1) <= u:
                k += 1
            else:
                break
        return k

    def point(self, s):
        x0, y0 = self.at[0], self.at[1]
        if s >= self.length:
            self.done = True
            s = self.length
        u = s + self.shift
        k = min(self._ring(u), self.rings)
        r = u - self._before(k)
        radius = (k - 1 + self.f) * self.D
        if r < self.D:  # moving out along +x from ring k-1 to ring k
            return x0 + radius - self.D + r, y0, 1.0, 0.0
        r -= self.D
        if self.p["pattern"] == "hexagon":
            # a regular hexagon's side is its corner radius
            j = min(int(r // radius), 5)
            f = r - j * radius
            (ax, ay), (bx, by) = _HEX[j], _HEX[j + 1]
            ux, uy = bx - ax, by - ay  # unit: corners one radius apart
            return x0 + radius * ax + ux * f, y0 + radius * ay + uy * f, ux, uy
        phi = r / radius
        c, si = math.cos(phi), math.sin(phi)
        return x0 + radius * c, y0 + radius * si, -si, c
