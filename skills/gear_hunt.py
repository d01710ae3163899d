"""Gear hunt: the z-rotation search of 004 §4.4 for meshing a gear.

"Rotate clockwise by one tooth pitch, then counterclockwise by two tooth pitches, and
repeat (subject to the limitation of the robot's maximum counterclockwise tool-flange
rotation)." The attractor turns about rz at a constant angular speed through the
strokes +forward, -back, +forward, -back, ... pitches, so each stroke starts where the
last ended and the pattern drifts by (forward - back) pitches per cycle: a phase the
forward strokes missed is met again one cycle later. Every other axis holds where the
skill started (a light force on z comes from the state's ``force:``). Done when the
attractor would pass ``max_turn`` from where it started (the flange's limit).

Signs: +rz is the direction in which the gear goes in (004's "clockwise"; its z points
down, ours up). The skill knows nothing of where the mesh is: it sweeps.
"""

import math

import numpy as np

from .base import Param, Skill

RZ = 3  # index of rz in the task pose (x, y, z, rz), as spiral takes x, y as 0, 1


class GearHunt(Skill):
    name = "gear_hunt"
    params = {
        "pitch": Param("angle", None, "tooth pitch of the gear (360 deg / teeth)", positive=True),
        "speed": Param("angular_speed", math.radians(20.0), "attractor speed about rz", positive=True),
        "forward": Param("number", 1.0, "pitches per forward (+rz) stroke", positive=True),
        "back": Param("number", 2.0, "pitches per backward (-rz) stroke", positive=True),
        "max_turn": Param("angle", math.radians(180.0), "done beyond this from the start", nonnegative=True),
    }

    def offset(self, s: float) -> tuple[float, float]:
        """Angle from the start and the stroke's direction (+1, -1) after turning
        through ``s`` radians of stroke path."""
        f, b = self.p["forward"] * self.p["pitch"], self.p["back"] * self.p["pitch"]
        cycle = f + b
        n, r = divmod(s, cycle)
        base = n * (f - b)
        if r < f:
            return base + r, 1.0
        return base + f - (r - f), -1.0

    def attractor(self):
        s = self.p["speed"] * self.elapsed
        angle, sign = self.offset(s)
        if abs(angle) > self.p["max_turn"]:
            self.done = True
            angle = math.copysign(self.p["max_turn"], angle)
            sign = 0.0
        pose = self.origin.copy()
        vel = self.still.copy()  # zeros (np.zeros_like costs five times more)
        pose[RZ] += angle
        vel[RZ] = sign * self.p["speed"]
        return pose, vel
