"""Rotational search: the key's turn about z, alone or over a square x-y spiral (004
§5.6: "besides the search in the horizontal plane, the strategy has to include a
rotational search for aligning the key on the peg with the slots").

The attractor's rz first turns from where the skill starts to the band
``heading ± amplitude`` at ``rate``, then sweeps the band back and forth (a triangle
wave). With ``max_half_side`` > 0 the x-y attractor walks the rectangular search of
``rect_search`` (004 Fig. 5.6) meanwhile, from where the key reaches the band (the
spiral's start is often right over the hole: a key still turning toward the band would
leave it unaligned), and the skill is done when that is; without
it x-y stay put and the skill is done after ``sweeps`` full sweeps of the band (with
``amplitude`` 0: on arrival at ``heading``, a plain guarded turn).

The band should be swept at least once while the peg crosses a hole's capture zone:
``2·amplitude/rate`` well below (hole clearance)/``speed``. rz is the task frame's last
axis (x, y, z, rz on the SCARA; x … rz on a 6-axis arm).
"""

import math

from .base import Param
from .search_arithmetic import WALKS, constants
from .search_moves import RectSearch


class RotationalSearch(RectSearch):
    name = "rotational_search"
    params = {
        "heading": Param("angle", None, "centre of the swept band (task-frame rz)"),
        "amplitude": Param("angle", 0.0, "half-width of the band", nonnegative=True),
        "rate": Param("angular_speed", math.radians(30), "turning speed", positive=True),
        "sweeps": Param("number", 1.0, "full sweeps of the band when there is no x-y search",
                        nonnegative=True),
        "step": Param("length", 0.004, "x-y: growth of the rectangle's side every two legs",
                      positive=True),
        "speed": Param("speed", 0.005, "x-y attractor speed", positive=True),
        "max_half_side": Param("length", 0.0, "x-y: done when the rectangle is this large; 0: no x-y",
                               nonnegative=True),
    }

    def _begin(self):
        super()._begin()  # the x-y search's constants (RectSearch)
        h, a, rate = self.p["heading"], abs(self.p["amplitude"]), self.p["rate"]
        rz0 = self.at[-1]
        # to the nearer edge of the band first; the sweeps start from there
        self.edge = h - a if rz0 <= h else h + a
        self.slew = abs(self.edge - rz0) / rate
        self.delay = self.slew  # x-y waits for the key to reach the band
        self.up = self.edge <= h  # from the lower edge the sweep goes up first
        xy = self.p["max_half_side"] > 0
        # when rz stops: without an x-y search after the sweeps, with one when it runs out
        # (set then; until then never)
        t_end = math.inf if xy else self.slew + self.p["sweeps"] * 4 * a / rate
        # the tick is one kernel (``search_tick``, _Search's): the rectangle in x-y, if any,
        # from when the key reaches the band, and the band
        self._ticks(constants(walk=WALKS["rect" if xy else "none"], delay=self.delay, speed=self.p["speed"],
                              p0=self.at[0], p1=self.at[1], p2=self._step, p3=self._ratio,
                              turn=1.0, rz0=rz0, edge=self.edge, slew=self.slew, a=a, rate=rate,
                              up=1.0 if self.up else 0.0, h=h), t_end)
