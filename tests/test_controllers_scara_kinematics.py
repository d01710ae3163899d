"""The SCARA's closed-form kinematics against pinocchio's, and its gravity load at any pose."""

import math

import numpy as np
import pinocchio as pin
import pytest

from chamfer.controllers import Behaviour, Kinematics, TaskFrame
from chamfer.controllers.base import vertical_axes
from chamfer.controllers.nac import NAC
from chamfer.controllers.scara_kinematics import ScaraTaskKinematics, is_scara, nearest_integer, task_kinematics
from chamfer.hardware import describe_adeptone
from chamfer.scenes import build_scene

ORIGIN = (0.55, 0.25, 0.40)
ROWS = (0, 1, 2, 5)


@pytest.fixture(scope="module")
def adeptone():
    d = describe_adeptone(build_scene("peg_in_hole", {}, 3, ORIGIN))
    return d.model, d.tool_frame


def _states(n, seed=0):
    rng = np.random.default_rng(seed)
    for k in range(n):
        q = rng.uniform(-3.0, 3.0, 4)
        q[2] *= 0.05  # the stroke: centimetres
        dq = np.zeros(4) if k % 7 == 0 else rng.normal(size=4)
        yield q, dq, rng.normal(size=4).tolist()


def test_the_closed_form_gives_pinocchio_s_pose_and_jacobian_to_the_bit(adeptone):
    model, fid = adeptone
    frame = TaskFrame(ORIGIN)
    ref, closed = Kinematics(model, fid, ROWS, frame), task_kinematics(model, fid, ROWS, frame)
    assert isinstance(closed, ScaraTaskKinematics)
    for q, dq, v in _states(3000):
        ref.update(q, dq)
        closed.update(q, dq)
        assert closed.pose_values == ref.pose.tolist()
        assert closed.J_values == ref.J.tolist()
        # the products repeat this machine's OpenBLAS order; another CPU's kernel may sum
        # in another (the last bit or two)
        for a, b in ((closed.velocity_values, ref.velocity.tolist()), (closed.J_dot(v), ref.J_dot(v)),
                     (closed.JT_dot(v), ref.JT_dot(v))):
            assert a == pytest.approx(b, rel=1e-15, abs=1e-15)
    # the arrays, when read, are the lists; J6 and the placement are pinocchio's own
    assert closed.pose.tolist() == closed.pose_values and closed.J.tolist() == closed.J_values
    assert np.abs(closed.J6 - ref.J6).max() < 1e-12
    assert np.abs(closed.placement.rotation - ref.rotation).max() < 1e-12
    assert np.abs(closed.placement.translation - ref.terms.translation).max() < 1e-12
    assert np.array_equal(closed.rotation, closed.placement.rotation)


def test_the_closed_form_within_1e_12_of_pinocchio_through_many_turns(adeptone):
    """rz stays continuous the same way (the turn nearest the last pose), however far
    the wrist has turned."""
    model, fid = adeptone
    ref, closed = Kinematics(model, fid, ROWS), ScaraTaskKinematics(model, fid, ROWS)
    q = np.array([0.3, 1.2, 0.02, 0.0])
    for q4 in np.linspace(0.0, 6 * math.pi, 400):
        q[3] = q4
        ref.update(q, np.ones(4))
        closed.update(q, np.ones(4))
        assert closed.pose == pytest.approx(ref.pose, abs=1e-12)
    assert closed.pose[3] == pytest.approx(1.5 + 6 * math.pi, abs=1e-9)


def test_other_arms_and_turned_task_frames_stay_on_pinocchio(adeptone):
    model, fid = adeptone
    assert is_scara(model, fid, ROWS)
    assert not is_scara(model, fid, (0, 1, 2))                             # other task axes
    assert not is_scara(model, fid, ROWS, TaskFrame(ORIGIN, 0.3))          # a turned task frame
    arm = pin.buildSampleModelManipulator()
    assert type(task_kinematics(arm, arm.nframes - 1, ROWS)) is Kinematics  # a 6-DOF arm


