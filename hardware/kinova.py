"""Kinova Gen3 Lite: the controller's pinocchio model and the adapter over current mode.

``kinova_model`` builds pinocchio from the same MJCF as the plant (one geometry for both).
``Kinova`` is the ``Robot`` the run loop drives, over any ``CurrentModeArm`` (the
simulated plant of hardware/kinova_plant.py, or the real arm's kortex backend):

    read:  q, dq, measured current  ->  q, dq, and the environment's wrench on the tool
           estimated from the currents and the model (hardware/kinova_wrench.py)
    write: joint torques  ->  clipped to the effort limits  ->  currents c = r * tau
           (002 eq. 3.13, r the calibrated current/torque ratios)

Gravity and friction compensation are the control law's (it holds the calibrated model:
COMs corrected as calibration found them, ``friction`` the calibrated Coulomb torques),
so every law in controllers/ runs on this arm the same way it runs on the AdeptOne.
The calibration file (scenes/kinova_calibration.yaml) is what ``chamfer calibrate
--robot kinova`` wrote; the plant's truth is never read here.
"""

from __future__ import annotations

import os
from pathlib import Path

import math

import mujoco
import numpy as np
import pinocchio as pin

from chamfer.jit import arrays, kernel
from chamfer.model_terms import ModelTerms
from chamfer.robots import ROBOTS as ROBOT_SPECS
from chamfer.scenes.base import HERE as SCENES_DIR
from chamfer.yaml_data import safe_load

from .adeptone import pinocchio_from_mjcf_text, repair_site_frames
from .calibration_files import calibration_file
from .current_mode import CurrentModeArm
from .mujoco_backend import RobotDescription, velocity_limit
from .robot import Robot, RobotState

XML_PATH = SCENES_DIR / "kinova_gen3_lite.xml"
JOINTS = tuple(f"joint_{i}" for i in range(1, 7))
EE_BODY = "end_effector_link"
TOOL_FRAME = "tool_frame"  # the published tool frame; scenes' "tool" site is the part's tip
LINK_BODIES = ("shoulder", "arm", "forearm", "lower_wrist", "upper_wrist", "end_effector_link")
CALIBRATION_PATH = SCENES_DIR / "kinova_calibration.yaml"  # the shipped default (read-only)
# Where the arm stands for a fixture task: its base this far from the task frame's origin
# (world axes), on a pedestal (not modelled: no collision geometry). The peg-in-hole frame
# at (0.55, 0.25, 0.40) m is out of reach from the world origin, and a wrist-down tool
# reaches 0.20-0.30 m out only below about 0.3 m above the base. The fixture stays where
# the task puts it.
MOUNT_FROM_TASK = (-0.30, 0.0, -0.20)
# The task axes (declared in chamfer/robots.py, where the loader reads them); the two
# rotations left over are held by the law
AXES, AXIS_ROWS = ROBOT_SPECS["kinova"].axes, ROBOT_SPECS["kinova"].axis_rows
# An elbow-up, wrist-down guess for the start-pose IK (rad)
IK_GUESS = (-0.16, -0.18, 1.38, 1.57, 1.58, 1.41)


def _is_path(source) -> bool:
    if isinstance(source, Path):
        return True
    return "<" not in source and os.path.exists(source)


def kinova_model(xml_text_or_path: str | Path = XML_PATH,
                 tool_frame: str = TOOL_FRAME) -> tuple[pin.Model, int]:
    """Pinocchio model of the arm (and whatever the MJCF holds below tool_mount) and the
    id of ``tool_frame``. Accepts a file path or MJCF text (e.g. a scene's robot_xml).

    Site frames are re-placed from MuJoCo's kinematics at q = 0 (pin 4.1's importer
    misplaces sites two fixed bodies below a joint, e.g. a peg's tip under tool_mount)."""
    if _is_path(xml_text_or_path):
        path = str(xml_text_or_path)
        model = pin.buildModelFromMJCF(path)
        m = mujoco.MjModel.from_xml_path(path)
    else:
        model = pinocchio_from_mjcf_text(xml_text_or_path)
        m = mujoco.MjModel.from_xml_string(xml_text_or_path)
    repair_site_frames(model, m)
    names = tuple(model.names[i] for i in range(1, model.njoints))
    if names != JOINTS:
        raise ValueError(f"pinocchio joints {names}, expected {JOINTS}")
    if not model.existFrame(tool_frame):
        raise ValueError(f"pinocchio model has no frame {tool_frame!r}")
    return model, model.getFrameId(tool_frame)


# -- calibration file --------------------------------------------------------------------

