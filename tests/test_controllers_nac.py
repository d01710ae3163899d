"""NAC on a one-axis robot: the model must respond as the designed mass-spring-damper."""

import numpy as np
import pinocchio as pin
import pytest

from chamfer.controllers import Behaviour, Kinematics
from chamfer.controllers.implicit import ImplicitForce
from chamfer.controllers.nac import NAC


def one_axis(mass: float) -> tuple[pin.Model, int]:
    """A single vertical prismatic joint carrying ``mass``, tool frame at the joint."""
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelPZ(), pin.SE3.Identity(), "z")
    model.appendBodyToJoint(j, pin.Inertia(mass, np.zeros(3), np.eye(3) * 1e-3), pin.SE3.Identity())
    fid = model.addFrame(pin.Frame("tool", j, 0, pin.SE3.Identity(), pin.FrameType.OP_FRAME))
    model.gravity.linear[:] = 0.0
    return model, fid


def run_model(ctrl_cls, k, b, mass, f_env=0.0, steps=3000, dt=1e-3, **kw):
    """Step response of the law's closed loop with the robot tracking perfectly."""
    model, fid = one_axis(mass)
    kin = Kinematics(model, fid, (2,))
    ctrl = ctrl_cls(model, kin, dt, friction=[0.0], effort_limit=[1e6], **kw)
    q, dq = np.zeros(1), np.zeros(1)
    kin.update(q, dq)
    ctrl.reset(q, dq)
    beh = Behaviour(np.array([0.01]), np.zeros(1), np.array([k]), np.array([b]), np.zeros(1))
    zs = []
    for _ in range(steps):
        kin.update(q, dq)
        ctrl.compute(q, dq, np.array([f_env]), beh)
        q, dq = ctrl.q_model.copy(), ctrl.dq_model.copy()  # ideal tracking
        zs.append(q[0])
    return np.array(zs)


def second_order_step(k, b, m, t, amplitude):
    wn = np.sqrt(k / m)
    zeta = b / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - zeta**2)
    return amplitude * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t)))


def test_nac_model_is_the_designed_mass_spring_damper():
    k, b, m = 2000.0, 60.0, 18.0  # ζ ≈ 0.16, ωn ≈ 10.5 rad/s: an underdamped, readable step
    z = run_model(NAC, k, b, m)
    t = np.arange(1, len(z) + 1) * 1e-3
    expected = second_order_step(k, b, m, t, 0.01)
    assert np.max(np.abs(z - expected)) < 2e-4  # 2 % of the step
    # natural frequency from the zero crossings of z - 0.01
    crossings = np.where(np.diff(np.sign(z - 0.01)))[0]
    wd_measured = np.pi / np.mean(np.diff(crossings) * 1e-3)
    wd_designed = np.sqrt(k / m) * np.sqrt(1 - (b / (2 * np.sqrt(k * m))) ** 2)
    assert wd_measured == pytest.approx(wd_designed, rel=0.02)


def test_nac_model_yields_to_sensed_force_by_the_spring():
    k, b, m = 2000.0, 400.0, 18.0
    z = run_model(NAC, k, b, m, f_env=10.0, steps=4000)
    assert z[-1] == pytest.approx(0.01 + 10.0 / k, rel=1e-3)


def test_force_axis_pushes_with_the_setpoint_against_the_environment():
    model, fid = one_axis(18.0)
    kin = Kinematics(model, fid, (2,))
    ctrl = NAC(model, kin, 1e-3, friction=[0.0], effort_limit=[1e6])
    q = dq = np.zeros(1)
    kin.update(q, dq)
    ctrl.reset(q, dq)
    beh = Behaviour(np.zeros(1), np.zeros(1), np.array([2000.0]), np.array([300.0]),
                    np.array([-15.0]), np.array([True]))
    tau = ctrl.compute(q, dq, np.array([15.0]), beh)  # resting on a floor that pushes back
    assert tau[0] == pytest.approx(-15.0, abs=1e-9)
    assert ctrl.dq_model[0] == pytest.approx(0.0, abs=1e-12)


def test_implicit_force_is_the_transposed_jacobian_spring():
    model, fid = one_axis(1.0)
    kin = Kinematics(model, fid, (2,))
    ctrl = ImplicitForce(model, kin, 1e-3, friction=[0.0], effort_limit=[1e6])
    q, dq = np.array([0.002]), np.array([0.1])
    kin.update(q, dq)
    beh = Behaviour(np.array([0.01]), np.zeros(1), np.array([1000.0]), np.array([50.0]), np.zeros(1))
    tau = ctrl.compute(q, dq, np.zeros(1), beh)
    assert tau[0] == pytest.approx(1000.0 * 0.008 - 50.0 * 0.1)
