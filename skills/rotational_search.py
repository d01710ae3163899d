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
        self._h, self._a, self._rate = h, a, rate  # read every tick
        rz0 = self.at[-1]
        # to the nearer edge of the band first; the sweeps start from there
        self.edge = h - a if rz0 <= h else h + a
        self.slew = abs(self.edge - rz0) / rate
        self.delay = self.slew  # x-y waits for the key to reach the band
        self.up = self.edge <= h  # from the lower edge the sweep goes up first
        self._xy = self.p["max_half_side"] > 0
        # when rz stops: without an x-y search after the sweeps, with one when it runs out
        # (set then; until then never)
        self._t_end = math.inf if self._xy else self.slew + self.p["sweeps"] * 4 * a / rate

    def _rz(self, t: float) -> tuple[float, float]:
        rate, a = self._rate, self._a
        rz0 = self.at[-1]
        if t < self.slew:
            sign = 1.0 if self.edge >= rz0 else -1.0
            return rz0 + sign * rate * t, sign * rate
        if a == 0.0:
            return self.edge, 0.0
        u = (t - self.slew) * rate / (2 * a)  # half-sweeps done
        k, f = divmod(u, 1.0)
        going_up = self.up == (int(k) % 2 == 0)
        h = self._h
        start = self.edge if int(k) % 2 == 0 else 2 * h - self.edge
        s = 1.0 if going_up else -1.0
        return start + s * 2 * a * f, s * rate

    def attractor(self):
        t = self.elapsed
        if self._xy:
            pose, vel = super().attractor()
            if self.done and t < self._t_end:  # the spiral has run out: rz stays where it was then
                self._t_end = t
        else:
            pose, vel = self.origin.copy(), self.still.copy()
            self.done = t >= self._t_end
        rz, w = self._rz(self._t_end if self._t_end < t else t)  # min(t, t_end)
        pose[-1] = rz
        vel[-1] = 0.0 if self.done else w
        return pose, vel
