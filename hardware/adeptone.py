"""AdeptOne SCARA adapter: kinematics, the controller's model, and the robot in motor space.

The controller works in joint space (q1, q2, z, rz: pinocchio's model). The machine works
in motor space: the joint-3 motor turns the nut, the joint-4 motor the bolt, so turning
the flange with the nut held also moves it up (004 ch. 2, eq. 4.6), and every amplifier
is off in its own way (004 §3.1). ``AdeptOne`` sits between the two, on any motor-space
``Robot`` (the in-process simulated plant, or a servo computer over UDP):

    read:  motor encoders psi, dpsi  ->  q = T psi, dq = T dpsi
    write: joint torques tau_q  ->  motor torques tau_psi = T^T tau_q (power balance)
           -> clipped to the motor limits -> command = inverse characterisation(tau_psi)

T (the screw lead) comes from scenes/adeptone.yaml, the characterisation from the file it
names (scenes/adeptone_actuators.yaml); both are what identification wrote, never the
plant's truth. The plant is one arm drawn around scenes/adeptone.xml (the design) by
hardware/adeptone_plant.py: the file's ``arm`` names which (the arm identified). The
controller's dynamic model is the design's (pinocchio, from the scene's MJCF) with the
moving mass corrected to the identified gravity load; friction and actuator faults are
the identified ones.
"""

from __future__ import annotations

import math
import os
from functools import lru_cache
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin

from chamfer.jit import arrays, kernel
from chamfer.robots import ROBOTS as ROBOT_SPECS
from chamfer.scenes import preflight
from chamfer.scenes.base import HERE as SCENES_DIR
from chamfer.yaml_data import safe_load

from .actuators import COMMANDS, ActuatorSet
from .adeptone_plant import MOTORS, AdeptOnePlant, ArmTruth
from .calibration_files import calibration_file
from .mujoco_backend import RobotDescription, velocity_limit
from .robot import Robot, RobotState

JOINTS = ("j1", "j2", "j3", "j4")
IDENTIFIED_PATH = SCENES_DIR / "adeptone.yaml"  # the shipped default (read-only)


def load_identified(path: Path | None = None) -> dict:
    """The identified parameters: ``path``, else hardware/calibration_files.py's choice
    (``$CHAMFER_CALIBRATION_DIR/adeptone.yaml`` or the shipped default)."""
    if path is None:
        path = calibration_file("adeptone.yaml")
    with open(path) as f:
        data = safe_load(f)
    for key in ("friction", "inertia", "gravity_load", "effort_limit", "motor_limit"):
        data[key] = np.asarray(data[key], float)
    data["path"] = Path(path)
    return data


def coupling(screw_lead: float) -> np.ndarray:
    """T with q = T psi (eq. 4.6): z = psi3 + J34 psi4, J34 = lead / 2 pi; the other
    joints are their motors. psi3 is the nut in metres of quill travel (J33 = 1)."""
    T = np.eye(4)
    T[2, 3] = screw_lead / (2 * math.pi)
    return T


def pinocchio_from_mjcf_text(xml: str) -> pin.Model:
    """pin.buildModelFromMJCF takes a path, not text: go through a temporary file."""
    fd, path = tempfile.mkstemp(suffix=".xml", prefix="chamfer_robot_")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(xml)
        return pin.buildModelFromMJCF(path)
    finally:
        os.unlink(path)


