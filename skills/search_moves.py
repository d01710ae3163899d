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
from .search_arithmetic import SEARCH, WALKS, constants, goto_point, rect_point, sweep_point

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


class _Search(_PlanarPath):
    """A planar path whose tick is one kernel (``search_tick``, skills/search_arithmetic.py):
    ``_begin`` hands ``_ticks`` its constants. Its ``point`` is for tests and readers."""

    kernels = (SEARCH,)

    def _ticks(self, c: list, t_end: float = math.inf) -> None:
        # arrays for numba's compilation, lists for Python's (cheaper floats)
        self._c, self._t_end = c, [t_end]
        self._tick = SEARCH.resolve()
        if SEARCH.compiled:
            self._c, self._t_end = np.array(self._c), np.array(self._t_end)

    def attractor(self):
        pose, vel = self.origin.copy(), self.still.copy()
        self.done = self._tick(self.elapsed, self.done, self._c, self._t_end, pose, vel)
        return pose, vel


class Sweep(_Search):
    name = "sweep"
    params = {
        "direction": Param("direction", None, "+x, -x, +y or -y"),
        "speed": Param("speed", 0.01, "attractor speed", positive=True),
        "distance": Param("length", 0.05, "done after this far", nonnegative=True),
    }

    def _begin(self):
        ux, uy = _DIRECTIONS[self.p["direction"]]
        self._ticks(constants(walk=WALKS["sweep"], speed=self.p["speed"], p0=self.at[0], p1=self.at[1],
                              p2=ux, p3=uy, p4=self.p["distance"]))

    def point(self, s):
        ux, uy = _DIRECTIONS[self.p["direction"]]
        x, y, ux, uy, end = sweep_point(self.at[0], self.at[1], ux, uy, self.p["distance"], s)
        if end:
            self.done = True
        return x, y, ux, uy


class Goto(_Search):
    name = "goto"
    params = {
        "x": Param("length", None, "target x in the task frame"),
        "y": Param("length", None, "target y in the task frame"),
        "speed": Param("speed", 0.01, "attractor speed", positive=True),
    }

    def _begin(self):
        x0, y0, x, y = self.at[0], self.at[1], self.p["x"], self.p["y"]
        self._d = math.hypot(x - x0, y - y0)
        self._ticks(constants(walk=WALKS["goto"], speed=self.p["speed"], p0=x0, p1=y0, p2=x, p3=y, p4=self._d))

    def point(self, s):
        x, y, ux, uy, end = goto_point(self.at[0], self.at[1], self.p["x"], self.p["y"], self._d, s)
        if end:
            self.done = True
        return x, y, ux, uy


class RectSearch(_Search):
    name = "rect_search"
    params = {
        "step": Param("length", None, "growth of the side every two legs", positive=True),
        "speed": Param("speed", 0.01, "attractor speed", positive=True),
        "max_half_side": Param("length", None, "done when the rectangle is this large",
                               nonnegative=True),
    }

    def _begin(self):
        step = self.p["step"]
        self._step, self._ratio = step, 2 * self.p["max_half_side"] / step
        self._ticks(constants(walk=WALKS["rect"], speed=self.p["speed"], p0=self.at[0], p1=self.at[1],
                              p2=step, p3=self._ratio))

    def point(self, s):
        """Legs of lengths step, step, 2 step, 2 step, 3 step, ... turning left (+x +y -x
        -y ...), in closed form (``rect_point``, skills/search_arithmetic.py)."""
        x, y, ux, uy, end = rect_point(self.at[0], self.at[1], self._step, self._ratio, s)
        if end:
            self.done = True
        return x, y, ux, uy
