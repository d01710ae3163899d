"""Settle: the signal has stayed within ``within`` of ``at`` for ``hold`` (a force that
has settled on its setpoint: the press has come to rest on the part)."""

from chamfer.automata.detector_base import Held
from chamfer.params import Param


class Settle(Held):
    kind = "settle"
    marker = "settle"            # {settle: fz, at: 15 N, within: 2 N, hold: 50 ms}
    params = {
        "at": Param("force", None, "the value it settles at (a number or an expression)"),
        "within": Param("force", 1.0, "half-width of the band about it", positive=True),
        "hold": Param("time", 0.1, "how long the signal stays in the band", nonnegative=True),
    }

    def update(self, env):
        s = self.signal(env)
        inside = abs(s - self.arg("at", env)) <= self.arg("within", env)
        return self._step(env, inside, {"signal": s})
