"""Actuator characterisation: what torque a motor produces for the torque it is commanded.

004 §3.1 found every AdeptOne amplifier/motor pair off: dead bands on joints 1 and 2, a
4/3 scale on joint 3, an offset and an early saturation on joint 4. One model covers all:

    produced = clip(scale * deadzone(command, dead_band) + offset, -saturation, saturation)
    deadzone(c, b) = sgn(c) * max(|c| - b, 0)

The simulated plant applies it to commands (the fault); the adapter inverts it (the
compensation, 004 eqs. 3.1.7–3.1.10 generalised): ``command_for(desired)`` is the command
that produces ``desired``, with ``desired`` first clipped to what the motor can give.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from chamfer.jit import arrays, kernel
from chamfer.yaml_data import safe_load


@dataclass(frozen=True)
class Actuator:
    dead_band: float = 0.0
    scale: float = 1.0
    offset: float = 0.0
    saturation: float = 0.0    # 0: none


class ActuatorSet:
    """One Actuator per motor, vectorised for the 1 kHz loop."""

    def __init__(self, actuators):
        self.actuators = tuple(actuators)
        a = self.actuators
        self.b = np.array([x.dead_band for x in a])
        self.s = np.array([x.scale for x in a])
        self.o = np.array([x.offset for x in a])
        sat = np.array([x.saturation for x in a])
        self.sat = np.where(sat > 0, sat, np.inf)
        self._rows = list(zip(self.b.tolist(), self.s.tolist(), self.o.tolist(), self.sat.tolist()))
        self._eye = np.eye(len(a)).tolist()
        # the rows for the kernels: an array when numba compiles them
        COMMANDS.resolve(), PRODUCED.resolve()
        self.compiled = COMMANDS.compiled
        self.table = np.array(self._rows, float).reshape(len(a), 4) if self.compiled else [list(r) for r in self._rows]

    # Both directions run every tick on four motors, where numpy's per-call cost is
    # larger than the arithmetic: plain floats (the kernels below, as Python) or numba's
    # compilation of them (the tick: ``*_into``). The ``*_values`` forms take and give lists.

    def produced(self, command) -> np.ndarray:
        command = np.asarray(command, float)
        if command.ndim > 1:  # a batch of commands, one per row (characterisation, tests)
            return np.array([self.produced(row) for row in command])
        return np.array(self.produced_values(command.tolist()))

    def produced_values(self, command: list) -> list:
        out = [0.0] * len(self.actuators)
        produced_torques(command, self._rows, out)
        return out

    def command_for(self, desired) -> np.ndarray:
        desired = np.asarray(desired, float)
        if desired.ndim > 1:
            return np.array([self.command_for(row) for row in desired])
        return np.array(self.command_for_values(desired.tolist()))

    def command_for_values(self, desired: list) -> list:
        out = [0.0] * len(self.actuators)
        torque_commands(desired, self._eye, self._rows, out)
        return out

    def command_into(self, tau, Tt, out) -> None:
        """``command_for(Tt tau)`` into ``out``, in one kernel (``torque_commands``): ``tau``
        and ``out`` arrays when it is compiled (``compiled``), else lists."""
        COMMANDS._resolved(tau, Tt, self.table, out)

    def produced_into(self, command, out) -> None:
        """``produced(command)`` into ``out`` (``produced_torques``; arrays or lists as
        ``command_into``)."""
        PRODUCED._resolved(command, self.table, out)

    # -- the characterisation file ---------------------------------------------------------

    @classmethod
    def load(cls, path: Path, motors) -> "ActuatorSet":
        with open(path) as f:
            data = safe_load(f)
        table = data["actuators"]
        missing = [m for m in motors if m not in table]
        if missing:
            raise KeyError(f"{path}: no characterisation for motors {missing}")
        return cls(Actuator(**{k: float(v) for k, v in table[m].items()}) for m in motors)

    def dumps(self, motors, header: str) -> str:
        """The characterisation file's text (``load`` reads it): ``header``, then each
        motor's fields."""
        lines = [header.rstrip(), "actuators:"]
        for m, a in zip(motors, self.actuators):
            fields = ", ".join(f"{k}: {float(v):.6g}" for k, v in asdict(a).items())
            lines.append(f"  {m}: {{{fields}}}")
        return "\n".join(lines) + "\n"


def torque_commands(tau, Tt, table, out):
    """The commands that produce the motor torques ``Tt tau`` (``command_for``: each
    clipped to its motor's saturation, then the characterisation inverted), into
    ``out``. ``Tt``'s zeros are skipped (a non-finite torque stays on its own motors);
    ``table``: per motor its dead band, scale, offset and saturation."""
    for k in range(len(out)):
        d = 0.0
        for j in range(len(tau)):
            if Tt[k][j] != 0.0:
                d += Tt[k][j] * tau[j]
        b, s, o, sat = table[k][0], table[k][1], table[k][2], table[k][3]
        d = sat if d > sat else -sat if d < -sat else d
        x = (d - o) / s
        out[k] = x + b if x > 0.0 else x - b if x < 0.0 else 0.0


def produced_torques(command, table, out):
    """What each motor produces for ``command`` (``produced``), into ``out``."""
    for k in range(len(out)):
        c = command[k]
        b, s, o, sat = table[k][0], table[k][1], table[k][2], table[k][3]
        m = abs(c) - b
        p = (s * m if c > 0.0 else -s * m) if m > 0.0 else 0.0
        p += o
        out[k] = sat if p > sat else -sat if p < -sat else p


COMMANDS = kernel(torque_commands, signature=lambda t: t.void(*arrays(t, "r1 r2 r2 w1")))
PRODUCED = kernel(produced_torques, signature=lambda t: t.void(*arrays(t, "r1 r2 w1")))