def load_calibration(path: Path | None = None) -> dict:
    """ratio (A/N m), friction (A), com_offset {body: [x, y, z] m, link frame}; from
    ``path``, else ``$CHAMFER_CALIBRATION_DIR`` or the shipped default (CALIBRATION_PATH)."""
    path = Path(path) if path is not None else calibration_file("kinova_calibration.yaml")
    if not path.exists():
        raise FileNotFoundError(f"{path}: no Kinova calibration; run `chamfer calibrate --robot kinova`")
    with open(path) as f:
        data = safe_load(f)
    for key in ("ratio", "friction"):
        arr = np.asarray(data.get(key), float).reshape(-1)
        if arr.size != 6 or not np.all(np.isfinite(arr)) or (key == "ratio" and np.any(arr <= 0)):
            raise ValueError(f"{path}: '{key}' must be 6 finite numbers" + (" > 0" if key == "ratio" else ""))
        data[key] = arr
    data["com_offset"] = {k: np.asarray(v, float).reshape(3) for k, v in (data.get("com_offset") or {}).items()}
    data["path"] = path
    return data


def apply_com_offsets(model: pin.Model, offsets: dict) -> None:
    """Move link COMs by ``offsets`` (body frame = joint frame in an MJCF import)."""
    for body, off in offsets.items():
        if not model.existBodyName(body) and body not in LINK_BODIES:
            raise ValueError(f"unknown link {body!r}")
        jid = model.frames[model.getFrameId(body)].parentJoint
        Y = model.inertias[jid]
        model.inertias[jid] = pin.Inertia(Y.mass, Y.lever + np.asarray(off, float), Y.inertia)


def mount_model(model: pin.Model, position) -> None:
    """Stand the arm's base at ``position`` (world): the first joint's placement and the
    frames fixed to the world move with it."""
    M = pin.SE3(np.eye(3), np.asarray(position, float))
    model.jointPlacements[1] = M * model.jointPlacements[1]
    for fid, frame in enumerate(model.frames):
        if fid > 0 and frame.parentJoint == 0:
            frame.placement = M * frame.placement
            model.frames[fid] = frame


def mount_mujoco(m: mujoco.MjModel, position) -> None:
    """The same in the compiled plant: the base body is welded to the world."""
    m.body_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "base")] = position


def inverse_kinematics(model: pin.Model, frame: int, target: pin.SE3, q0=IK_GUESS,
                       iters: int = 200, tol: float = 1e-9) -> np.ndarray:
    """Joint positions placing ``frame`` at ``target`` (damped Newton on the SE(3) log,
    inside the joint limits). Raises ValueError when it does not converge."""
    data = model.createData()
    q = np.array(q0, float)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for _ in range(iters):
        pin.framesForwardKinematics(model, data, q)
        iMd = data.oMf[frame].actInv(target)
        err = pin.log6(iMd).vector  # in the frame: what moves it onto the target
        if err @ err < tol * tol:
            return q
        J = pin.computeFrameJacobian(model, data, q, frame, pin.ReferenceFrame.LOCAL)
        J = -pin.Jlog6(iMd.inverse()) @ J
        q = np.clip(q - J.T @ np.linalg.solve(J @ J.T + 1e-6 * np.eye(6), err), lo, hi)
    raise ValueError(f"start pose {target.translation.round(4).tolist()} out of the arm's reach")


def pose_target(pose_world) -> pin.SE3:
    """(x, y, z, rz) with the tool hanging straight down (its site frame z up), yaw rz."""
    x, y, z, rz = map(float, pose_world)
    c, s = math.cos(rz), math.sin(rz)
    return pin.SE3(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array([x, y, z]))


def describe_kinova(robot_xml: str, tool_site: str, calibration: dict, mount=None,
                    velocity_limit=None) -> RobotDescription:
    """The controller's model: nominal MJCF + tool, COMs corrected as calibrated, stood
    at ``mount``; friction as torque = calibrated current / ratio."""
    model, fid = kinova_model(robot_xml, tool_site)
    apply_com_offsets(model, calibration["com_offset"])
    if mount is not None:
        mount_model(model, mount)
    return RobotDescription(
        name="kinova", model=model, tool_frame=fid, joints=JOINTS, axes=AXES, axis_rows=AXIS_ROWS,
        effort_limit=np.array(model.effortLimit, float),
        friction=calibration["friction"] / calibration["ratio"], identified=calibration,
        velocity_limit=velocity_limit)


# -- the adapter -------------------------------------------------------------------------

