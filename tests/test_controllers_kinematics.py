"""Task-frame kinematics: a turned, shifted task frame sees the tool where it should."""

import math

import numpy as np
import pinocchio as pin
import pytest

from chamfer.controllers import Kinematics, TaskFrame


@pytest.fixture
def arm():
    model = pin.buildSampleModelManipulator()
    q = pin.neutral(model) + 0.3
    return model, model.nframes - 1, q, np.linspace(0.1, 0.6, model.nv)


def test_turned_task_frame_rotates_pose_velocity_and_jacobian(arm):
    model, fid, q, dq = arm
    world = Kinematics(model, fid, (0, 1, 2, 5))
    world.update(q, dq)
    origin = np.array([0.1, -0.2, 0.05])
    turned = Kinematics(model, fid, (0, 1, 2, 5), TaskFrame(origin, math.pi / 2))
    turned.update(q, dq)
    p = world.pose[:3] - origin
    # task x is world y, task y is world -x
    assert turned.pose[:3] == pytest.approx([p[1], -p[0], p[2]])
    assert turned.pose[3] == pytest.approx(world.pose[3] - math.pi / 2)
    assert turned.velocity[:2] == pytest.approx([world.velocity[1], -world.velocity[0]])
    assert turned.J[0] == pytest.approx(world.J[1])


def test_velocity_is_the_derivative_of_the_pose(arm):
    model, fid, q, dq = arm
    k = Kinematics(model, fid, (0, 1, 2, 5), TaskFrame((0.3, 0.1, 0.0)))
    h = 1e-6
    k.update(q, dq)
    p0, v = k.pose.copy(), k.velocity.copy()
    k.update(pin.integrate(model, q, dq * h), dq)
    # linear axes only: on a 6-axis arm the yaw angle is not the integral of ω_z
    assert ((k.pose - p0) / h)[:3] == pytest.approx(v[:3], rel=1e-4, abs=1e-6)


def test_task_frame_to_world_turns_and_shifts_every_axis():
    frame = TaskFrame(origin=(0.5, -0.2, 0.1), yaw=math.pi / 2)
    w = frame.to_world(np.array([0.01, 0.02, 0.03, 0.1]), ("x", "y", "z", "rz"))
    # x along world y, y along world -x
    np.testing.assert_allclose(w, [0.5 - 0.02, -0.2 + 0.01, 0.13, 0.1 + math.pi / 2], atol=1e-15)


def test_shared_terms_of_another_frame_or_model_are_refused(arm):
    """Terms shared with the robot are its tool frame's on its model: another frame's
    Jacobian, or another model's, would be read as this one's."""
    from chamfer.model_terms import ModelTerms

    model, fid, q, dq = arm
    rows = (0, 1, 2, 5)
    assert Kinematics(model, fid, rows, terms=ModelTerms(model, fid)).terms.fid == fid
    for terms in (ModelTerms(model, fid - 1), ModelTerms(model.copy(), fid)):
        with pytest.raises(ValueError, match="shared terms of another model or frame"):
            Kinematics(model, fid, rows, terms=terms)


def test_the_chain_kernels_rz_ties_a_half_turn_to_the_even_turn():
    """``task_step`` (a chain's task rows) keeps rz nearest the last pose as
    ``Kinematics.update``'s ``round`` does: at exactly half a turn, the even turn."""
    from chamfer.controllers.kinematics import task_step

    frame = [[0.0] * 10 + [1.0, 0.0]]  # one rz row, the frame unturned
    eye = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    for k in range(-3, 3):
        pose = [(2 * k + 1) * math.pi]  # (pose - 0) / 2 pi = k + 1/2 exactly
        task_step([[0.0]] * 6, eye, [0.0, 0.0, 0.0], [0.0], frame, [[0.0]], pose, [0.0])
        assert pose[0] == 2 * math.pi * round(k + 0.5)
