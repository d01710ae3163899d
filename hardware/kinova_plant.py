"""The simulated Gen3 Lite in current mode: a MuJoCo arm that takes motor currents.

The plant is one physical arm, drawn from a seed (think of it as the serial number). It
differs from the nominal model (scenes/kinova_gen3_lite.xml) the way 002 found the real
arm to (Tables 6.1-6.3), and none of it is visible to the adapter, the calibration or the
estimator, which only see ``CurrentModeArm`` (q, dq, measured current):

- current/torque ratio r (A per N m) per actuator: one value per actuator size (large
  joint 2; medium joints 1 and 3; small joints 4-6: the assumption 002 §2.4 makes to
  calibrate the joints without gravity torque), drawn within +-5 % of 002 Table 6.2, and a
  0.1 % unit-to-unit spread;
- Coulomb friction per joint, 0.8-1.2 x 002 Tables 6.2/6.3 (as current), applied as
  MuJoCo joint ``frictionloss`` (a true stiction constraint, not a smooth model);
- COM offsets of six of the seven link coordinates 002 Table 6.1 corrected (see
  COM_COORDS), each 0.6-1.2 x the difference measured there, either sign (link frame);
- measurement noise on the reported current (white, ``noise`` A standard deviation), and
  optionally on the reported joint velocities (``velocity_noise`` rad/s; 0 by default:
  the real arm's is not measured, and the friction blend's 7 mrad/s assume it is small).

Produced torque = commanded current / r (the drive's current loop is ideal), clipped to
the effort limits; the reported current is the command plus noise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from chamfer.jit import arrays, kernel

from .current_mode import ActuatorFeedback, CurrentModeArm
from .mujoco_backend import MujocoRobot, RobotDescription

JOINTS = tuple(f"joint_{i}" for i in range(1, 7))
# 002 Table 6.2 (joints 1-4 of the thesis = indices 1-4) and 6.3 (indices 0, 5), averages
TABLE_RATIO = np.array([1.028151, 0.307416, 1.028151, 1.907429, 2.037300, 1.972365])  # A / N m
TABLE_FRICTION = np.array([0.531819, 1.477590, 0.669460, 0.301255, 0.373231, 0.592300])  # A
SIZES = ("medium", "large", "medium", "small", "small", "small")
SIZE_RATIO = {"large": 0.307416, "medium": 1.028151, "small": 1.972365}
# 002 Table 6.1: the COM coordinates calibrated and how far they moved (mm)
# Upper wrist z (10.81 mm there) is left out: it moves the upper wrist's mass along joint
# 5's axis, which is the lower wrist's x, so no gravity sweep tells it from lower wrist x
# (002 Fig. 6.1b saw the two change together). The plant's offset along that line is
# all lower wrist x, where calibration puts it.
COM_COORDS = (("upper_wrist", 1, 11.76), ("lower_wrist", 1, 7.66), ("forearm", 0, 37.33),
              ("arm", 0, 28.29), ("upper_wrist", 0, 8.34), ("lower_wrist", 0, 7.34))
DEFAULT_NOISE = 0.02  # A
NOISE_BATCH = 256     # ticks of measurement noise drawn from the generator at once


@dataclass
class ArmTruth:
    """What one simulated arm really is (tests and reports only)."""

    ratio: np.ndarray                     # A / N m
    friction: np.ndarray                  # A (friction torque = friction / ratio)
    com_offset: dict = field(default_factory=dict)   # body -> (3,) m, in the body frame
    noise: float = DEFAULT_NOISE          # A, std of the current measurement
    velocity_noise: float = 0.0           # rad/s, std of the joint velocity measurement

    @property
    def friction_torque(self) -> np.ndarray:
        return self.friction / self.ratio

    @classmethod
    def draw(cls, seed: int, noise: float = DEFAULT_NOISE) -> "ArmTruth":
        rng = np.random.default_rng([8, seed])
        size = {s: SIZE_RATIO[s] * rng.uniform(0.95, 1.05) for s in ("large", "medium", "small")}
        ratio = np.array([size[s] for s in SIZES]) * (1 + rng.normal(0, 0.001, 6))
        friction = TABLE_FRICTION * rng.uniform(0.8, 1.2, 6)
        offsets: dict[str, np.ndarray] = {}
        for body, axis, mm in COM_COORDS:
            v = offsets.setdefault(body, np.zeros(3))
            v[axis] = rng.choice((-1.0, 1.0)) * rng.uniform(0.6, 1.2) * mm * 1e-3
        return cls(ratio, friction, offsets, noise)

    def nominal(self) -> "ArmTruth":
        return ArmTruth(TABLE_RATIO.copy(), TABLE_FRICTION.copy(), {}, self.noise)


def apply_truth(m: mujoco.MjModel, truth: ArmTruth) -> None:
    """Make the compiled model this arm: COM offsets and joint friction (in place)."""
    for body, off in truth.com_offset.items():
        m.body_ipos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)] += off
    for k, name in enumerate(JOINTS):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        m.dof_frictionloss[m.jnt_dofadr[j]] = truth.friction_torque[k]
        # stiction as hard as the 1 ms step allows (MuJoCo's default 20 ms time constant
        # lets a joint creep at a fraction of F)
        m.dof_solref[m.jnt_dofadr[j]] = (2 * m.opt.timestep, 1.0)
    mujoco.mj_setConst(m, mujoco.MjData(m))  # subtree masses/COMs derived from ipos


class KinovaPlant(CurrentModeArm):
    """The Gen3 Lite of ``truth`` in ``scene`` (a Scene or a bare MjModel of the arm),
    servoed by current. ``sim`` is the MuJoCo backend underneath (its F/T sensor is the
    simulation's ground truth, for checking the estimate only)."""

    def __init__(self, scene, q0, truth: ArmTruth, seed: int = 0, tool_site: str = "tool"):
        m = scene if isinstance(scene, mujoco.MjModel) else scene.mj_model
        apply_truth(m, truth)
        limit = np.array([m.jnt_actfrcrange[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j), 1]
                          for j in JOINTS])
        desc = RobotDescription("kinova_plant", None, -1, JOINTS, (), (), limit, np.zeros(6), {})
        kw = {"tool_site": tool_site} if isinstance(scene, mujoco.MjModel) else {}
        self.sim = MujocoRobot(scene, desc, q0, **kw)
        self.truth = truth
        self.n = 6
        self.dt = self.sim.dt
        self.limit = limit
        self._inv_ratio = 1.0 / truth.ratio
        self._inv_ratio_list, self._limit_list = self._inv_ratio.tolist(), limit.tolist()
        # the tick's kernels (``feedback``, ``produced_torques``), resolved once: numba's
        # take arrays (the noise batch, the command), Python's lists
        self._feedback, self._torques = FEEDBACK.resolve(), TORQUES.resolve()
        self._compiled = FEEDBACK.compiled and TORQUES.compiled
        self._rng = np.random.default_rng([80, seed])
        self._batch: list = []   # standard normals, one row a tick (_noise)
        self._next = 0
        self._pattern = None
        self._state = None
        self._quiet = np.zeros(0) if self._compiled else []   # no noise drawn
        # the current commanded last (A): at first the one that holds the arm at q0 (the
        # sim's reset holds it with true torques)
        cmd = self.sim._ctrl * truth.ratio
        self._cmd = cmd if self._compiled else cmd.tolist()
        self.running = False

    @property
    def mj_model(self):
        return self.sim.mj_model

    @property
    def mj_data(self):
        return self.sim.mj_data

    @property
    def time(self) -> float:
        return self.sim.time

    def start(self) -> None:
        self.running = True

    def read(self) -> ActuatorFeedback:
        t, sim = self.truth, self.sim
        s, sv = t.noise, t.velocity_noise
        z = self._noise(s > 0, sv > 0) if s > 0 or sv > 0 else self._quiet
        if self._compiled:
            q, dq, current = np.empty(self.n), np.empty(self.n), np.empty(self.n)
            self._feedback(self._cmd, z, s, sv, sim._qpos, sim._qvel, q, dq, current)
            return ActuatorFeedback(sim.mj_data.time, q, dq, current)
        q, dq, current = [0.0] * self.n, [0.0] * self.n, [0.0] * self.n
        self._feedback(self._cmd, z, s, sv, sim._qpos.tolist(), sim._qvel.tolist(), q, dq, current)
        return ActuatorFeedback(sim.mj_data.time, np.array(q), np.array(dq), np.array(current))

    def _noise(self, current: bool, velocity: bool) -> list:
        """This tick's standard normals: six for the current, then six for the velocities,
        as the truth has them. Drawn ``NOISE_BATCH`` ticks at a time, the same numbers in
        the same order as one draw per tick (the generator keeps nothing between draws).
        When the truth changes what it draws, the generator goes back to where one draw
        per tick would have left it."""
        pattern = (current, velocity)
        if pattern != self._pattern or self._next == len(self._batch):
            rng = self._rng
            if self._next < len(self._batch):   # the rest of the old batch: not drawn
                rng.bit_generator.state = self._state
                rng.standard_normal((self._next, len(self._batch[0])))
            self._state = rng.bit_generator.state
            batch = rng.standard_normal((NOISE_BATCH, 6 * (current + velocity)))
            self._batch = batch if self._compiled else batch.tolist()
            self._pattern, self._next = pattern, 0
        z = self._batch[self._next]
        self._next += 1
        return z

    @property
    def _current(self) -> np.ndarray:
        """The current commanded last (A)."""
        return np.array(self._cmd)

    def write(self, current) -> None:
        # the produced torques c / r clipped to the effort limits (``produced_torques``):
        # numba's kernel straight into MuJoCo's controls, then the step (``MujocoRobot.
        # write``'s, written out here, where the calls cost more than what they do)
        sim = self.sim
        if self._compiled:
            c = current if type(current) is np.ndarray else np.array(current, float)
            try:
                self._torques(c, self._inv_ratio, self.limit, sim._ctrl, self._cmd)
            except TypeError:   # not float64: converted
                self._torques(np.asarray(c, float), self._inv_ratio, self.limit, sim._ctrl, self._cmd)
            m, d = sim.mj_model, sim.mj_data
            mujoco.mj_step2(m, d)
            mujoco.mj_step1(m, d)
            return
        c = current.tolist() if isinstance(current, np.ndarray) else list(map(float, current))
        tau, self._cmd = [0.0] * len(c), [0.0] * len(c)
        self._torques(c, self._inv_ratio_list, self._limit_list, tau, self._cmd)
        sim.write(tau)

    def stop(self) -> None:
        # simulation: "high-level servoing" = the arm stops being driven
        self.running = False
        self.sim.close()

    def true_wrench(self) -> np.ndarray:
        """Ground truth environment wrench on the tool (one tick late; checks only)."""
        return self.sim.true_environment_wrench()


