"""MuJoCo backend: the F/T sign convention (environment wrench on the tool, at the tool
point, world axes, tool weight removed; pressing down gives fz > 0)."""

from dataclasses import replace

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from chamfer.hardware import AdeptOne, MujocoRobot, make_adeptone
from chamfer.hardware.adeptone import load_identified
from chamfer.hardware.adeptone_plant import ArmTruth
from chamfer.scenes import build_scene

ORIGIN = (0.55, 0.25, 0.40)


@pytest.fixture(scope="module")
def scene():
    return build_scene("peg_in_hole", {}, 5, ORIGIN)


def _run(robot, seconds, force_world=(0, 0, 0), z_push=None, q_ref=None, average=1):
    """Joint PD to q_ref + gravity. With ``z_push`` the J3 spring is replaced by a
    constant extra downward force of that size (its damper stays). With ``force_world`` j1, j2 apply J^T (f - D v)
    at the tool instead of their PD (Cartesian damping keeps the path along f).

    Returns the last state with its wrench averaged over the last ``average`` ticks: a
    stiff contact against a side wall chatters at 1 kHz (1 or 2 contact points on
    alternate steps), the mean is the contact force."""
    model, data = robot.model, robot.model.createData()
    q_ref = robot.read().q.copy() if q_ref is None else q_ref
    kp, kd = np.array([3000.0, 3000.0, 20000.0, 20.0]), np.array([300.0, 150.0, 1500.0, 1.0])
    if z_push is not None:
        kp[2], kd[2] = 0.0, 300.0  # J3 pushes with a force, damped (the wrist is compliant)
    pushing = any(force_world)
    if pushing:
        kp[:2] = kd[:2] = 0.0
    f6 = np.zeros(6)
    f6[:3] = force_world
    damping = np.diag([300.0, 300.0, 0, 0, 0, 0])
    n = int(round(seconds / robot.dt))
    wrenches = []
    for k in range(n):
        s = robot.read()
        if k >= n - average:
            wrenches.append(s.wrench)
        tau = pin.computeGeneralizedGravity(model, data, s.q) + kp * (q_ref - s.q) - kd * s.dq
        if pushing:
            pin.computeJointJacobians(model, data, s.q)
            J = pin.getFrameJacobian(model, data, robot.tool_frame, pin.LOCAL_WORLD_ALIGNED)
            tau += J.T @ (f6 - damping @ (J @ s.dq))
        if z_push is not None:
            tau[2] -= z_push
        robot.write(tau)
    s = robot.read()
    s.wrench = np.mean(wrenches, axis=0)
    return s


def _frictionless(nut_only=False):
    """The arm the identified file names, with no friction (on the nut only, or anywhere)."""
    arm = ArmTruth.draw(int(load_identified()["arm"]))
    friction = arm.friction * [1, 1, 0, 1] if nut_only else np.zeros(4)
    return replace(arm, friction=friction)


def _contact_wrench(robot):
    """Ground truth: MuJoCo's contact forces on the sensed tool, summed at the tool point.

    Runs mj_forward first so contacts, constraint forces and the sensor are of one state;
    returns (ground truth, backend's conversion of the now-fresh sensor)."""
    m, d = robot.mj_model, robot.mj_data
    mujoco.mj_forward(m, d)
    tool_bodies = {robot._sensor_body} | {b for b in range(m.nbody)
                                           if m.body_parentid[b] == robot._sensor_body}
    p_tool = d.site_xpos[robot._tool_site]
    total = np.zeros(6)
    f = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        on2 = m.geom_bodyid[c.geom[1]] in tool_bodies
        on1 = m.geom_bodyid[c.geom[0]] in tool_bodies
        if on1 == on2:
            continue
        mujoco.mj_contactForce(m, d, i, f)  # contact frame, force of geom1 on geom2
        fw = c.frame.reshape(3, 3).T @ f[:3] * (1.0 if on2 else -1.0)
        total[:3] += fw
        total[3:] += np.cross(c.pos - p_tool, fw)
    return total, robot._environment_wrench()


def test_interface(scene):
    robot = make_adeptone(scene, (0.5, 0.2, 0.45, 0.0))
    # the adapter over the in-process motor-space plant, itself a MujocoRobot
    assert isinstance(robot, AdeptOne) and isinstance(robot.motors, MujocoRobot)
    assert robot.motors.motor_space
    s = robot.read()
    assert s.t == 0.0 and s.q.shape == (4,) and s.wrench.shape == (6,)
    assert np.abs(s.wrench).max() < 1e-9  # held still at t = 0: nothing but the weight
    robot.write(np.zeros(4))
    assert robot.time == pytest.approx(0.001)
    s.q[:] = 99  # returned arrays are the caller's
    assert robot.read().q[0] != 99
    robot.close()
    robot.close()  # idempotent


@pytest.mark.parametrize("pose", [(0.55, 0.25, 0.45, 0.0), (0.40, -0.30, 0.48, 1.5),
                                  (0.20, 0.55, 0.35, -2.0), (0.70, 0.10, 0.42, 3.0)])
