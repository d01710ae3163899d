"""Moves of 004 §5.5.1's Search state: boundary location, search initialisation and the
rectangular search (Fig. 5.6). All move the attractor in the task x-y plane at a constant
speed and keep every other axis where the skill started.

- ``sweep``: along ``direction`` (``+x``, ``-x``, ``+y``, ``-y``) for up to ``distance``
  (done there): the peg is dragged until it meets the container wall, which a detector
  sees as a force (boundary location, "the peg gets dragged by the attractor in the
  positive and negative directions along the x and y axes, in succession").
- ``goto``: straight to the task-frame point (``x``, ``y``), done on arrival (search
  initialisation: "lead the peg to the center"). Its targets are usually expressions
  over the recorded boundaries, evaluated when the state is entered.
- ``rect_search``: a rectangle of increasing side around the start point, legs growing
  by ``step`` every two legs (a square spiral: every point of the square lies within
  step/2 of the path, but for the first cell beside the start, whose two sides through
  the start are not walked: there within step·√2/(1 + √2) = 0.59 step), done when the
  half side passes ``max_half_side``.
"""

import math

import numpy as np

from .base import Param, Skill
from .search_arithmetic import rect_point

_DIRECTIONS = {"+x": (1.0, 0.0), "-x": (-1.0, 0.0), "+y": (0.0, 1.0), "-y": (0.0, -1.0)}


class _PlanarPath(Skill):
    """A path in x-y walked at ``speed``, from ``delay`` seconds after the skill starts;
    subclasses give the point at arc length s."""

    delay = 0.0

    def point(self, s: float) -> tuple[float, float, float, float]:  # x, y, ux, uy
        raise NotImplementedError

    def attractor(self):
        speed = self.p["speed"]
        walking = self.elapsed > self.delay
        s = speed * (self.elapsed - self.delay) if walking else 0.0
        x, y, ux, uy = self.point(s)
        pose = self.origin.copy()
        pose[0], pose[1] = x, y
        vel = self.still.copy()  # zeros (np.zeros_like costs five times more)
        if walking and not self.done:
            vel[0], vel[1] = ux * speed, uy * speed
        return pose, vel


class Sweep(_PlanarPath):
    name = "sweep"
    params = {
        "direction": Param("direction", None, "+x, -x, +y or -y"),
        "speed": Param("speed", 0.01, "attractor speed", positive=True),
        "distance": Param("length", 0.05, "done after this far", nonnegative=True),
    }

    def point(self, s):
        ux, uy = _DIRECTIONS[self.p["direction"]]
        if s >= self.p["distance"]:
            s, self.done = self.p["distance"], True
        return self.at[0] + ux * s, self.at[1] + uy * s, ux, uy


class Goto(_PlanarPath):
    name = "goto"
    params = {
        "x": Param("length", None, "target x in the task frame"),
        "y": Param("length", None, "target y in the task frame"),
        "speed": Param("speed", 0.01, "attractor speed", positive=True),
    }

    def point(self, s):
        x0, y0 = self.at[0], self.at[1]
        dx, dy = self.p["x"] - x0, self.p["y"] - y0
        d = math.hypot(dx, dy)
        if s >= d:
            self.done = True
            return self.p["x"], self.p["y"], 0.0, 0.0
        return x0 + dx * s / d, y0 + dy * s / d, dx / d, dy / d


class RectSearch(_PlanarPath):
    name = "rect_search"
    params = {
        "step": Param("length", None, "growth of the side every two legs", positive=True),
        "speed": Param("speed", 0.01, "attractor speed", positive=True),
        "max_half_side": Param("length", None, "done when the rectangle is this large",
                               nonnegative=True),
    }

    def _begin(self):
        step = self.p["step"]
        self._step, self._ratio = step, 2 * self.p["max_half_side"] / step  # read every tick

    def point(self, s):
        """Legs of lengths step, step, 2 step, 2 step, 3 step, ... turning left (+x +y -x
        -y ...), in closed form (``rect_point``, skills/search_arithmetic.py)."""
        x, y, ux, uy, end = rect_point(self._step, self._ratio, self.at[0], self.at[1], s)
        if end:
            self.done = True
        return x, y, ux, uy
