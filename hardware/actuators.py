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
import yaml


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

    # Both directions run every tick on four motors, where numpy's per-call cost is
    # larger than the arithmetic: plain floats are 2.5x faster here (1.9 vs 4.7 µs). The
    # ``*_values`` forms take and give lists, for the adapter's tick (no array at all).

    def produced(self, command) -> np.ndarray:
        command = np.asarray(command, float)
        if command.ndim > 1:  # a batch of commands, one per row (characterisation, tests)
            return np.array([self.produced(row) for row in command])
        return np.array(self.produced_values(command.tolist()))

    def produced_values(self, command: list) -> list:
        out = []
        for c, (b, s, o, sat) in zip(command, self._rows):
            m = abs(c) - b
            p = (s * m if c > 0.0 else -s * m) if m > 0.0 else 0.0
            p += o
            out.append(sat if p > sat else -sat if p < -sat else p)
        return out

    def command_for(self, desired) -> np.ndarray:
        desired = np.asarray(desired, float)
        if desired.ndim > 1:
            return np.array([self.command_for(row) for row in desired])
        return np.array(self.command_for_values(desired.tolist()))

    def command_for_values(self, desired: list) -> list:
        out = []
        for d, (b, s, o, sat) in zip(desired, self._rows):
            d = sat if d > sat else -sat if d < -sat else d
            x = (d - o) / s
            out.append(x + b if x > 0.0 else x - b if x < 0.0 else 0.0)
        return out

    # -- the characterisation file ---------------------------------------------------------

    @classmethod
    def load(cls, path: Path, motors) -> "ActuatorSet":
        with open(path) as f:
            data = yaml.safe_load(f)
        table = data["actuators"]
        missing = [m for m in motors if m not in table]
        if missing:
            raise KeyError(f"{path}: no characterisation for motors {missing}")
        return cls(Actuator(**{k: float(v) for k, v in table[m].items()}) for m in motors)

    def dump(self, path: Path, motors, header: str) -> None:
        lines = [header.rstrip(), "actuators:"]
        for m, a in zip(motors, self.actuators):
            fields = ", ".join(f"{k}: {float(v):.6g}" for k, v in asdict(a).items())
            lines.append(f"  {m}: {{{fields}}}")
        Path(path).write_text("\n".join(lines) + "\n")
