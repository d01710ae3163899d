"""The simulated AdeptOne as its servo computer sees it: motors, not joints.

``AdeptOnePlant`` is what sits behind the amplifiers: it takes motor torque *commands*
(N m, N for the nut) and returns encoder readings (motor angles; the nut in metres of
quill travel) and the wrist F/T wrench. Each command first passes through the motor's
fault (dead band, scale, offset, saturation: hardware/actuators.py), whose true values
the plant reads from the compiled MJCF's <numeric name="fault_mK"> entries and nowhere
else: the adapter and the estimators never see them.

This is the object the UDP servo emulator runs in its own process, and the one the
in-process simulation wraps: both paths share it.
"""

from __future__ import annotations

import numpy as np

from .actuators import Actuator, ActuatorSet
from .mujoco_backend import MujocoRobot

MOTORS = ("m1", "m2", "m3", "m4")


def plant_faults(m) -> ActuatorSet:
    """The plant's true actuator faults, from the MJCF custom numerics."""
    import mujoco

    out = []
    for name in MOTORS:
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, f"fault_{name}")
        if i < 0:
            out.append(Actuator())  # an ideal motor
            continue
        adr, size = int(m.numeric_adr[i]), int(m.numeric_size[i])
        b, s, o, sat = (float(v) for v in m.numeric_data[adr:adr + size])
        out.append(Actuator(b, s, o, sat))
    return ActuatorSet(out)


class AdeptOnePlant(MujocoRobot):
    """Motor-space MuJoCo AdeptOne with its actuator faults (servo side).

    ``read()`` returns motor positions/velocities in ``q``/``dq``; ``write(u)`` takes motor
    commands. ``reset(q0)`` takes *joint* positions (setting up a simulation is not a
    servo operation) and holds the arm with the motor torques that carry its weight,
    as produced torques (the fault is bypassed for that first tick only).
    """

    def __init__(self, scene, description, q0):
        super().__init__(scene, description, q0, motors=MOTORS)
        self.faults = plant_faults(self.mj_model)
        self.last_command = np.zeros(self.n)
        self.enabled = np.ones(self.n)

    def set_enabled(self, mask) -> None:
        """Amplifier enable per motor: a disabled motor produces nothing, not even its
        offset (004 measured gravity loads 'with the motor power turned off')."""
        self.enabled = np.asarray(mask, bool).astype(float)

    def write(self, command) -> None:
        self.last_command = np.asarray(command, float)
        super().write(self.faults.produced(self.last_command) * self.enabled)

    @property
    def produced(self) -> np.ndarray:
        """Torques the motors produce now (the plant's truth; tests only)."""
        return self._ctrl.copy()