@pytest.mark.parametrize("joint", [1, 2, 3, 4])
def test_a_scara_with_any_joint_placement_turned_is_no_closed_form_case(adeptone, joint):
    """Every joint's placement unrotated, the first joint's too: a base tilted or a
    joint axis off z (a turned placement) takes pinocchio's general kinematics."""
    model, fid = adeptone
    tilted = pin.Model(model)
    m = tilted.jointPlacements[joint]
    tilted.jointPlacements[joint] = pin.SE3(pin.utils.rotate("x", 0.1) @ m.rotation, m.translation)
    assert is_scara(model, fid, ROWS) and not is_scara(tilted, fid, ROWS)
    assert type(task_kinematics(tilted, fid, ROWS)) is Kinematics


def test_a_scara_s_gravity_load_is_the_same_at_every_pose(adeptone):
    model, fid = adeptone
    assert vertical_axes(model)
    assert not vertical_axes(pin.buildSampleModelManipulator())
    law = NAC(model, Kinematics(model, fid, ROWS), 1e-3, np.zeros(4), np.full(4, 100.0))
    data = model.createData()
    for q, _, _ in _states(500, seed=1):
        g = pin.computeGeneralizedGravity(model, data, q)
        assert law.gravity(q).tolist() == g.tolist() == law.gravity_values(q)
    assert g[2] > 0.0 and g[[0, 1, 3]].tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("springs", ["model", "robot"])
@pytest.mark.parametrize("torque_rate", [None, 50.0])
def test_nac_s_scara_kernel_is_its_general_form_to_rounding(adeptone, springs, torque_rate):
    """NAC's kernel over the SCARA's four joints (``nac_step``) gives the general form's
    torques, model state and model pose to rounding (its H⁻¹ in closed form, not
    pinocchio's, and math.tanh, not numpy's): leads within and beyond exact_model_lead and
    max_model_lead, position and force axes, the state's gains handed over or read from
    the arrays."""
    model, fid = adeptone
    _nac_kernel_against_its_general_form(model, fid, ROWS, TaskFrame(ORIGIN), 600, 7,
                                         springs=springs, torque_rate=torque_rate)


def _nac_kernel_against_its_general_form(model, fid, rows, frame, ticks, seed, **params):
    """``nac_step`` and NAC's general form on the same random states, leads and behaviours."""
    from chamfer.controllers import Behaviour

    laws = []
    for scara in (True, False):
        kin = task_kinematics(model, fid, rows, frame)
        law = NAC(model, kin, 1e-3, np.array([5.4, 4.4, 13.6, 0.36]), np.array([30.0, 20.0, 80.0, 4.0]),
                  **params)
        assert law._scara
        law._scara = scara
        laws.append((law, kin))
    rng = np.random.default_rng(seed)
    q0 = np.array([0.3, 1.2, 0.02, 0.4])
    for law, kin in laws:
        kin.update(q0, np.zeros(4))
        law.reset(q0, np.zeros(4))
    for k in range(ticks):
        q = q0 + rng.normal(scale=0.05, size=4) * np.array([1.0, 1.0, 0.1, 1.0])
        dq = rng.normal(scale=0.3, size=4)
        lead = rng.normal(scale=[1e-3, 3e-3, 1e-2, 6e-2][k % 4], size=4)
        mask = rng.random(4) < 0.3
        att = kin.pose_values if k else q0.tolist()
        b = Behaviour(np.add(att, rng.normal(scale=0.01, size=4)), rng.normal(scale=0.02, size=4),
                      rng.uniform(100, 3000, 4), rng.uniform(10, 300, 4), rng.normal(scale=10, size=4), mask)
        if k % 2:
            b.gains = list(zip(b.stiffness.tolist(), b.damping.tolist(), b.force.tolist(), b.force_axis.tolist()))
        wrench, dq_model = rng.normal(scale=5.0, size=4), dq + rng.normal(scale=0.1, size=4)
        out = []
        for law, kin in laws:
            kin.update(q, dq)
            law.q_model[:] = q + lead
            law.dq_model[:] = dq_model
            tau = law.compute(q, dq, wrench, b)
            out.append(np.concatenate([tau, law.q_model, law.dq_model, law.model_pose]))
        assert out[0] == pytest.approx(out[1], rel=1e-12, abs=1e-12)


