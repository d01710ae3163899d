"""Kinova Gen3 Lite model: the MJCF against robots.md, pinocchio vs MuJoCo."""

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from chamfer.hardware.kinova import EE_BODY, JOINTS, TOOL_FRAME, XML_PATH, kinova_model, load_calibration
from chamfer.scenes.base import add_peg, contact_class, load_robot_spec

EE_AT_ZERO = (0.057, -0.010, 0.873)  # robots.md check, base frame (= world)
LINKS = ("shoulder", "arm", "forearm", "lower_wrist", "upper_wrist")
LIMITS = (2.68, 2.61, 2.61, 2.6, 2.53, 2.6)
EFFORTS = (10, 14, 10, 7, 7, 7)


@pytest.fixture(scope="module")
def mj():
    m = mujoco.MjModel.from_xml_path(str(XML_PATH))
    return m, mujoco.MjData(m)


@pytest.fixture(scope="module")
def pinm():
    return kinova_model(XML_PATH)


def _body(m, name):
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)


def _full_M(m, d):
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)  # d.qM is gone in 4.x
    return M


def test_end_effector_at_zero(mj, pinm):
    m, d = mj
    d.qpos[:] = 0
    mujoco.mj_kinematics(m, d)
    assert d.xpos[_body(m, EE_BODY)] == pytest.approx(EE_AT_ZERO, abs=1e-3)
    model, _ = pinm
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(6))
    ee = data.oMf[model.getFrameId(EE_BODY)]
    assert ee.translation == pytest.approx(EE_AT_ZERO, abs=1e-3)
    # both from the same file: they agree far below the check's tolerance
    assert ee.translation == pytest.approx(d.xpos[_body(m, EE_BODY)], abs=1e-12)


def test_mass(mj, pinm):
    """robots.md's 3.84 kg is the moving links shoulder .. upper_wrist: without the fixed
    base (1.146 kg) and without the gripper (0.1395 kg)."""
    m, _ = mj
    links = sum(m.body_mass[_body(m, b)] for b in ("shoulder", "arm", "forearm",
                                                    "lower_wrist", "upper_wrist"))
    assert links == pytest.approx(3.84, abs=0.01)
    assert m.body_mass[_body(m, "base")] == pytest.approx(1.14608471)
    assert m.body_mass[_body(m, EE_BODY)] == 0.0  # no inertial of its own (published)
    assert m.body_mass[_body(m, "tool_mount")] == pytest.approx(0.1395)  # the gripper base
    total = m.body_mass.sum()
    assert total == pytest.approx(3.84288974 + 1.14608471 + 0.1395, abs=1e-6)
    model, _ = pinm
    assert sum(model.inertias[i].mass for i in range(model.njoints)) == pytest.approx(total)
    assert np.all(m.body_mass[[_body(m, b) for b in LINKS]] > 0)


def test_limits_efforts_timestep(mj):
    m, _ = mj
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(m.njnt)]
    assert tuple(names) == JOINTS
    assert np.all(m.jnt_limited == 1)
    assert m.jnt_range[:, 1] == pytest.approx(LIMITS)
    assert m.jnt_range[:, 0] == pytest.approx([-x for x in LIMITS])
    assert m.jnt_actfrcrange[:, 1] == pytest.approx(EFFORTS)
    assert m.actuator_ctrlrange[:, 1] == pytest.approx(EFFORTS)
    assert m.actuator_ctrlrange[:, 0] == pytest.approx([-e for e in EFFORTS])
    assert list(m.actuator_trnid[:, 0]) == list(range(6))
    assert np.all(m.jnt_axis == [0, 0, 1])
    assert m.opt.timestep == 0.001 and m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    vel = m.numeric("velocity_limit").data
    assert vel == pytest.approx([1.6] * 5 + [3.2])
    assert np.all(m.actuator_ctrllimited == 1)
    contact_class(load_robot_spec("kinova_gen3_lite"))  # raises without class "contact"


def test_pinocchio_matches_mujoco(mj, pinm):
    m, d = mj
    model, _ = pinm
    data = model.createData()
    assert model.lowerPositionLimit == pytest.approx(m.jnt_range[:, 0])
    assert model.upperPositionLimit == pytest.approx(m.jnt_range[:, 1])
    rng = np.random.default_rng(8)
    lo, hi = m.jnt_range[:, 0], m.jnt_range[:, 1]
    for _ in range(10):
        q, dq = rng.uniform(lo, hi), rng.normal(size=6)
        d.qpos[:], d.qvel[:] = q, 0.0
        mujoco.mj_forward(m, d)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        assert np.abs(M - _full_M(m, d)).max() < 1e-9
        assert np.abs(pin.computeGeneralizedGravity(model, data, q) - d.qfrc_bias).max() < 1e-9
        d.qvel[:] = dq
        mujoco.mj_forward(m, d)
        assert np.abs(pin.nonLinearEffects(model, data, q, dq) - d.qfrc_bias).max() < 1e-9
        pin.framesForwardKinematics(model, data, q)
        for name in (EE_BODY, "tool_mount"):
            assert data.oMf[model.getFrameId(name)].translation == pytest.approx(
                d.xpos[_body(m, name)], abs=1e-9)


