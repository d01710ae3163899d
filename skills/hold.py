"""Hold: the attractor stays where the skill started (or at an offset from there)."""

import numpy as np

from .base import Param, Skill


class Hold(Skill):
    name = "hold"
    params = {}

    def attractor(self):
        return self.origin, self.still
