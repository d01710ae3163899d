"""Archimedean spiral search in the task x-y plane (004 §4.3: "the search in x-y
coordinates is conducted as a spiral, so as to avoid wasting search time due to
accelerations and decelerations of a raster pattern").

r = a·θ with a = pitch / 2π. Every point of the disc lies within pitch/2 of the path, so a
hole whose centre may sit anywhere is visited when pitch/2 is below the radial clearance
(hole radius − peg radius). By default pitch = 1.5 × clearance: a 25 % margin for the
attractor-to-part lag of soft springs.

By default the spiral winds out from where the skill starts at a constant path
``speed``, done at ``max_radius``. ``direction: in`` walks the same spiral backwards:
a straight move out to its outer end at ``speed``, then inwards, done at the centre (for
a hole more likely far from the nominal point than near it). ``angular_rate`` > 0 turns
the spiral at that constant rate instead (θ = rate·t, closed form; the path speed then
grows with the radius, a·rate·sqrt(1 + θ²)): the slow centre of a spiral a compliant
arm could not follow at constant speed, at the price of speed outside.
"""

import math

import numpy as np

from chamfer.jit import arrays, kernel

from .base import Param, Skill


def _arc_length(a: float, th: float) -> float:
    """Arc length of r = a·θ from 0 to θ."""
    return 0.5 * a * (th * math.sqrt(1.0 + th * th) + math.asinh(th))


# the spiral's geometry, shared with twist_spiral
PATH_PARAMS = {
    "clearance": Param("length", None, "radial clearance, hole radius minus peg radius",
                       positive=True),
    "pitch": Param("length", 0.0, "distance between turns; 0: 1.5 × clearance", nonnegative=True),
    "speed": Param("speed", 0.01, "attractor speed along the path", positive=True),
    "max_radius": Param("length", None, "search ends (done) at this radius", nonnegative=True),
}


def theta_at(a: float, th: float, s: float) -> float:
    """θ at arc length ``s`` of r = a·θ: Newton on arc_length(θ) = s, warm-started from
    the last θ ``th`` (0: none), three steps (θ changes little per tick at 1 kHz).
    _arc_length written out, its square root shared with the derivative: the same
    operations in the same order, one square root and one call fewer per step."""
    if th == 0.0:  # Python's ``th or ...``: a NaN stays
        th = math.sqrt(2.0 * s / a)
    for _ in range(3):
        q = math.sqrt(1.0 + th * th)
        th -= (0.5 * a * (th * q + math.asinh(th)) - s) / (a * q)
        if th < 0.0:
            th = 0.0
    return th


def point_at(a: float, th: float, speed: float):
    """Point (dx, dy) from the centre and velocity (vx, vy) at angle θ, moving along
    the path at ``speed``: d/dt of (aθ cosθ, aθ sinθ) with dθ/dt = v / (a sqrt(1+θ²))."""
    r = a * th
    c, si = math.cos(th), math.sin(th)
    dth = speed / (a * math.sqrt(1.0 + th * th))
    return r * c, r * si, a * (c - th * si) * dth, a * (si + th * c) * dth


def spiral_out(s, a, speed, th, pose, vel):
    """The default spiral's tick: θ at arc length ``s`` from the last θ ``th``
    (``theta_at``), the point added to ``pose`` (the centre's copy) and the velocity
    into ``vel`` (zeros) in x and y; returns θ. A kernel (chamfer/jit.py)."""
    th = theta_at(a, th, s)
    dx, dy, vx, vy = point_at(a, th, speed)
    pose[0] += dx
    pose[1] += dy
    vel[0], vel[1] = vx, vy
    return th


OUT = kernel(spiral_out, helpers=(theta_at, point_at),
             signature=lambda t: t.float64(*[t.float64] * 4, *arrays(t, "w1 w1")))


class Spiral(Skill):
    name = "spiral"
    kernels = (OUT,)
    params = PATH_PARAMS | {
        "direction": Param("choice", "out", "out: from the centre to max_radius; in: from max_radius "
                           "(reached by a straight move) to the centre", choices=("out", "in")),
        "angular_rate": Param("angular_speed", 0.0, "turn at this constant rate instead of at a "
                              "constant path speed; 0: constant speed", nonnegative=True),
    }

    def _begin(self):
        pitch = self.p["pitch"] or 1.5 * self.p["clearance"]
        if pitch <= 0:
            raise ValueError("spiral pitch must be positive")
        self.a = pitch / (2 * math.pi)
        self.theta = 0.0
        self.theta_max = self.p["max_radius"] / self.a
        self.length = _arc_length(self.a, self.theta_max)  # of the whole spiral
        self._speed, self._r_max = self.p["speed"], self.p["max_radius"]  # read every tick
        self._out = OUT.resolve()

    def _theta_at(self, s: float) -> float:
        return theta_at(self.a, self.theta, s)

    def offset(self, s: float) -> tuple[float, float, float, float]:
        """Point (dx, dy) from the centre and velocity (vx, vy) at arc length ``s``;
        marks the skill done past max_radius."""
        self.theta = th = theta_at(self.a, self.theta, s)
        if self.a * th >= self._r_max:
            self.done = True
        return point_at(self.a, th, self._speed)

    def _at_angle(self, th: float, dth: float) -> tuple[float, float, float, float]:
        """Point and velocity at angle θ turning at dθ/dt."""
        c, si = math.cos(th), math.sin(th)
        return self.a * th * c, self.a * th * si, self.a * (c - th * si) * dth, self.a * (si + th * c) * dth

    def _inward(self, t: float) -> tuple[float, float, float, float]:
        """direction: in. The move out to the outer end along its direction, then the
        spiral from θ_max back to 0."""
        v, rate, th_max = self.p["speed"], self.p["angular_rate"], self.theta_max
        lead = self.p["max_radius"]
        if v * t < lead:
            c, si = math.cos(th_max), math.sin(th_max)
            return v * t * c, v * t * si, v * c, v * si
        t -= lead / v
        if rate > 0:
            th = th_max - rate * t
        else:
            s = self.length - v * t
            th = self._theta_at(s) if s > 0 else 0.0
            rate = v / (self.a * math.sqrt(1.0 + th * th))
        if th <= 0.0:
            self.done = True
            return 0.0, 0.0, 0.0, 0.0
        self.theta = th
        return self._at_angle(th, -rate)

    def attractor(self):
        if self.p["direction"] == "in":
            dx, dy, vx, vy = self._inward(self.elapsed)
        elif self.p["angular_rate"] > 0:
            th = min(self.p["angular_rate"] * self.elapsed, self.theta_max)
            self.done = th >= self.theta_max
            dx, dy, vx, vy = self._at_angle(th, 0.0 if self.done else self.p["angular_rate"])
        else:  # the default: out at constant speed, in one kernel (``spiral_out``)
            pose = self.origin.copy()
            vel = self.still.copy()  # zeros (np.zeros_like costs five times more)
            self.theta = th = self._out(self._speed * self.elapsed, self.a, self._speed, self.theta, pose, vel)
            if self.a * th >= self._r_max:
                self.done = True
            return pose, vel
        pose = self.origin.copy()
        pose[0] += dx
        pose[1] += dy
        vel = self.still.copy()  # zeros (np.zeros_like costs five times more)
        vel[0], vel[1] = vx, vy
        return pose, vel
