"""Pinocchio plants for proving the laws: arms built in code and a rigid-body simulator.

Used by the tests and bench/controllers.py (no MuJoCo): a one-axis prismatic robot, a
planar two-link arm, a four-axis SCARA shaped like the AdeptOne, and pinocchio's 6-DOF
sample manipulator. ``Plant`` integrates the forward dynamics (ABA) with optional joint
Coulomb friction and an environment given as a task-space wrench function (a stiff wall).
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import pinocchio as pin

from .kinematics import Kinematics


def _tool(model: pin.Model, joint: int, placement: pin.SE3, name: str = "tool") -> int:
    # addFrame returns the existing frame for a name already taken: names must differ
    return model.addFrame(pin.Frame(name, joint, 0, placement, pin.FrameType.OP_FRAME))


def one_axis(mass: float = 18.0) -> tuple[pin.Model, int, tuple[int, ...]]:
    """One vertical prismatic joint carrying ``mass``; no gravity. Task axis: z."""
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelPZ(), pin.SE3.Identity(), "z")
    model.appendBodyToJoint(j, pin.Inertia(mass, np.zeros(3), np.eye(3) * 1e-3), pin.SE3.Identity())
    fid = _tool(model, j, pin.SE3.Identity())
    model.gravity.linear[:] = 0.0
    return model, fid, (2,)


def two_link(l1: float = 0.425, l2: float = 0.375, m1: float = 8.0, m2: float = 4.0):
    """Planar two-link arm in the horizontal plane (revolute about z), masses at link
    centres; task axes x, y. Roughly the AdeptOne's arm."""
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    model.appendBodyToJoint(j1, pin.Inertia.FromCylinder(m1, 0.04, l1).se3Action(
        pin.SE3(pin.utils.rotate("y", np.pi / 2), np.array([l1 / 2, 0, 0]))), pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([l1, 0, 0])), "j2")
    model.appendBodyToJoint(j2, pin.Inertia.FromCylinder(m2, 0.03, l2).se3Action(
        pin.SE3(pin.utils.rotate("y", np.pi / 2), np.array([l2 / 2, 0, 0]))), pin.SE3.Identity())
    fid = _tool(model, j2, pin.SE3(np.eye(3), np.array([l2, 0, 0])))
    return model, fid, (0, 1)


def scara() -> tuple[pin.Model, int, tuple[int, ...]]:
    """AdeptOne-like SCARA: j1, j2 revolute (z), j3 prismatic z carrying the quill (its
    18 kg apparent mass), j4 flange yaw. Task axes x, y, z, rz. Gravity on."""
    model, fid, _ = two_link(m1=14.0, m2=6.0)
    j2 = model.frames[fid].parentJoint
    j3 = model.addJoint(j2, pin.JointModelPZ(), pin.SE3(np.eye(3), np.array([0.375, 0, 0])), "j3")
    model.appendBodyToJoint(j3, pin.Inertia(18.0, np.zeros(3), np.diag([0.05, 0.05, 0.01])),
                            pin.SE3.Identity())
    j4 = model.addJoint(j3, pin.JointModelRZ(), pin.SE3.Identity(), "j4")
    model.appendBodyToJoint(j4, pin.Inertia(0.5, np.zeros(3), np.diag([0.02, 0.02, 0.02])),
                            pin.SE3.Identity())
    fid = _tool(model, j4, pin.SE3(np.eye(3), np.array([0, 0, -0.1])), "flange_tool")
    return model, fid, (0, 1, 2, 5)


def six_dof() -> tuple[pin.Model, int, tuple[int, ...]]:
    """pinocchio's sample 6-DOF manipulator; task axes x, y, z, rz (redundant by two)."""
    model = pin.buildSampleModelManipulator()
    return model, model.nframes - 1, (0, 1, 2, 5)


class Plant:
    """Rigid-body simulation of a pinocchio model, semi-implicit Euler with substeps.

    ``friction``: joint Coulomb friction (N·m, N), |τ_f| ≤ F: sliding joints feel F
    against their motion, a joint at rest sticks while its load is below F. ``environment(pose, velocity) -> wrench``: the
    environment's force on the tool in task axes (e.g. a spring wall). ``read_wrench``
    returns it as sensed at the last substep.
    """

    def __init__(self, model: pin.Model, fid: int, rows: tuple[int, ...], q0, *,
                 dt: float = 1e-3, substeps: int = 4, friction=None,
                 environment: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                 frame=None):
        self.model, self.data = model, model.createData()
        self.kin = Kinematics(model, fid, rows, frame)
        self.q = np.array(q0, float)
        self.dq = np.zeros(model.nv)
        self.h = dt / substeps
        self.substeps = substeps
        self.friction = np.zeros(model.nv) if friction is None else np.asarray(friction, float)
        self._has_friction = bool(np.any(self.friction))
        self.environment = environment
        self.wrench = np.zeros(len(rows))

    def step(self, tau: np.ndarray) -> None:
        for _ in range(self.substeps):
            tau_ext = np.zeros(self.model.nv)
            if self.environment is not None:
                self.kin.update(self.q, self.dq)
                self.wrench = np.asarray(self.environment(self.kin.pose, self.kin.velocity), float)
                tau_ext = self.kin.J.T @ self.wrench
            ddq = pin.aba(self.model, self.data, self.q, self.dq, tau + tau_ext)
            if self._has_friction:
                # Coulomb friction in the time-stepping form: the joint torque that would
                # stop the joint within this substep, saturated at ±F. A sliding joint feels
                # F against its motion; a joint at rest whose load is below F sticks (002
                # Fig. 3.1: the error persists while K·e ≤ F). A viscous band instead lets a
                # held joint creep home (τ = c/K, 12 s for the one-axis test's 12 N).
                stop = -(pin.crba(self.model, self.data, self.q) @ (self.dq / self.h + ddq))
                tau_f = np.minimum(np.maximum(stop, -self.friction), self.friction)
                ddq = pin.aba(self.model, self.data, self.q, self.dq, tau + tau_ext + tau_f)
            self.dq = self.dq + ddq * self.h
            self.q = pin.integrate(self.model, self.q, self.dq * self.h)


def wall(axis: int, position: float, stiffness: float = 1e4, damping: float = 0.0,
         sign: float = 1.0) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    """A one-sided spring wall normal to task axis ``axis``: the tool penetrates when
    sign·(x − position) > 0, and the wall pushes back along −sign."""
    def env(pose, vel):
        w = np.zeros(len(pose))
        pen = sign * (pose[axis] - position)
        if pen > 0:
            w[axis] = -sign * max(stiffness * pen + damping * sign * vel[axis], 0.0)
        return w
    return env