@dataclass(frozen=True)
class ScaraKinematics:
    """Geometry of the planar arm + vertical stroke, measured from the compiled MJCF at q = 0.

    base_xy: J1 axis; a1, a2: link lengths; z0: tool-point height at q3 = 0; q3 moves the
    tool up by q3; tool yaw = q1 + q2 + q4 (zero at q = 0, the arm along world +x).
    """

    base_xy: tuple[float, float]
    a1: float
    a2: float
    z0: float
    lower: tuple[float, ...]
    upper: tuple[float, ...]

    @classmethod
    def from_model(cls, m: mujoco.MjModel, tool_site: str = "tool") -> "ScaraKinematics":
        d = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d)
        ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in JOINTS]
        p1, p2, p3 = (d.xanchor[ids[i]] for i in range(3))
        tool = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, tool_site)]
        a1 = float(np.hypot(*(p2 - p1)[:2]))
        a2 = float(np.hypot(*(tool - p2)[:2]))
        # the analytic IK below assumes the tool point sits on the J3/J4 axis, arm along +x
        if abs(tool[1] - p1[1]) > 1e-9 or abs(tool[0] - p3[0]) > 1e-9 or abs(tool[1] - p3[1]) > 1e-9:
            raise ValueError("tool point must lie on the J3/J4 axis, arm along +x at q = 0")
        rng = m.jnt_range[ids]
        return cls((float(p1[0]), float(p1[1])), a1, a2, float(tool[2]),
                   tuple(rng[:, 0]), tuple(rng[:, 1]))

    def forward(self, q) -> np.ndarray:
        """(x, y, z, rz) of the tool point, world."""
        q1, q2, q3, q4 = q
        x = self.base_xy[0] + self.a1 * math.cos(q1) + self.a2 * math.cos(q1 + q2)
        y = self.base_xy[1] + self.a1 * math.sin(q1) + self.a2 * math.sin(q1 + q2)
        return np.array([x, y, self.z0 + q3, q1 + q2 + q4])

    def inverse(self, pose) -> np.ndarray:
        """Joint positions putting the tool point at (x, y, z, rz), world.

        Elbow choice, fixed: q2 >= 0 (forearm turned counter-clockwise from the upper arm,
        seen from above; the elbow lies clockwise of the base-to-tool line). q4 is wrapped
        into (-pi, pi]. Raises ValueError outside the workspace or joint ranges.
        """
        x, y, z, rz = map(float, pose)
        where = f"the tool at ({x * 1e3:.1f}, {y * 1e3:.1f}, {z * 1e3:.1f}) mm, rz {math.degrees(rz):.1f} deg (world)"
        dx, dy = x - self.base_xy[0], y - self.base_xy[1]
        c2 = (dx * dx + dy * dy - self.a1 ** 2 - self.a2 ** 2) / (2 * self.a1 * self.a2)
        if not -1.0 <= c2 <= 1.0:
            raise ValueError(f"{where} is out of the arm's reach")
        q2 = math.acos(c2)
        q1 = math.atan2(dy, dx) - math.atan2(self.a2 * math.sin(q2), self.a1 + self.a2 * c2)
        q1 = math.remainder(q1, 2 * math.pi)
        q3 = z - self.z0
        q4 = math.remainder(rz - q1 - q2, 2 * math.pi)
        q = np.array([q1, q2, q3, q4])
        lo, hi = np.array(self.lower), np.array(self.upper)
        out = np.flatnonzero((q < lo - 1e-12) | (q > hi + 1e-12))
        if out.size:
            i = int(out[0])
            unit, k = ("mm", 1e3) if i == 2 else ("deg", math.degrees(1.0))   # j3 the quill
            raise ValueError(f"{where} needs {JOINTS[i]} at {q[i] * k:.1f} {unit}, outside its range "
                             f"{lo[i] * k:.1f} .. {hi[i] * k:.1f} {unit}")
        return q


def repair_site_frames(model: pin.Model, m: mujoco.MjModel) -> None:
    """Re-place pinocchio's site frames from MuJoCo's kinematics at q = 0.

    pin 4.1's MJCF importer misplaces a site two fixed bodies below a joint (it drops the
    outer fixed body's offset: the peg tip came out 20 mm high). Joint placements and
    inertias are right, so each site frame is set to oMi(parent joint)^-1 * site pose."""
    pdata = model.createData()
    pin.forwardKinematics(model, pdata, pin.neutral(model))
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    for fid, frame in enumerate(model.frames):
        if frame.type != pin.FrameType.OP_FRAME:
            continue
        sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, frame.name)
        if sid < 0:
            continue
        world = pin.SE3(d.site_xmat[sid].reshape(3, 3).copy(), d.site_xpos[sid].copy())
        frame.placement = pdata.oMi[frame.parentJoint].inverse() * world
        model.frames[fid] = frame


@lru_cache(maxsize=1)
def design_gravity_load() -> float:
    """The robot-alone j3 gravity load of the design (scenes/adeptone.xml), N."""
    from chamfer.scenes import robot_path

    bare = pin.buildModelFromMJCF(str(robot_path("adeptone")))
    return float(pin.computeGeneralizedGravity(bare, bare.createData(), pin.neutral(bare))[2])


