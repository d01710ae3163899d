"""Screw insertion: z descent coordinated with rz rotation (004 §4.4's final insertion).

"When a clockwise rotation results in a descent in z, the controller ceases its hunting
and concludes the assembly with a clockwise z rotation coordinated with z descent. This
final insertion is also commanded in terms of attractors and virtual springs, so the
robot is capable of complying with the kinematic constraints of the meshing helical
gear-tooth constraints without having to specify this constraint precisely."

The attractor moves from where the skill started down by ``depth`` along z while turning
by ``turn`` about rz, in proportion, at ``speed`` along z; then it holds (done). The
nominal lead (turn / depth) comes from the gear's design, not from a measurement; the
springs absorb the difference. A negative depth with a negative turn backs out along the
same helix: the reversal that clears a jam.
"""

import math

import numpy as np

from .base import Param, Skill

Z, RZ = 2, 3  # indices in the task pose (x, y, z, rz)


class ScrewInsert(Skill):
    name = "screw_insert"
    params = {
        "depth": Param("length", None, "descent (negative: rise) over the whole move"),
        "turn": Param("angle", None, "rotation about rz over the whole move"),
        "speed": Param("speed", 0.005, "attractor speed along z", positive=True),
    }

    def _begin(self):
        self.duration = abs(self.p["depth"]) / self.p["speed"]

    def attractor(self):
        pose = self.origin.copy()
        vel = self.still.copy()  # zeros (np.zeros_like costs five times more)
        if self.elapsed >= self.duration:
            self.done = True
            f = 1.0
        else:
            f = self.elapsed / self.duration
            vel[Z] = -math.copysign(self.p["speed"], self.p["depth"])
            vel[RZ] = self.p["turn"] / self.duration
        pose[Z] -= f * self.p["depth"]
        pose[RZ] += f * self.p["turn"]
        return pose, vel
