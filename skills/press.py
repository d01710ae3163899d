"""Press / guarded move: a force setpoint along one axis, springs on the others.

The attractor holds the entry pose on every other axis, so the part is pushed along
``axis`` with ``force`` while staying put sideways: the move-down of 004 §5.5.1 ("a
constant force of 30 N is applied in the downward z-direction"). A guarded move ends on
a detector of the state (contact, depth), not inside the skill.
"""

import numpy as np

from .base import Param, Skill


class Press(Skill):
    name = "press"
    params = {
        "axis": Param("axis", "z", "task axis to push along"),
        "force": Param("axis_force", None, "signed force along x, y, z; a torque about rx, ry, rz"),
    }

    def attractor(self):
        return self.origin, self.still

    def axis_forces(self) -> dict[str, float]:
        return {self.p["axis"]: self.p["force"]}