def test_free_hanging_reads_zero(scene, pose):
    robot = make_adeptone(scene, pose)
    s = _run(robot, 0.3)
    # the hidden arm's load differs from the model's, so the PD settles it a little: what
    # remains is the tool's inertial force (5e-5 N), not the weight (3.7 N)
    assert np.abs(s.wrench).max() < 1e-3
    # the raw sensor does see the tool's weight (so the compensation is doing the work),
    # and the tare found it
    assert np.abs(robot._ft[:3]).max() == pytest.approx(robot.sensed_weight, rel=1e-4)
    assert robot.tool_weight == pytest.approx(robot.sensed_weight, rel=1e-9)


def test_free_motion_reads_small(scene):
    """Moving in free space the reading is only the tool's inertial force (m a)."""
    robot = make_adeptone(scene, (0.55, 0.25, 0.45, 0.0))
    q_ref = robot.kinematics.inverse((0.50, 0.30, 0.47, 0.5))
    peak = 0.0
    for _ in range(5):
        s = _run(robot, 0.05, q_ref=q_ref)
        peak = max(peak, np.abs(s.wrench[:3]).max())
    assert peak < 5.0


@pytest.mark.parametrize("push", [5.0, 10.0, 40.0])
def test_pressing_on_plate_gives_positive_fz(push):
    """Frictionless J3 so the contact force is exactly the commanded push."""
    scene = build_scene("peg_in_hole", {}, 5, ORIGIN)
    c = scene.truth["hole_centre"]
    robot = make_adeptone(scene, (c[0] + 0.012, c[1] - 0.006, c[2] + 0.005, 0.7),
                          truth=_frictionless(nut_only=True))
    s = _run(robot, 1.5, z_push=push, average=300)
    # the wrist compliance rings a little on landing: its mean is the push, as the nut's
    # identified characterisation produces it (identification's accuracy: 0.2 N offset)
    assert s.wrench[2] == pytest.approx(push, rel=0.01, abs=0.3)
    # lateral: only what contact friction holds against the j1/j2 PD (soft contacts creep
    # a little on impact), bounded by friction
    assert np.abs(s.wrench[:2]).max() < 0.3 * push
    # (No instant-by-instant comparison with MuJoCo's contact forces here: the sensor
    # sits above the wrist compliance, so at any one tick it differs from the contact
    # by the inertial force of the peg chattering on the plate; the tests below do it
    # where the peg is quiet.)


def test_pressing_with_joint_friction(scene):
    """With the plant's 12 N J3 friction the force at rest is within the friction band."""
    c = scene.truth["hole_centre"]
    robot = make_adeptone(scene, (c[0] - 0.012, c[1], c[2] + 0.005, 0.0))
    s = _run(robot, 0.6, z_push=30.0, average=50)
    assert 30.0 - 12.0 - 0.1 <= s.wrench[2] <= 30.0 + 12.0 + 0.1
    truth, now = _contact_wrench(robot)
    assert now == pytest.approx(truth, abs=1e-3)


@pytest.mark.parametrize("force", [(15.0, 0.0, 0.0), (0.0, -15.0, 0.0)])
def test_lateral_push_against_hole_wall(force):
    """Peg 5 mm into the hole, pushed sideways against the wall: the wall pushes back."""
    scene = build_scene("peg_in_hole", {}, 5, ORIGIN)
    c = scene.truth["hole_centre"]
    # no friction anywhere, so J^T f reaches the tool whole
    robot = make_adeptone(scene, (c[0], c[1], c[2] - 0.005, 0.0), truth=_frictionless())
    s = _run(robot, 0.8, force_world=force, average=100)
    expect = -np.array(force)
    assert s.wrench[:3] == pytest.approx(expect, abs=0.5)
    tip = robot.mj_data.site_xpos[robot._tool_site]
    assert np.hypot(*(tip - c)[:2]) == pytest.approx(scene.truth["radial_clearance"], abs=2e-4)
    assert (tip - c)[:2] @ np.array(force[:2]) > 0.003 * 15.0  # moved towards the push
    # wall contact lies between the tip and the plate top (0..5 mm above the tool point):
    # moment about the tool point ~ h x f, |m_xy| <= 5 mm * 15 N, perpendicular to f
    m = s.wrench[3:]
    assert np.linalg.norm(m[:2]) <= 0.0055 * 15.0
    # (the tool point is the undeflected one, as the sensor setup knows it: the wrist
    # compliance's sag under the push leaves a few mN m along f)
    assert abs(m[:2] @ np.array(force[:2])) < 0.04
    h = np.array([0.0, 0.0, 0.005])
    assert m @ np.cross(h, expect) >= 0.0  # same sense as a force applied above the tip
    truth, now = _contact_wrench(robot)  # one (chattering) instant: inertia of the peg
    assert now == pytest.approx(truth, abs=0.5)