def test_tool_frame(mj, pinm):
    """0.130 m along the end-effector link's z, rotated pi/2 about it; mount at the same
    point; tools hang along tool_mount -z = the end-effector's +z."""
    m, d = mj
    model, tool = pinm
    assert model.frames[tool].name == TOOL_FRAME
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(6))
    rel = data.oMf[model.getFrameId(EE_BODY)].inverse() * data.oMf[tool]
    assert rel.translation == pytest.approx([0, 0, 0.130], abs=1e-12)
    c, s = math.cos(math.pi / 2), math.sin(math.pi / 2)
    assert rel.rotation == pytest.approx(np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]), abs=1e-12)
    d.qpos[:] = 0
    mujoco.mj_kinematics(m, d)
    ee = _body(m, EE_BODY)
    mount = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "mount")
    ft = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "ft_site")
    R = d.xmat[ee].reshape(3, 3)
    assert R.T @ (d.site_xpos[mount] - d.xpos[ee]) == pytest.approx([0, 0, 0.130], abs=1e-12)
    assert d.site_xpos[ft] == pytest.approx(d.xpos[ee], abs=1e-12)
    tm = d.xmat[_body(m, "tool_mount")].reshape(3, 3)
    assert R.T @ tm[:, 2] == pytest.approx([0, 0, -1], abs=1e-12)


def test_peg_attaches_like_on_the_adeptone():
    """scenes.base.add_peg works on this file: the peg's tip site 'tool' sits a peg length
    beyond the grip point along the approach direction, in MuJoCo and pinocchio."""
    spec = load_robot_spec("kinova_gen3_lite")
    add_peg(spec, 0.01, 0.04)
    xml = spec.to_xml()
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    model, tip = kinova_model(xml, "tool")
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(6))
    ee = _body(m, EE_BODY)
    R = d.xmat[ee].reshape(3, 3)
    sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")
    assert R.T @ (d.site_xpos[sid] - d.xpos[ee]) == pytest.approx([0, 0, 0.170], abs=1e-9)
    assert data.oMf[tip].translation == pytest.approx(d.site_xpos[sid], abs=1e-9)
    q = np.array([0.3, -0.5, 0.8, 0.2, -0.4, 0.6])
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    pin.framesForwardKinematics(model, data, q)
    assert data.oMf[tip].translation == pytest.approx(d.site_xpos[sid], abs=1e-9)


@pytest.mark.parametrize("ratio", ["0.0", "-0.85"])
def test_a_calibration_whose_ratio_is_not_positive_is_refused(tmp_path, ratio):
    """The adapter drives c = r τ (002 eq. 3.13): a zero ratio commands no current for
    any torque (a limp joint), a negative one pushes the wrong way. Refused at load."""
    p = tmp_path / "cal.yaml"
    p.write_text(f"ratio: [0.85, 0.25, {ratio}, 1.75, 1.75, 1.75]\nfriction: [0, 0, 0, 0, 0, 0]\n")
    with pytest.raises(ValueError, match="'ratio' must be 6 finite numbers > 0"):
        load_calibration(p)
    p.write_text("ratio: [0.85, 0.25, 0.85, 1.75, 1.75, 1.75]\nfriction: [0, 0, 0, 0, 0, 0]\n")
    assert load_calibration(p)["ratio"][2] == 0.85


def test_closing_the_adapter_hands_the_arm_back_once():
    """The arm is reached when the adapter is built and enters current mode only at
    ``start`` (as the loop begins); close() returns it to the vendor's own hold
    (CurrentModeArm.stop), once: a second close (a fault handler, then the run's end)
    sends nothing more."""
    from chamfer.hardware.kinova import Kinova, describe_kinova

    class Arm:
        n, dt, connected, started, stopped = 6, 0.001, 0, 0, 0

        def connect(self):
            self.connected += 1

        def start(self):
            self.started += 1

        def stop(self):
            self.stopped += 1

    cal, arm = load_calibration(), Arm()
    adapter = Kinova(arm, describe_kinova(str(XML_PATH), TOOL_FRAME, cal, (0.25, 0.25, 0.2)), cal)
    assert (arm.connected, arm.started, arm.stopped) == (1, 0, 0)
    adapter.start()
    assert (arm.connected, arm.started, arm.stopped) == (1, 1, 0)
    adapter.close()
    adapter.close()
    assert arm.stopped == 1