def feedback(cmd, z, s, sv, qpos, qvel, q, dq, current):
    """``KinovaPlant.read``'s arithmetic: ``current`` the command plus its noise, normal(0,
    s) as numpy draws it, 0 + s z (without noise the command + 0.0, as the array form
    adds it); ``q`` the joint positions; ``dq`` the velocities plus sv times the row's
    last normals when ``sv`` > 0. ``z`` this tick's standard normals (``_noise``)."""
    n = len(cmd)
    off = len(z) - n
    for k in range(n):
        current[k] = cmd[k] + (0.0 + s * z[k]) if s > 0.0 else cmd[k] + 0.0
        q[k] = qpos[k]
        dq[k] = qvel[k] + (0.0 + sv * z[off + k]) if sv > 0.0 else qvel[k]


def produced_torques(current, inv_ratio, limit, out, kept):
    """``KinovaPlant.write``'s arithmetic: the torque each current produces, current
    times the inverse ratio, clipped to the joint's effort limit, into ``out``; the
    currents themselves into ``kept``."""
    for k in range(len(current)):
        c, m = current[k], limit[k]
        x = c * inv_ratio[k]
        out[k] = m if x > m else -m if x < -m else x
        kept[k] = c


FEEDBACK = kernel(feedback, signature=lambda t: t.void(*arrays(t, "r1 r1"), t.float64, t.float64,
                                                      *arrays(t, "r1 r1 w1 w1 w1")))
TORQUES = kernel(produced_torques, signature=lambda t: t.void(*arrays(t, "r1 r1 r1 w1 w1")))