def correct_moving_mass(model: pin.Model, gravity_load: float) -> None:
    """Give the quill (j3's body) the mass that makes the robot-alone j3 gravity load the
    identified ``gravity_load`` (N): what 004 §3.2 feeds forward, instead of the design's."""
    joint = model.getJointId("j3")
    body = model.inertias[joint]
    dm = (gravity_load - design_gravity_load()) / np.linalg.norm(model.gravity.linear)
    model.inertias[joint] = pin.Inertia(body.mass + dm, body.lever, body.inertia)


def describe_adeptone(scene, identified: dict | None = None) -> RobotDescription:
    """The controller's view: pinocchio model of the robot and its tool (from the scene's
    robot_xml, so the tool's inertia is included), tool frame, identified parameters."""
    ident = load_identified() if identified is None else identified
    model = pinocchio_from_mjcf_text(scene.robot_xml)
    repair_site_frames(model, scene.mj_model)
    names = [model.names[i] for i in range(1, model.njoints)]
    if tuple(names) != JOINTS:
        raise ValueError(f"pinocchio joints {names}, expected {JOINTS}")
    correct_moving_mass(model, float(ident["gravity_load"][2]))
    if not model.existFrame(scene.tool_site):
        raise ValueError(f"pinocchio model has no frame {scene.tool_site!r}")
    return RobotDescription(
        name="adeptone", model=model, tool_frame=model.getFrameId(scene.tool_site),
        joints=JOINTS, axes=ROBOT_SPECS["adeptone"].axes, axis_rows=ROBOT_SPECS["adeptone"].axis_rows,
        effort_limit=ident["effort_limit"], friction=ident["friction"], identified=ident,
        velocity_limit=velocity_limit(scene.mj_model, len(JOINTS)))


class AdeptOne(Robot):
    """The controller's joint-space AdeptOne over a motor-space robot ``motors``.

    ``motors`` is any ``Robot`` whose read/write are in motor space (``AdeptOnePlant`` in
    process, ``UdpServoClient`` for the emulator or a real servo computer): the same
    adapter code for both. Simulation-only attributes (mj_model, mj_data, reset, ...)
    are forwarded to an in-process plant.
    """

    def __init__(self, motors: Robot, description: RobotDescription, kinematics: ScaraKinematics,
                 identified: dict, compensate: bool = True):
        self.motors = motors
        self.kinematics = kinematics
        description.adopt(self)
        self.dt = motors.dt
        self.T = coupling(float(identified["screw_lead"]))
        self.Tt = self.T.T.copy()
        self._j34 = float(self.T[2, 3])  # the bolt's share of z: what T does, as one number
        COUPLE.resolve()
        self.motor_limit = np.asarray(identified["motor_limit"], float)
        self._limits = self.motor_limit.tolist()
        path = identified["path"].parent / identified["actuators_file"]
        self.actuators = ActuatorSet.load(path, MOTORS)
        self.compensate = compensate
        if hasattr(motors, "limit"):
            # a link carries raw commands: allow what compensation needs at the limits
            L = self.motor_limit
            motors.limit = np.maximum(np.abs(self.actuators.command_for(L)),
                                      np.abs(self.actuators.command_for(-L)))

    @property
    def actuators(self) -> ActuatorSet:
        """The characterisation the compensation inverts (identification sets a new one)."""
        return self._actuators

    @actuators.setter
    def actuators(self, value: ActuatorSet) -> None:
        self._actuators = value
        # the motor limit and then the amplifier's saturation clip the desired torque to
        # the smaller of the two: one clip per motor in the tick (_write_values)
        self._limited = ActuatorSet(
            replace(a, saturation=min(a.saturation if a.saturation > 0.0 else math.inf, lim))
            for a, lim in zip(value.actuators, self._limits))
        if self._limited.compiled:  # the kernel's T^T and its output (ActuatorSet.command_into)
            self._Tt_k, self._command = self.Tt, np.zeros(4)
        else:
            self._Tt_k = self.Tt.tolist()

    def __getattr__(self, name):
        # only reached for names the adapter lacks: simulation extras of the plant
        if name in ("motors", "_actuators", "_limits"):
            raise AttributeError(name)
        return getattr(self.motors, name)

    def sim_view(self):
        return self.motors.sim_view()  # the in-process plant's world; None over a link

    @property
    def fault(self) -> str | None:
        """The motors' (their link's) reason to stop, or None."""
        return self.motors.fault

    def read(self) -> RobotState:
        # q = T psi, in place (the motors' state is a fresh copy, so it becomes the joint
        # state): a kernel (``joint_state``), numba's or Python's on the arrays themselves
        s = self.motors.read()
        COUPLE._resolved(s.q, s.dq, self._j34)
        return s

    def write(self, tau) -> None:
        # tau_psi = T^T tau (the bolt also carries J34 times the z force), the clip and
        # the compensation in one kernel (ActuatorSet.command_into, called here directly)
        if self.compensate:
            lim = self._limited
            if lim.compiled:
                try:  # the loop's float64 array as it is; anything else converted
                    COMMANDS._resolved(tau, self._Tt_k, lim.table, self._command)
                except TypeError:
                    COMMANDS._resolved(np.asarray(tau, float), self._Tt_k, lim.table, self._command)
                self.motors.write(self._command)
            else:
                out = [0.0] * 4
                lim.command_into(np.asarray(tau, float).tolist(), self._Tt_k, out)
                self.motors.write(out)
            return
        t1, t2, t3, t4 = np.asarray(tau, float).tolist()
        self._write_values([t1, t2, t3, t4 + self._j34 * t3])

    def write_motors(self, desired) -> None:
        """Desired motor torques (motor space: identification, motor-level tests), clipped
        to the motor limits, through the compensation."""
        self._write_values(np.asarray(desired, float).tolist())

    def _write_values(self, desired: list) -> None:
        if self.compensate:
            self.motors.write(self._limited.command_for_values(desired))
        else:
            self.motors.write([lim if d > lim else -lim if d < -lim else d for d, lim in zip(desired, self._limits)])

    def set_enabled(self, mask) -> None:
        """Amplifier enable per motor (all on by default)."""
        self.motors.set_enabled(mask)

    def read_motors(self) -> RobotState:
        return self.motors.read()

    def close(self) -> None:
        self.motors.close()