def test_the_closed_form_holds_sideways_link_offsets():
    """A SCARA whose joints and tool sit off their links' x axes (the AdeptOne's do not):
    the closed form's every placement term is pinocchio's."""
    from chamfer.controllers.plants import scara

    model, fid, rows = scara()
    for j, dy in zip(range(1, 5), (0.03, -0.02, 0.015, 0.01)):
        model.jointPlacements[j].translation[1] += dy
    model.frames[fid].placement.translation[1] += 0.02
    assert is_scara(model, fid, rows)
    ref, closed = Kinematics(model, fid, rows), ScaraTaskKinematics(model, fid, rows)
    for q, dq, v in _states(200, seed=3):
        ref.update(q, dq)
        closed.update(q, dq)
        assert closed.pose == pytest.approx(ref.pose, abs=1e-12)
        assert closed.J == pytest.approx(ref.J, abs=1e-12)
        # the products too, whose wrist column is no longer zero in x and y
        for a, b in ((closed.velocity_values, ref.velocity.tolist()), (closed.J_dot(v), ref.J_dot(v)),
                     (closed.JT_dot(v), ref.JT_dot(v))):
            assert a == pytest.approx(b, abs=1e-12)


def test_nac_s_model_far_ahead_is_evaluated_by_the_closed_form_as_by_pinocchio(adeptone):
    """A robot held still while the springs pull NAC's model past exact_model_lead: the
    model's own kinematics (``follow`` then ``update``) give the same model pose with the
    closed form as with pinocchio's."""
    model, fid = adeptone
    frame = TaskFrame(ORIGIN)
    poses = []
    for kin in (Kinematics(model, fid, ROWS, frame), task_kinematics(model, fid, ROWS, frame)):
        law = NAC(model, kin, 1e-3, np.zeros(4), np.full(4, 1e6))
        q, dq = np.array([0.3, 1.2, 0.02, 0.4]), np.zeros(4)
        kin.update(q, dq)
        law.reset(q, dq)
        b = Behaviour.hold(kin.pose + [0.05, -0.04, 0.01, 0.3], np.full(4, 2000.0), [300, 300, 300, 2])
        for _ in range(60):
            law.compute(q, dq, np.zeros(4), b)
        assert np.abs(law.q_model - q).max() > law.exact_model_lead
        poses.append(law.model_pose)
    assert poses[1] == pytest.approx(poses[0], abs=1e-12)


def test_nac_s_scara_kernel_holds_sideways_offsets_and_centres_of_mass():
    """NAC's kernel against its general form on a SCARA whose joints, tool and bodies'
    centres of mass sit off their links' x axes (zeros on the AdeptOne): every term of
    ``scara_accel``'s H and ``nac_step``'s wrist column is read."""
    from chamfer.controllers.plants import scara

    model, fid, rows = scara()
    for j, dy in zip(range(1, 5), (0.03, -0.02, 0.015, 0.01)):
        model.jointPlacements[j].translation[1] += dy
    model.frames[fid].placement.translation[:2] += [0.03, 0.02]
    for j, c in zip(range(1, 5), ((0.05, 0.02), (0.04, -0.03), (0.01, 0.02), (0.02, -0.01))):
        I = model.inertias[j]
        model.inertias[j] = pin.Inertia(I.mass, np.array([*c, 0.0]), I.inertia)
    _nac_kernel_against_its_general_form(model, fid, rows, None, 120, 11)


def test_rz_half_a_turn_from_the_last_pose_takes_the_even_turn_as_pinocchio_s_form(adeptone):
    """At exactly half a turn from the last pose both turns are nearest: ``Kinematics``
    takes Python's ``round`` (halves to even), and the closed form's ``nearest_integer``
    must tie the same way, or the robot's rz and NAC's model's read a turn apart."""
    halves = [k + 0.5 for k in range(-4, 4)]
    assert [nearest_integer(x) for x in halves] == [float(round(x)) for x in halves]
    assert [nearest_integer(x) for x in (-2.51, -0.49, 0.0, 0.49, 2.51)] == [-3.0, 0.0, 0.0, 0.0, 3.0]
    model, fid = adeptone
    ref, closed = Kinematics(model, fid, ROWS), task_kinematics(model, fid, ROWS)
    q = np.zeros(4)                    # the tool unturned: rz = atan2(0, 1) = 0 exactly
    for k in range(-3, 3):
        last = (2 * k + 1) * math.pi   # (last - 0) / 2 pi = k + 1/2 exactly
        ref.pose[3], closed.pose_values = last, [0.0, 0.0, 0.0, last]
        ref.update(q, q)
        closed.update(q, q)
        assert ref.pose[3] == closed.pose[3] == 2 * math.pi * round(k + 0.5)
