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

    def produced(self, command):
        c = np.asarray(command, float)
        p = self.s * np.sign(c) * np.maximum(np.abs(c) - self.b, 0.0) + self.o
        return np.clip(p, -self.sat, self.sat)

    def command_for(self, desired):
        d = np.clip(np.asarray(desired, float), -self.sat, self.sat)
        x = (d - self.o) / self.s
        return x + self.b * np.sign(x)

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
        table = {m: {k: round(float(v), 6) for k, v in asdict(a).items()}
                 for m, a in zip(motors, self.actuators)}
        with open(path, "w") as f:
            f.write(header.rstrip() + "\n")
            yaml.safe_dump({"actuators": table}, f, sort_keys=False)