class Kinova(Robot):
    """The Gen3 Lite as the controller sees it, over any ``CurrentModeArm``.

    ``laws``: the law a task names is run as this robot's current-based impedance
    (controllers/current_impedance.py) when it needs what a 6-DOF, sensorless arm under a
    4-axis task lacks: NAC servos every joint to a joint-space model the task steers in
    four directions only, so the two rotations it leaves free would drift (run.py asks
    ``law_for``). Simulation extras (mj_model, mj_data, time) come from the arm.
    """

    laws = {"nac": "current_impedance", "implicit": "current_impedance",
            "opspace": "current_impedance", "impedance": "current_impedance"}

    def __init__(self, arm: CurrentModeArm, description: RobotDescription, calibration: dict,
                 observer=None):
        from .kinova_wrench import WrenchObserver

        self.arm = arm
        description.adopt(self)
        self.dt = arm.dt
        self.ratio = np.asarray(calibration["ratio"], float)
        self._ratio = self.ratio.tolist()
        # the tick's tool Jacobian and g(q), taken once by the observer in ``read`` and
        # read again at the same q by the kinematics and the law (``Robot.terms``)
        self.terms = observer.terms if observer is not None else ModelTerms(self.model, self.tool_frame)
        self.observer = observer or WrenchObserver(self.model, self.tool_frame, self.friction, self.dt,
                                                   terms=self.terms)
        self._last_torque = [0.0] * 6
        # the write's kernel, resolved once (``joint_currents``): its arguments arrays
        # (numba's) or lists (Python's)
        self._currents, self._compiled = CURRENTS.resolve(), CURRENTS.compiled
        self._closed = False
        # reached and checked now (a real arm that cannot be is refused while the run is
        # built); current mode only in ``start``, as the loop begins
        arm.connect()

    def start(self) -> None:
        try:
            self.arm.start()
        except RuntimeError as e:   # refused current mode, handed back: the loop faults with it
            self.fault = str(e)

    def law_for(self, name: str) -> str:
        return self.laws.get(name, name)

    def __getattr__(self, name):
        if name == "arm":
            raise AttributeError(name)
        return getattr(self.arm, name)

    def sim_view(self):
        sim = getattr(self.arm, "sim", None)  # the simulated arm's world; None on the real arm
        return sim.sim_view() if sim is not None else None

    def read(self) -> RobotState:
        fb = self.arm.read()
        # the motor torques current / ratio, divided joint by joint in the observer
        wrench = self.observer.update(fb.q, fb.dq, fb.current, self._ratio)
        return RobotState(fb.t, fb.q, fb.dq, wrench, self.observer.r)

    @property
    def last_torque(self) -> np.ndarray:
        """The joint torques last commanded, after the clip (N m)."""
        return np.array(self._last_torque)

    def write(self, tau) -> None:
        # the clip to the effort limits and the currents c = r * tau (002 eq. 3.13), one
        # kernel; the currents a new array (or list) each tick: an arm may keep it
        if self._compiled:
            t, c = np.empty(6), np.empty(6)
            try:  # the loop's float64 array as it is; anything else converted
                self._currents(tau, self.effort_limit, self.ratio, t, c)
            except TypeError:
                self._currents(np.asarray(tau, float), self.effort_limit, self.ratio, t, c)
        else:
            v = tau.tolist() if isinstance(tau, np.ndarray) else [float(x) for x in tau]
            t, c = [0.0] * 6, [0.0] * 6
            self._currents(v, self.effort_limit.tolist(), self._ratio, t, c)
        self._last_torque = t
        self.arm.write(c)   # every arm takes an array or a list

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.arm.stop()


def joint_currents(tau, limit, ratio, torque, current):
    """``Kinova.write``'s arithmetic: each joint's torque clipped to its effort limit
    into ``torque``, and the current ``ratio * torque`` into ``current``."""
    for k in range(len(tau)):
        x, m = tau[k], limit[k]
        t = m if x > m else -m if x < -m else x
        torque[k] = t
        current[k] = ratio[k] * t


CURRENTS = kernel(joint_currents, signature=lambda t: t.void(*arrays(t, "r1 r1 r1 w1 w1")))


def make_kinova(scene, start_pose_world=None, calibration: dict | None = None, arm_seed: int = 0,
                truth=None, link: str | None = None) -> Kinova:
    """The Gen3 Lite (the simulated arm ``arm_seed``) in ``scene``'s fixture, standing on
    a pedestal by the task frame, its tool at ``start_pose_world`` = (x, y, z, rz), hanging
    straight down, at rest. The scene is rebuilt around this arm (same fixture, params,
    seed: the same hidden placement) when it was built for another robot.

    ``link="kortex://[USER@]IP"``: the real arm (hardware/kinova_kortex.py) instead of the
    simulated one, same adapter; it must stand where MOUNT_FROM_TASK says, and already be
    at the start pose (low-level servoing starts where the arm is): an arm whose joints
    are farther from q0 than the link's ``start_tolerance`` is refused as it connects."""
    from chamfer.scenes import preflight

    from .kinova_plant import ArmTruth, KinovaPlant

    cal = load_calibration() if calibration is None else calibration
    scene = scene.for_robot("kinova_gen3_lite")
    o = scene.task_frame_origin
    mount = np.asarray(o, float) + MOUNT_FROM_TASK
    mount_mujoco(scene.mj_model, mount)
    description = describe_kinova(scene.robot_xml, scene.tool_site, cal, mount,
                                  velocity_limit(scene.mj_model, len(JOINTS)))
    if start_pose_world is None:
        q0 = np.array(IK_GUESS)
    else:
        q0 = inverse_kinematics(description.model, description.tool_frame, pose_target(start_pose_world))
    if link is not None:
        from .kinova_kortex import arm_for_link

        # the real arm must already stand at q0: refused at connect otherwise
        robot = Kinova(arm_for_link(link, start_q=q0), description, cal)
        robot.scene = scene
        return robot
    plant = KinovaPlant(scene, q0, truth or ArmTruth.draw(arm_seed), seed=scene.seed)
    preflight.check_no_interpenetration(plant.mj_model, plant.mj_data, "base", scene.fixture_body)
    robot = Kinova(plant, description, cal)
    robot.scene = scene
    return robot