def joint_state(q, dq, j34):
    """q = T psi and dq = T dpsi in place (eq. 4.6): T is the identity but for
    z = psi3 + J34 psi4, so two scalar updates where two 4 x 4 products cost more."""
    q[2] = q[2] + j34 * q[3]
    dq[2] = dq[2] + j34 * dq[3]


COUPLE = kernel(joint_state, signature=lambda t: t.void(*arrays(t, "w1 w1"), t.float64))


def make_adeptone(scene, start_pose_world=None, identified: dict | None = None,
                  link: str | None = None, compensate: bool = True,
                  truth: ArmTruth | None | str = "identified") -> AdeptOne:
    """The AdeptOne in ``scene`` with its tool point at ``start_pose_world`` = (x, y, z, rz)
    (m, rad, world) at t = 0, at rest. Without a start pose: q = 0.

    ``link=None`` runs the plant in process; ``link="udp://127.0.0.1:PORT"`` talks to a
    servo computer (or its emulator, which must run the same scene and start pose).
    Runs the fcl pre-flight at the start pose (robot vs fixture). Attribute
    ``kinematics`` holds the analytic SCARA model used for the IK.

    ``truth``: the simulated arm. By default the one the identified file names (``arm``,
    the arm identification ran on); an ``ArmTruth`` for another; None for the scene's
    model as compiled (the design, or what a test set in it).
    """
    ident = load_identified() if identified is None else identified
    kin = ScaraKinematics.from_model(scene.mj_model, scene.tool_site)
    q0 = np.zeros(4) if start_pose_world is None else kin.inverse(start_pose_world)
    description = describe_adeptone(scene, ident)
    if link is None:
        if isinstance(truth, str):
            truth = ArmTruth.draw(int(ident.get("arm", 0)))
        plant = AdeptOnePlant(scene, description, q0, truth)
        preflight.check_no_interpenetration(plant.mj_model, plant.mj_data, "base",
                                            scene.fixture_body)
        motors = plant
    else:
        from .servo_link import UdpServoClient

        motors = UdpServoClient.connect(link, n=len(MOTORS))
    return AdeptOne(motors, description, kin, ident, compensate)
