"""The simulated AdeptOne as its servo computer sees it: motors, not joints.

``AdeptOnePlant`` is what sits behind the amplifiers: it takes motor torque *commands*
(N m, N for the nut) and returns encoder readings (motor angles; the nut in metres of
quill travel) and the wrist F/T wrench. Each command first passes through the motor's
fault (dead band, scale, offset, saturation: hardware/actuators.py), whose true values
the plant reads from the compiled MJCF's <numeric name="fault_mK"> entries and nowhere
else: the adapter and the estimators never see them.

The plant is one physical arm, drawn from a seed (``ArmTruth.draw``: the serial number).
scenes/adeptone.xml holds 004 ch. 3's values, the design; a drawn arm differs from them
the way one AdeptOne differs from another, and only identification finds out how:

- motor Coulomb friction, normal about 004's value with the spread 004 §3.1 measured
  over its trials (J1 1.39 of 5.4 N m, J2 0.72 of 4.4 N m, J3 0.56 of 13.6 N, J4 0.01
  of 0.36 N m, as fractions of the mean), cut at 2 sigma;
- reflected motor inertia (armature) of every joint and the quill's moving mass (the
  51 N gravity load), within +-10 % (004 gives no spread);
- each amplifier's dead band, scale, offset and saturation within +-10 % of 004 §3.1's
  (a fault 004 did not see stays absent: a zero stays zero).

This is the object the UDP servo emulator runs in its own process, and the one the
in-process simulation wraps: both paths share it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import mujoco
import numpy as np

from .actuators import PRODUCED, Actuator, ActuatorSet
from .mujoco_backend import MujocoRobot

MOTORS = ("m1", "m2", "m3", "m4")
# 004 §3.1: standard deviation / mean of each motor's Coulomb friction over its trials
FRICTION_SPREAD = np.array([1.39 / 5.4, 0.72 / 4.4, 0.56 / 13.6, 0.01 / 0.36])
SPREAD = 0.10   # where 004 reports none


@lru_cache(maxsize=1)
def _design():
    """The design's values (scenes/adeptone.xml), read once."""
    from chamfer.scenes import robot_path

    m = mujoco.MjModel.from_xml_path(str(robot_path("adeptone")))
    return ArmTruth(friction=_friction(m), armature=m.dof_armature[:4].copy(),
                    moving_mass=float(m.body_mass[_id(m, mujoco.mjtObj.mjOBJ_BODY, "quill")]),
                    faults=plant_faults(m).actuators)


def _id(m, kind, name) -> int:
    return mujoco.mj_name2id(m, kind, name)


def _friction(m) -> np.ndarray:
    """Motor friction m1..m4: j1, j2 and the bolt (j4) on their joints, the nut on its tendon."""
    return np.array([m.dof_frictionloss[0], m.dof_frictionloss[1],
                     m.tendon_frictionloss[0], m.dof_frictionloss[3]])


@dataclass(frozen=True)
class ArmTruth:
    """What one simulated AdeptOne really is (the plant, tests and reports only)."""

    friction: np.ndarray        # motor Coulomb friction, N m (N for the nut)
    armature: np.ndarray        # reflected motor inertia per joint, kg m^2 (kg for j3)
    moving_mass: float          # the quill's mass, kg (the robot's share of the j3 load)
    faults: tuple               # one Actuator per motor

    @classmethod
    def nominal(cls) -> "ArmTruth":
        """004's AdeptOne exactly (scenes/adeptone.xml)."""
        return _design()

    @classmethod
    def draw(cls, seed: int) -> "ArmTruth":
        """Arm ``seed``: 004's values perturbed as the module doc says."""
        rng = np.random.default_rng([4, seed])
        d = _design()
        u = lambda n=None: rng.uniform(1 - SPREAD, 1 + SPREAD, n)  # noqa: E731
        friction = d.friction * (1 + FRICTION_SPREAD * np.clip(rng.standard_normal(4), -2, 2))
        faults = tuple(replace(a, dead_band=a.dead_band * u(), scale=a.scale * u(),
                               offset=a.offset * u(), saturation=a.saturation * u())
                       for a in d.faults)
        return cls(friction, d.armature * u(4), d.moving_mass * u(), faults)

    def apply(self, m: mujoco.MjModel) -> None:
        """Make the compiled model ``m`` this arm (in place; absolute values, so applying
        twice is applying once)."""
        m.dof_frictionloss[[0, 1, 3]] = self.friction[[0, 1, 3]]
        m.tendon_frictionloss[0] = self.friction[2]
        m.dof_armature[:4] = self.armature
        m.body_mass[_id(m, mujoco.mjtObj.mjOBJ_BODY, "quill")] = self.moving_mass
        for name, a in zip(MOTORS, self.faults):
            i = _id(m, mujoco.mjtObj.mjOBJ_NUMERIC, f"fault_{name}")
            adr = int(m.numeric_adr[i])
            m.numeric_data[adr:adr + 4] = (a.dead_band, a.scale, a.offset, a.saturation)
        mujoco.mj_setConst(m, mujoco.MjData(m))   # subtree masses follow the new mass


def plant_faults(m) -> ActuatorSet:
    """The plant's true actuator faults, from the MJCF custom numerics."""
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

    ``truth``: the arm to be (``ArmTruth.draw(seed)``), applied to the scene's model;
    None leaves the model as compiled (tests that set a parameter of it themselves).
    """

    def __init__(self, scene, description, q0, truth: ArmTruth | None = None):
        if truth is not None:
            truth.apply(scene if isinstance(scene, mujoco.MjModel) else scene.mj_model)
        self.truth = truth
        super().__init__(scene, description, q0, motors=MOTORS)
        self.faults = plant_faults(self.mj_model)
        self._command = [0.0] * self.n
        self.enabled = np.ones(self.n)
        self._disabled: list[int] = []

    def set_enabled(self, mask) -> None:
        """Amplifier enable per motor: a disabled motor produces nothing, not even its
        offset (004 measured gravity loads 'with the motor power turned off')."""
        self.enabled = np.asarray(mask, bool).astype(float)
        self._disabled = [k for k, on in enumerate(self.enabled.tolist()) if not on]

    @property
    def last_command(self) -> np.ndarray:
        """The motor commands last written."""
        return np.array(self._command)

    def write(self, command) -> None:
        # through the fault, into MuJoCo's controls (ActuatorSet.produced_into: arrays to
        # numba's kernel, lists to Python's), then the step (``MujocoRobot.write``'s): both
        # written out here, where the calls cost more than what they do
        faults = self.faults
        if faults.compiled:
            c = command if type(command) is np.ndarray else np.array(command, float)
            self._command = c.tolist()
            ctrl = self._ctrl
            PRODUCED._resolved(c, faults.table, ctrl)
            for k in self._disabled:
                ctrl[k] *= 0.0
            m, d = self.mj_model, self.mj_data
            mujoco.mj_step2(m, d)
            mujoco.mj_step1(m, d)
            return
        c = command if type(command) is list else (
            command.tolist() if isinstance(command, np.ndarray) else [float(x) for x in command])
        self._command = c
        produced = [0.0] * self.n
        self.faults.produced_into(c, produced)
        for k in self._disabled:
            produced[k] *= 0.0
        super().write(produced)

    @property
    def produced(self) -> np.ndarray:
        """Torques the motors produce now (the plant's truth; tests only)."""
        return self._ctrl.copy()
