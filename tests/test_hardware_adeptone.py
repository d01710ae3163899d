"""AdeptOne: plant parameters, pinocchio model vs MuJoCo, analytic IK."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from chamfer.hardware import ROBOTS, make_adeptone
from chamfer.hardware.adeptone import design_gravity_load, load_identified
from chamfer.hardware.adeptone_plant import ArmTruth
from chamfer.hardware.identification import ADEPTONE
from chamfer.scenes import build_scene, robot_path

ORIGIN = (0.55, 0.25, 0.40)


@pytest.fixture(scope="module")
def scene():
    return build_scene("peg_in_hole", {}, 3, ORIGIN)


@pytest.fixture(scope="module")
def robot(scene):
    return make_adeptone(scene, (0.55, 0.25, 0.43, 0.2))


def _full_M(m, d):
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)  # d.qM is gone in 4.x
    return M


def test_plant_parameters_robot_alone():
    """004 ch. 3 values in the plant MJCF (robot without tool)."""
    m = mujoco.MjModel.from_xml_path(str(robot_path("adeptone")))
    d = mujoco.MjData(m)
    ident = load_identified()
    d.qpos[1] = ident["nominal_q2"]
    mujoco.mj_forward(m, d)
    M = _full_M(m, d)
    assert np.diag(M) == pytest.approx([6.5, 2.1, 18.0, 0.02], abs=2e-3)
    assert d.qfrc_bias == pytest.approx([0, 0, 51.0, 0], abs=0.05)
    # friction on the motors: j1, j2, the bolt (j4) on their joints, the nut on its tendon
    assert m.dof_frictionloss == pytest.approx([8.0, 4.5, 0.0, 0.37])
    assert m.tendon_frictionloss == pytest.approx([12.0])
    assert np.degrees(m.jnt_range[[0, 1, 3], 1]) == pytest.approx([150, 147, 277], abs=0.1)
    assert m.jnt_range[2] == pytest.approx([-0.2, 0.0])
    assert m.opt.timestep == 0.001
    # every body has an explicit inertial (pinocchio ignores geom masses): none is massless
    assert np.all(m.body_mass[1:] > 0)


def test_identified_parameters(robot):
    ident = load_identified()
    assert robot.friction == pytest.approx(ident["friction"])
    assert robot.effort_limit == pytest.approx(ident["effort_limit"])
    assert robot.axes == ("x", "y", "z", "rz") and robot.axis_rows == (0, 1, 2, 5)
    assert robot.dt == 0.001
    assert ROBOTS["adeptone"] is make_adeptone


def test_pinocchio_matches_the_design_not_the_plant(scene, robot):
    """The controller's model is the design (scenes/adeptone.xml) with the moving mass
    that the identified gravity load gives, never the hidden arm: it matches MuJoCo's
    design model so corrected to 1e-9, and differs from the plant it drives."""
    m_plant, pm = robot.mj_model, robot.model
    spec_model = build_scene("peg_in_hole", {}, 3, ORIGIN).mj_model    # the design, as compiled
    quill = mujoco.mj_name2id(spec_model, mujoco.mjtObj.mjOBJ_BODY, "quill")
    ident = load_identified()
    dm = (ident["gravity_load"][2] - design_gravity_load()) / 9.81
    spec_model.body_mass[quill] += dm
    mujoco.mj_setConst(spec_model, mujoco.MjData(spec_model))
    pd = pm.createData()
    rng = np.random.default_rng(0)
    lo, hi = spec_model.jnt_range[:4, 0], spec_model.jnt_range[:4, 1]
    differs = 0.0
    for m in (spec_model, m_plant):
        d = mujoco.MjData(m)
        for _ in range(5):
            # the wrist compliance (passive joints after j1..j4) at rest: the robot block
            # of MuJoCo's dynamics is then the rigid model's
            q, dq = rng.uniform(lo, hi), rng.normal(size=4)
            d.qpos[:] = d.qvel[:] = 0.0
            d.qpos[:4], d.qvel[:4] = q, dq
            mujoco.mj_forward(m, d)
            M = pin.crba(pm, pd, q)
            M = np.triu(M) + np.triu(M, 1).T
            err_M = np.abs(M - _full_M(m, d)[:4, :4]).max()
            err_h = np.abs(pin.nonLinearEffects(pm, pd, q, dq) - d.qfrc_bias[:4]).max()
            d.qvel[:] = 0
            mujoco.mj_forward(m, d)
            err_g = np.abs(pin.computeGeneralizedGravity(pm, pd, q) - d.qfrc_bias[:4]).max()
            if m is spec_model:
                assert max(err_M, err_h, err_g) < 1e-9
            else:
                differs = max(differs, err_M)
            # the tool frame is the tool site (pin's MJCF importer misplaced it: repaired)
            pin.framesForwardKinematics(pm, pd, q)
            sid = robot._tool_site
            assert np.abs(pd.oMf[robot.tool_frame].translation - d.site_xpos[sid]).max() < 1e-12
            assert np.abs(pd.oMf[robot.tool_frame].rotation.ravel() - d.site_xmat[sid]).max() < 1e-12
    assert differs > 1e-3      # the hidden arm's inertias are not the model's


def test_controller_parameters_are_identified_not_the_plants(robot):
    """Friction and actuator faults the adapter and controller use are what
    identification wrote: close to the hidden arm's (identification's stated accuracy)
    and not equal to them."""
    truth = robot.motors.truth
    ident = load_identified()
    assert truth is not None
    assert np.array_equal(truth.friction, ArmTruth.draw(int(ident["arm"])).friction)
    F = ident["motor_friction"]
    assert np.all(np.abs(F - truth.friction) > 1e-6)
    assert F == pytest.approx(truth.friction, rel=0.05)
    ranges = ADEPTONE["char_ranges"]    # offsets within 1 % of the range characterised
    for got, true, R in zip(robot.actuators.actuators, truth.faults, ranges):
        assert got != true
        assert got.dead_band == pytest.approx(true.dead_band, abs=0.2)
        assert got.scale == pytest.approx(true.scale, rel=0.05)
        assert got.saturation == pytest.approx(true.saturation, rel=0.02)
        assert got.offset == pytest.approx(true.offset, abs=0.01 * R)


def test_ik_round_trip(robot):
    kin = robot.kinematics
    assert (kin.a1, kin.a2) == pytest.approx((0.425, 0.375))
    rng = np.random.default_rng(1)
    for _ in range(50):
        pose = np.array([*rng.uniform([0.3, -0.3], [0.7, 0.5]), rng.uniform(0.33, 0.5),
                         rng.uniform(-2.5, 2.5)])
        q = kin.inverse(pose)
        assert q[1] >= 0.0  # the fixed elbow choice
        got = kin.forward(q)
        assert got[:3] == pytest.approx(pose[:3], abs=1e-12)
        assert np.remainder(got[3] - pose[3] + np.pi, 2 * np.pi) - np.pi == pytest.approx(0, abs=1e-12)
    with pytest.raises(ValueError, match=r"^the tool at \(900\.0, 0\.0, 400\.0\) mm, rz 0\.0 deg "
                       r"\(world\) is out of the arm's reach$"):
        kin.inverse((0.9, 0.0, 0.4, 0.0))   # beyond the 0.8 m reach
    # above the stroke: the joint, where it would have to be and its range, in its units
    with pytest.raises(ValueError, match=r"needs j3 at \d+\.\d mm, outside its range -?\d+\.\d \.\. -?\d+\.\d mm$"):
        kin.inverse((0.5, 0.2, 0.9, 0.0))


def test_start_pose_in_mujoco_and_pinocchio(scene):
    pose = (0.56, 0.24, 0.43, 0.5)
    robot = make_adeptone(scene, pose)
    d = robot.mj_data
    assert robot.time == 0.0 and np.all(d.qvel == 0)
    tool = d.site_xpos[robot._tool_site]
    assert tool == pytest.approx(pose[:3], abs=1e-12)
    R = d.site_xmat[robot._tool_site].reshape(3, 3)
    assert np.arctan2(R[1, 0], R[0, 0]) == pytest.approx(pose[3], abs=1e-12)
    pd = robot.model.createData()
    # read() is the adapter's q = T psi from the motor encoders: its screw lead is the
    # identified one (7 digits), not the plant's, so z agrees to ~2e-8 m, not 1e-12
    pin.framesForwardKinematics(robot.model, pd, robot.read().q)
    assert pd.oMf[robot.tool_frame].translation == pytest.approx(pose[:3], abs=1e-7)


def test_frictionloss_holds_small_torque(scene):
    """Coulomb friction in the plant: a J1 torque below 8 N m does not move the arm,
    one above it does."""
    for tau1, moves in ((6.0, False), (12.0, True)):
        robot = make_adeptone(scene, (0.55, 0.25, 0.45, 0.0))
        q0 = robot.read().q.copy()
        g = np.array([0.0, 0.0, robot.mj_data.qfrc_bias[2], 0.0])
        for _ in range(200):
            robot.read()
            robot.write(g + [tau1, 0, 0, 0])
        moved = abs(robot.read().q[0] - q0[0])
        assert (moved > 1e-3) == moves, moved
