"""AdeptOne in motor space: the nut-and-bolt coupling, the actuator faults in the plant
and their compensation in the adapter (004 §3.1)."""

import math

import numpy as np
import pinocchio as pin
import pytest

from chamfer.hardware import make_adeptone
from chamfer.hardware.adeptone_plant import MOTORS, plant_faults
from chamfer.scenes import build_scene

ORIGIN = (0.55, 0.25, 0.40)


@pytest.fixture(scope="module")
def scene():
    return build_scene("peg_in_hole", {}, 3, ORIGIN)


def _start(scene, q4, dz=-0.12):
    probe = make_adeptone(scene, (0.50, 0.20, 0.45, 0.0))
    q = probe.kinematics.inverse((0.50, 0.20, probe.kinematics.z0 + dz, 0.0))
    return make_adeptone(scene, probe.kinematics.forward((q[0], q[1], q[2], q4)))


def test_spinning_the_flange_with_the_nut_held_moves_z_by_the_lead(scene):
    """One bolt turn (motor 4) with the nut (motor 3) held: the flange rises one lead."""
    robot = _start(scene, q4=-3.0)
    plant, d = robot.motors, robot.mj_data
    tool = plant._tool_site
    psi0 = robot.read_motors().q.copy()
    z0 = d.site_xpos[tool][2]
    pdata = robot.model.createData()
    kp = np.array([3000.0, 3000.0, 2e5, 30.0])
    kd = np.array([300.0, 150.0, 3000.0, 1.5])
    n = 3000
    for k in range(n + 500):
        s = robot.read_motors()
        target = psi0.copy()
        target[3] += 2 * math.pi * min(k / n, 1.0)
        g = robot.Tt @ pin.computeGeneralizedGravity(robot.model, pdata, robot.read().q)
        robot.write_motors(g + kp * (target - s.q) - kd * s.dq)
    s = robot.read_motors()
    assert s.q[3] - psi0[3] == pytest.approx(2 * math.pi, abs=0.01)   # one turn
    assert abs(s.q[2] - psi0[2]) < 1e-4                                # nut held
    lead = 2 * math.pi * -plant.mj_model.wrap_prm[1]  # plant truth: the tendon's j4 coefficient
    assert d.site_xpos[tool][2] - z0 == pytest.approx(lead, rel=0.01)
    assert lead == pytest.approx(0.0259, abs=1e-4)
    # the adapter's joint reading agrees with the plant's z
    assert robot.read().q[2] == pytest.approx(d.qpos[2], abs=1e-6)


def test_joint_torques_reach_the_joints_through_motor_space(scene):
    """tau_q -> T^T -> compensation -> plant faults -> tendon/joint transmission: the
    plant's joints feel what the controller asked for, within what identification
    found of the hidden faults (2 % of the range); uncompensated, they do not."""
    rng = np.random.default_rng(1)
    for compensate in (True, False):
        robot = _start(scene, q4=0.3)
        robot.compensate = compensate
        errs = []
        for _ in range(20):
            tau = rng.uniform([-30, -25, -150, -3.5], [30, 25, 150, 3.5])
            robot.write(tau)
            errs.append(robot.mj_data.qfrc_actuator[:4] - tau)
        err = np.abs(errs).max(axis=0)
        if compensate:
            assert np.all(err < 0.02 * np.array([30, 25, 150, 3.5])), err
        else:
            assert np.all(err > [2.0, 1.5, 10.0, 0.3])  # dead bands, 4/3, J4's offset/scale


def test_reading_maps_motors_back_to_joints(scene):
    robot = _start(scene, q4=1.2)
    s = robot.read()
    m = robot.read_motors()
    assert s.q == pytest.approx(robot.mj_data.qpos[:4], abs=1e-7)
    assert m.q[2] == pytest.approx(s.q[2] - s.q[3] * robot.T[2, 3], abs=1e-9)  # psi3 = z - J34 rz


def _linearity(desired, produced):
    """Max deviation from the best straight line, as a fraction of the output range; slope."""
    a, b = np.polyfit(desired, produced, 1)
    return np.abs(produced - (a * desired + b)).max() / np.ptp(produced), a


@pytest.mark.parametrize("k", range(4))
def test_compensated_command_vs_produced_is_linear(scene, k):
    """Over each motor's range, the hidden arm's fault behind the adapter's compensation
    (the characterisation file identification wrote) is linear within 2 % with unit
    slope; raw, it is not."""
    robot = _start(scene, q4=0.0)
    truth = plant_faults(robot.mj_model)
    limit = robot.motor_limit[k]
    d = np.linspace(-limit, limit, 401)
    D = np.zeros((d.size, len(MOTORS)))
    D[:, k] = d
    comp = truth.produced(robot.actuators.command_for(D))[:, k]
    raw = truth.produced(D)[:, k]
    dev, slope = _linearity(d, comp)
    assert dev < 0.02 and slope == pytest.approx(1.0, abs=0.02)
    assert np.abs(comp - d).max() < 0.02 * limit
    assert np.abs(raw - d).max() > 0.05 * limit  # the fault shows without compensation
