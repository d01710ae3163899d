"""Identification fits (hardware/identification.py) on synthetic data, and one real
constant-velocity sweep against the hidden plant (a second or two)."""

import math

import numpy as np
import pytest

from chamfer.hardware.actuators import Actuator, ActuatorSet
from chamfer.hardware.identification import fit_actuator, fit_inertia

from cli_helpers import chamfer


@pytest.mark.parametrize("true", [Actuator(3.0, 1.0, 0.0, 0.0), Actuator(0.0, 4 / 3, 0.0, 0.0),
                                  Actuator(0.0, 1.4815, 0.3, 4.3), Actuator(2.2, 0.9, 0.1, 0.0)])
def test_fit_actuator_recovers_the_model(true):
    R = 4.0 if true.saturation else 20.0
    c = np.concatenate([-R * np.linspace(1, 1 / 6, 6), [0.0], R * np.linspace(1 / 6, 1, 6)])
    p = ActuatorSet([true]).produced(c[:, None])[:, 0]
    got = fit_actuator(c, p, R)
    assert got.dead_band == pytest.approx(true.dead_band, abs=0.05)
    assert got.scale == pytest.approx(true.scale, rel=0.01)
    assert got.offset == pytest.approx(true.offset, abs=0.02)
    assert got.saturation == pytest.approx(true.saturation, abs=0.02)


def test_fit_inertia_separates_inertia_from_viscous_and_constant_torque():
    W, I, b = 2 * math.pi * 5, 6.5, 3.0
    t = np.arange(0.5, 2.0, 0.001)
    theta = 0.3 + 0.075 * t + 0.0016 * np.sin(W * t + 0.4)
    dtheta = 0.075 + 0.0016 * W * np.cos(W * t + 0.4)
    alpha = -0.0016 * W * W * np.sin(W * t + 0.4)
    tau = I * alpha + b * (dtheta - 0.075) + 1.7       # viscous share in quadrature, offset
    assert fit_inertia(t, theta, tau, W) == pytest.approx(I, rel=1e-6)


def test_compensation_inverts_the_model():
    a = ActuatorSet([Actuator(3.0, 1.0, 0.0, 0.0), Actuator(0.0, 1.4815, 0.3, 4.3)])
    d = np.column_stack([np.linspace(-30, 30, 61), np.linspace(-4.3, 4.3, 61)])
    d = d[np.abs(d[:, 0]) > 0]
    assert a.produced(a.command_for(d)) == pytest.approx(d, abs=1e-9)


@pytest.fixture(scope="module")
def shipped_arm():
    """Identification of the arm the shipped files name (``chamfer identify``'s default
    arm), run once for the tests below: (arm, robot, found, truth)."""
    from chamfer.hardware.adeptone import load_identified
    from chamfer.identify import run_once

    arm = int(load_identified()["arm"])
    return (arm, *run_once(arm))


def test_the_shipped_files_are_what_identification_finds_on_their_arm(shipped_arm):
    """scenes/adeptone.yaml and its actuators file are `chamfer identify --robot
    adeptone`'s output on the arm they name: identifying that arm again (the same hidden
    draw, the same experiments) gives them back, and they lie within identification's
    stated accuracy (chamfer/identify.py ``check``) of the arm's truth."""
    from chamfer.hardware.adeptone import load_identified
    from chamfer.hardware.adeptone_plant import MOTORS

    ident = load_identified()
    shipped = ActuatorSet.load(ident["path"].parent / ident["actuators_file"], MOTORS)
    _, _, found, truth = shipped_arm
    assert found.friction == pytest.approx(ident["motor_friction"], rel=1e-3)
    assert found.gravity[2:] == pytest.approx(ident["motor_gravity"][2:], rel=1e-3)
    assert found.inertia == pytest.approx(ident["motor_inertia"], rel=1e-3)
    for a, b in zip(found.actuators.actuators, shipped.actuators):
        assert (a.dead_band, a.scale, a.offset, a.saturation) == pytest.approx(
            (b.dead_band, b.scale, b.offset, b.saturation), rel=1e-4, abs=1e-5)
    # against the truth: friction, inertia within 5 %, dead bands within 0.2 N m
    assert found.friction == pytest.approx(truth["friction"], rel=0.05)
    assert found.inertia == pytest.approx(truth["inertia"], rel=0.05)
    for a, t in zip(found.actuators.actuators, truth["actuators"]):
        assert a.dead_band == pytest.approx(t.dead_band, abs=0.2)
        assert a.scale == pytest.approx(t.scale, rel=0.02)


