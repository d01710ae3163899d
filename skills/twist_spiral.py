"""Spiral in x-y while the flange turns back and forth: the forward clutch's 3-D search
(004 §4.3: "a search in x, y and z-rotation for insertion coordinates"; the x-y spiral
avoids a raster's stops, and "the optimal solution ... was to rotate the flange to
either limit before reversing direction").

- x-y: the Archimedean spiral of ``spiral`` (same pitch rule), about the point (``x``,
  ``y``) of the task frame (the housing's nominal axis: "reducing the search radius ...
  by utilizing more precise knowledge of the center"), reached first by a straight
  lead-in at ``speed``; NaN (the default) is where the skill starts. ``max_radius`` 0
  keeps x-y where it started: a twist alone.
- rz: at ``turn_speed`` towards the farther of ``rz_min`` / ``rz_max`` (task-frame
  angles, inside the flange's joint range), reversing at each. ``turn_speed`` 0: no turn.

Done when the spiral passes ``max_radius`` or, with ``max_reversals`` > 0, after that many
reversals of the turn (a twist that has swept every phase that often without success).
"""

import math

import numpy as np

from .base import Param
from .spiral import PATH_PARAMS, Spiral

RZ = -1  # rz is the last task axis (x y z rz; x y z rx ry rz)


class TwistSpiral(Spiral):
    name = "twist_spiral"
    params = PATH_PARAMS | {
        "x": Param("length", math.nan, "spiral centre, task frame; NaN: where the skill starts"),
        "y": Param("length", math.nan, "spiral centre, task frame; NaN: where the skill starts"),
        "turn_speed": Param("angular_speed", 1.0, "flange turning rate; 0: no turn",
                            nonnegative=True),
        "rz_min": Param("angle", -math.pi, "reverse here (task frame)"),
        "rz_max": Param("angle", math.pi, "reverse here (task frame)"),
        "max_reversals": Param("number", 0.0, "done after this many reversals; 0: never",
                               nonnegative=True),
        "max_rate": Param("angular_speed", 8.0, "the spiral's angular rate near its centre is "
                          "limited to this (the path slows there)", positive=True),
    }

    def _begin(self):
        super()._begin()
        x0, y0 = self.at[0], self.at[1]
        cx = x0 if math.isnan(self.p["x"]) else self.p["x"]
        cy = y0 if math.isnan(self.p["y"]) else self.p["y"]
        self.centre = (cx, cy)
        self.lead = math.hypot(cx - x0, cy - y0)
        self.lead_dir = ((cx - x0) / self.lead, (cy - y0) / self.lead) if self.lead > 0 else (0.0, 0.0)
        lo, hi = self.p["rz_min"], self.p["rz_max"]
        if not hi > lo:
            raise ValueError("twist_spiral needs rz_max > rz_min")
        span = hi - lo
        a0 = min(max(self.at[RZ], lo), hi)
        # unfolded turn coordinate u in [0, 2 span): rising for u < span, falling after
        self.span = span
        self.u0 = a0 - lo if hi - a0 >= a0 - lo else 2 * span - (a0 - lo)
        self.s, self._t_s = 0.0, 0.0  # arc length walked and the active time it was at

    def _walk(self) -> float:
        """Arc length at ``elapsed``: ``speed`` along the path, but near the centre no
        faster than ``max_rate`` times the radius. At constant path speed a spiral's
        angular rate grows without bound towards its centre, and a compliant arm, a
        spring-mass of a few hertz, cannot follow a circle of 0.5 mm at 40 rad/s: it
        would orbit the centre at its lag distance and never search there."""
        dt = self.elapsed - self._t_s
        self._t_s = self.elapsed
        v = self.p["speed"]
        if self.s >= self.lead:
            r = self.a * self.theta
            # dθ/dt = v / sqrt(a² + r²): at v = max_rate · max(r, a) it never exceeds max_rate
            v = min(v, self.p["max_rate"] * max(r, self.a))
        self.s += v * dt
        return v

    def attractor(self):
        pose = self.origin.copy()
        vel = self.still.copy()  # zeros (np.zeros_like costs five times more)
        v = self._walk()
        s = self.s
        if self.p["max_radius"] <= 0:
            pass  # a twist alone: x-y stays where it started
        elif s < self.lead:
            pose[0] += self.lead_dir[0] * s
            pose[1] += self.lead_dir[1] * s
            vel[0], vel[1] = self.lead_dir[0] * v, self.lead_dir[1] * v
        else:
            dx, dy, vx, vy = self.offset(s - self.lead)
            vel[0], vel[1] = vx * v / self.p["speed"], vy * v / self.p["speed"]
            pose[0], pose[1] = self.centre[0] + dx, self.centre[1] + dy
        w = self.p["turn_speed"]
        if w > 0:
            u = self.u0 + w * self.elapsed
            k, f = divmod(u, 2 * self.span)
            rising = f < self.span
            pose[RZ] = self.p["rz_min"] + (f if rising else 2 * self.span - f)
            vel[RZ] = w if rising else -w
            reversals = int(u // self.span) - int(self.u0 // self.span)
            if self.p["max_reversals"] > 0 and reversals >= self.p["max_reversals"]:
                self.done = True
        return pose, vel