def test_identify_writes_to_the_user_data_dir_not_the_package(shipped_arm, user_data, tmp_path, monkeypatch):
    """`chamfer identify --robot adeptone` (its default arm, the shipped one): the files go
    to the user's data directory and the installed package is left as it was. The
    identification is the one above (the same arm, the same experiments)."""
    from chamfer import identify

    arm, *once = shipped_arm
    real = identify.run_once
    monkeypatch.setattr(identify, "run_once", lambda seed: tuple(once) if seed == arm else real(seed))
    r = chamfer("identify", "--robot", "adeptone", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert user_data.package_unchanged()
    assert sorted(p.name for p in user_data.calibration.iterdir()) == ["adeptone.yaml", "adeptone_actuators.yaml"]


def test_the_rigs_plain_float_pull_is_its_array_form_to_the_bit():
    """DragRig.apply (its target, then ``pull`` on plain floats) writes the wrench of the
    spring-damper on 3-vectors, to the bit, on moving states of the arm: the tool pulled
    towards the target pose, the force's moment about the body's centre of mass."""
    import mujoco
    import pinocchio as pin

    from chamfer import jit
    from chamfer.hardware import make_adeptone
    from chamfer.hardware.identification import DragRig
    from chamfer.identify import POSE
    from chamfer.scenes import build_scene
    from chamfer.scenes.display import without_meshes

    with without_meshes(), jit.plain():   # the rig's arithmetic is what is checked
        robot = make_adeptone(build_scene("peg_in_hole", {}, 0, (0.55, 0.25, 0.40)), POSE)
    rig, plant = DragRig(robot), robot.motors
    m, d = rig.m, rig.d
    rng = np.random.default_rng(3)
    q0 = plant._qpos.copy()    # joints (the robot built inside plain() is not read outside)
    for _ in range(20):
        plant._qpos[:] = q0 + rng.normal(0.0, 0.01, 4)
        plant._qvel[:] = rng.normal(0.0, 0.2, 4)
        mujoco.mj_forward(m, d)
        target_q, target_dq = q0 + rng.normal(0.0, 0.01, 4), rng.normal(0.0, 0.1, 4)
        rig.apply(target_q, target_dq)
        p_t = robot.kinematics.forward(target_q)
        J = pin.computeFrameJacobian(robot.model, robot.model.createData(), target_q, robot.tool_frame,
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        v_t = J[[0, 1, 2, 5]] @ target_dq
        p, R = d.site_xpos[rig.site], d.site_xmat[rig.site].reshape(3, 3)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, rig.flange, vel, 0)
        f = rig.k * (p_t[:3] - p) + rig.dl * (v_t[:3] - vel[3:])
        tz = rig.kr * math.remainder(p_t[3] - math.atan2(R[1, 0], R[0, 0]), 2 * math.pi) + rig.dr * (v_t[3] - vel[2])
        rx, ry, rz = (p - d.xipos[rig.body]).tolist()
        fx, fy, fz = f.tolist()
        want = np.array([fx, fy, fz, ry * fz - rz * fy, rz * fx - rx * fz, (rx * fy - ry * fx) + tz])
        assert d.xfrc_applied[rig.body].tobytes() == want.tobytes()
