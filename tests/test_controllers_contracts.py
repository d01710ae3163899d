"""What every law promises, checked in a few ticks on numpy plants (no MuJoCo): the
friction mode's meaning, the law switch's cross-fade, the position baseline's designed
loop, the external hybrid law's force regulation, NAC's anti wind-up, the task frame."""

import math

import numpy as np
import pinocchio as pin
import pytest

from chamfer.controllers import REGISTRY, Behaviour, Kinematics, Switch
from chamfer.controllers.plants import Plant, one_axis, two_link, wall

DT = 1e-3
Q0 = np.array([0.2, 1.6])
# the laws whose Coulomb compensation is the friction_mode's (NAC feeds its model's
# friction forward as part of the law, 004 eq. 4.4; implicit force control has none)
COMPENSATING = [n for n in REGISTRY if n not in ("nac", "implicit", "switch", "current_impedance")]


def law(name, friction=(0.0, 0.0), model=None, **params):
    model, fid, rows = model or two_link()
    kin = Kinematics(model, fid, rows)
    ctrl = REGISTRY[name](model, kin, DT, np.asarray(friction, float), np.full(model.nv, 1e6), **params)
    return model, kin, ctrl


def one_tick(name, friction, q=Q0, **params):
    """The torque at rest with the attractor 2 cm off in x and -1 cm in y."""
    model, kin, ctrl = law(name, friction, **params)
    dq = np.zeros(2)
    kin.update(q, dq)
    ctrl.reset(q, dq)
    att = kin.pose + np.array([0.02, -0.01])
    beh = Behaviour(att, np.zeros(2), np.full(2, 800.0), np.full(2, 40.0), np.zeros(2))
    return ctrl.compute(q, dq, np.zeros(2), beh), pin.computeGeneralizedGravity(model, model.createData(), q)


@pytest.mark.parametrize("name", COMPENSATING)
def test_friction_mode_none_ignores_the_friction_table(name):
    tau_f, _ = one_tick(name, (3.0, 2.0), friction_mode="none")
    tau_0, _ = one_tick(name, (0.0, 0.0), friction_mode="none")
    np.testing.assert_allclose(tau_f, tau_0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", COMPENSATING)
def test_torque_mode_compensation_adds_friction_in_the_springs_direction(name):
    """At rest (002 eq. 3.15): F sign(tau), each joint pushed the way its spring torque
    already pushes, by about its friction."""
    F = np.array([3.0, 2.0])
    tau_f, g = one_tick(name, F, friction_mode="torque")
    tau_0, _ = one_tick(name, (0.0, 0.0), friction_mode="torque")
    spring = tau_0 - g
    assert np.all(np.abs(spring) > 1.0)  # the case is not degenerate
    np.testing.assert_allclose(tau_f - tau_0, F * np.sign(spring), rtol=1e-6)


def test_law_switch_cross_fades_the_two_laws_by_a_smooth_step():
    """During blend_time after select(), the torque is old + s (new - old) with s the
    smooth step of the elapsed time, both laws fed this tick's wrench; after it, the new
    law's alone. Checked against two copies of the laws run side by side."""
    model, fid, rows = two_link()
    plant = Plant(model, fid, rows, Q0)
    kin = Kinematics(model, fid, rows)
    T = 0.02
    sw = Switch(model, kin, DT, np.zeros(2), np.full(2, 1e6), initial="impedance_ff",
                laws={"impedance_ff": {}, "nac": {}}, blend_time=T, gain_time=0.0)
    _, kin_a, old = law("impedance_ff", model=(model, fid, rows))
    _, kin_b, new = law("nac", model=(model, fid, rows))
    for k in (kin, kin_a, kin_b):
        k.update(plant.q, plant.dq)
    sw.reset(plant.q, plant.dq)
    old.reset(plant.q, plant.dq)
    # a force axis pressing a wall: impedance_ff's torque reads the sensed wrench
    plant.environment = wall(0, kin.pose[0] + 1e-3, 1e4)
    beh = Behaviour(kin.pose + np.array([0.0, 0.01]), np.zeros(2), np.full(2, 800.0),
                    np.full(2, 40.0), np.array([5.0, 0.0]), np.array([True, False]))
    for i in range(60):
        for k in (kin, kin_a, kin_b):
            k.update(plant.q, plant.dq)
        if i == 10:
            sw.select("nac", plant.q, plant.dq)
            new.reset(plant.q, plant.dq)
        tau = sw.compute(plant.q, plant.dq, plant.wrench, beh)
        t_old = old.compute(plant.q, plant.dq, plant.wrench, beh)
        if i < 10:
            np.testing.assert_allclose(tau, t_old, rtol=1e-12, atol=1e-9)
        else:
            t_new = new.compute(plant.q, plant.dq, plant.wrench, beh)
            s = min((i - 9) * DT / T, 1.0)
            s = s * s * (3 - 2 * s)
            np.testing.assert_allclose(tau, t_old + s * (t_new - t_old), rtol=1e-9, atol=1e-9)
        plant.step(tau)
    assert plant.wrench[0] < -1.0  # it pressed the wall throughout the blend
    assert sw.previous is None  # the old law is dropped once the blend is over


def _position_step(bandwidth, damping_ratio, steps=1500):
    model, fid, rows = two_link()
    plant = Plant(model, fid, rows, Q0)
    _, kin, ctrl = law("position", model=(model, fid, rows), bandwidth=bandwidth,
                       damping_ratio=damping_ratio, friction_mode="none")
    kin.update(plant.q, plant.dq)
    ctrl.reset(plant.q, plant.dq)
    x0 = kin.pose.copy()
    beh = Behaviour(x0 + np.array([0.01, 0.0]), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2))
    x = np.empty(steps)
    for i in range(steps):
        kin.update(plant.q, plant.dq)
        plant.step(ctrl.compute(plant.q, plant.dq, np.zeros(2), beh))
        kin.update(plant.q, plant.dq)
        x[i] = (kin.pose[0] - x0[0]) / 0.01
    return x


@pytest.mark.parametrize("bandwidth", [3.0, 6.0])
def test_position_law_is_a_critically_damped_loop_at_its_bandwidth(bandwidth):
    """Computed torque cancels the arm's dynamics, so a small step is (1 + wt) e^-wt away
    after t: half way at wt = 1.678, no overshoot."""
    x = _position_step(bandwidth, 1.0)
    t50 = (np.argmax(x >= 0.5) + 1) * DT
    assert t50 * 2 * math.pi * bandwidth == pytest.approx(1.678, rel=0.05)
    assert x.max() < 1.005 and x[-1] == pytest.approx(1.0, abs=5e-3)


def test_position_law_damping_ratio_sets_the_overshoot():
    x = _position_step(5.0, 0.5)
    assert x.max() - 1 == pytest.approx(math.exp(-math.pi * 0.5 / math.sqrt(0.75)), rel=0.1)  # 16 %


def test_external_hybrid_regulates_the_force_on_a_wall():
    """001 eq. 15.28: the force loop's integral brings the normal force to f_d on a wall
    stiffer than the inner loop (10 kN/m against 2 kN/m), where the feed-forward alone
    leaves it at 1/(1 + Ke/K) ... short; the position axis follows its attractor."""
    model, fid, rows = two_link()
    plant = Plant(model, fid, rows, Q0)
    _, kin, ctrl = law("external", model=(model, fid, rows))
    kin.update(plant.q, plant.dq)
    ctrl.reset(plant.q, plant.dq)
    plant.environment = wall(0, kin.pose[0], 1e4)
    beh = Behaviour(kin.pose.copy(), np.zeros(2), np.full(2, 2000.0), np.full(2, 80.0),
                    np.array([10.0, 0.0]), np.array([True, False]))
    y0 = kin.pose[1]
    beh.attractor[1] = y0 + 0.005
    force = np.empty(4000)
    for i in range(force.size):
        kin.update(plant.q, plant.dq)
        plant.step(ctrl.compute(plant.q, plant.dq, plant.wrench, beh))
        force[i] = -plant.wrench[0]
    kin.update(plant.q, plant.dq)
    assert force[-1000:].mean() == pytest.approx(10.0, rel=0.03)
    assert force[-1000:].std() < 0.3
    assert kin.pose[1] - y0 == pytest.approx(0.005, abs=3e-4)


def test_external_hybrid_keeps_a_force_axis_integral_when_another_axis_changes():
    """001 eq. 15.28's integral belongs to its axis: another axis turning force-controlled
    leaves it (the reference would jump by K_fi ∫ / K̂e), and an axis leaving force
    control starts its next force phase from zero."""
    _, kin, ctrl = law("external")
    q, dq = Q0, np.zeros(2)
    kin.update(q, dq)
    ctrl.reset(q, dq)
    beh = Behaviour(kin.pose.copy(), np.zeros(2), np.full(2, 2000.0), np.full(2, 80.0),
                    np.array([10.0, 0.0]), np.array([True, False]))
    wrench = np.array([-4.0, 0.0])     # 4 N of the 10 asked for
    for _ in range(50):
        ctrl.compute(q, dq, wrench, beh)
    held = ctrl.integral[0]
    assert held == pytest.approx(50 * 6.0 * 5.0 * DT)
    beh.force_axis[1] = True
    ctrl.compute(q, dq, wrench, beh)
    assert ctrl.integral[0] == pytest.approx(held + 6.0 * 5.0 * DT)
    beh.force_axis[0] = False
    ctrl.compute(q, dq, wrench, beh)
    beh.force_axis[0] = True
    ctrl.compute(q, dq, wrench, beh)
    assert ctrl.integral[0] == pytest.approx(6.0 * 5.0 * DT)



def test_external_hybrid_keeps_a_force_axis_reference_when_another_axis_turns_force():
    """001 eq. 15.28's reference x0 + dX_f starts where each axis turned force-controlled:
    another axis turning later takes its own x0 from the pose then, and leaves the first
    axis's, though the tool has moved since."""
    _, kin, ctrl = law("external")
    kin.update(Q0, np.zeros(2))
    ctrl.reset(Q0, np.zeros(2))
    first = kin.pose.copy()
    beh = Behaviour(first.copy(), np.zeros(2), np.full(2, 2000.0), np.full(2, 80.0),
                    np.array([10.0, 0.0]), np.array([True, False]))
    ctrl.compute(Q0, np.zeros(2), np.zeros(2), beh)
    q1 = Q0 + [0.05, -0.08]
    kin.update(q1, np.zeros(2))
    beh.force_axis[1] = True
    ctrl.compute(q1, np.zeros(2), np.zeros(2), beh)
    assert ctrl.x0 == pytest.approx([first[0], kin.pose[1]], rel=1e-12)
    assert abs(kin.pose[0] - first[0]) > 1e-3     # the tool did move along the first axis

@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_nac_model_lead_stops_at_its_limit_either_way(direction):
    """A robot held still while the springs pull its model: the model runs ahead by at
    most max_model_lead, on the side it is pulled (anti wind-up, so a released jam does
    not lunge)."""
    model, fid, rows = one_axis()
    _, kin, ctrl = law("nac", friction=(0.0,), model=(model, fid, rows), max_model_lead=0.01)
    q, dq = np.zeros(1), np.zeros(1)
    kin.update(q, dq)
    ctrl.reset(q, dq)
    beh = Behaviour(kin.pose + direction * 0.2, np.zeros(1), np.full(1, 2000.0), np.full(1, 50.0),
                    np.zeros(1))
    for _ in range(500):
        ctrl.compute(q, dq, np.zeros(1), beh)  # the robot does not move
    assert ctrl.q_model[0] - q[0] == pytest.approx(direction * 0.01, abs=1e-12)


# the laws a task file may name with one robot's model alone (switch holds others; the
# Kinova's current law is tested with its arm, tests/test_kinova_saturation.py)
LAWS = [n for n in REGISTRY if n not in ("switch", "current_impedance")]


@pytest.mark.parametrize("name", LAWS)
def test_every_law_keeps_its_torque_rate(name):
    """`torque_rate` (N·m/s) bounds the torque's change per tick, whatever the law asks."""
    _, kin, ctrl = law(name, torque_rate=1000.0)
    q, dq = Q0.copy(), np.zeros(2)
    kin.update(q, dq)
    ctrl.reset(q, dq)
    beh = Behaviour(kin.pose.copy(), np.zeros(2), np.full(2, 5000.0), np.full(2, 50.0), np.zeros(2))
    first = ctrl.compute(q, dq, np.zeros(2), beh).copy()
    beh.attractor += np.array([0.1, 0.1])  # hundreds of N·m at once
    step = ctrl.compute(q, dq, np.zeros(2), beh) - first
    assert np.abs(step).max() == pytest.approx(1.0, rel=1e-9)  # 1000 N·m/s x 1 ms


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("name", LAWS)
def test_every_law_stays_within_its_effort_limit_both_ways(name, sign):
    model, fid, rows = two_link()
    kin = Kinematics(model, fid, rows)
    limit = np.array([5.0, 3.0])
    ctrl = REGISTRY[name](model, kin, DT, np.zeros(2), limit)
    q, dq = Q0.copy(), np.zeros(2)
    kin.update(q, dq)
    ctrl.reset(q, dq)
    beh = Behaviour(kin.pose + sign * np.array([0.2, 0.2]), np.zeros(2), np.full(2, 5000.0),
                    np.full(2, 50.0), np.zeros(2))
    for _ in range(3):  # NAC's model runs ahead over a few ticks
        tau = ctrl.compute(q, dq, np.zeros(2), beh)
    assert np.all(np.abs(tau) <= limit + 1e-12)
    assert np.isclose(np.abs(tau), limit).any()  # and it asked for more


def test_nac_refuses_an_unknown_springs_choice():
    with pytest.raises(ValueError, match="springs must be 'model'.*or 'robot'"):
        law("nac", springs="attractor")


@pytest.mark.parametrize("fv", [0.01, 0.04])
def test_nacs_coulomb_feed_forward_is_smoothed_by_its_friction_velocity(fv):
    """004 eq. 4.4's friction feed-forward F tanh(ω_model / friction_velocity): the model
    moving at half that velocity under no force (no spring, no damper, no contact, so it
    keeps its speed), the friction's share of the torque is F tanh(1/2), neither the
    sign's F nor a steeper tanh's."""
    model = one_axis()
    taus = []
    for F in (0.0, 2.0):
        _, kin, ctrl = law("nac", friction=(F,), model=model, friction_velocity=fv)
        q, dq = np.zeros(1), np.zeros(1)
        kin.update(q, dq)
        ctrl.reset(q, dq)
        ctrl.dq_model[:] = 0.5 * fv
        beh = Behaviour(kin.pose.copy(), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1))
        taus.append(ctrl.compute(q, dq, np.zeros(1), beh)[0])
    assert taus[1] - taus[0] == pytest.approx(2.0 * math.tanh(0.5), rel=1e-9)


def test_hybrid_refuses_an_unknown_projection_naming_both_forms():
    with pytest.raises(ValueError, match=r"^projection must be 'pinv' \(\(SJ\)\+, 15.26\) or 'jinv' \(J\^-1 S\)$"):
        law("hybrid", projection="jt")


def test_each_laws_line_names_the_class_its_module_defines():
    """controllers.LAWS, "module:Class" per law: each line resolves to that class of
    that module, registered under its own name."""
    import importlib

    from chamfer import controllers

    for entry in controllers.LAWS:
        module, cls = entry.split(":")
        want = getattr(importlib.import_module(f"chamfer.controllers.{module}"), cls)
        assert controllers._law(entry) is want and REGISTRY[want.name] is want, entry


@pytest.mark.parametrize("name", ["nac", "implicit", "impedance", "impedance_ff", "opspace",
                                  "stiffness", "external"])
def test_every_impedance_law_settles_on_a_wall_where_the_springs_balance(name):
    """The attractor 5 mm into a 10 kN/m wall, springs of 1 kN/m: at rest the wall's force
    equals the spring's, 1000 (5 mm - p) = 1e4 p, 4.55 N at p = 0.45 mm (with force
    feedback, inertia shaping or a model in between, the statics are the springs')."""
    model, fid, rows = two_link()
    plant = Plant(model, fid, rows, Q0)
    _, kin, ctrl = law(name, model=(model, fid, rows))
    kin.update(plant.q, plant.dq)
    ctrl.reset(plant.q, plant.dq)
    plant.environment = wall(0, kin.pose[0], 1e4)
    beh = Behaviour(kin.pose + np.array([0.005, 0.0]), np.zeros(2), np.full(2, 1000.0),
                    np.full(2, 60.0), np.zeros(2))
    # at rest by 1.2 s (every law within 0.1 % of its 2.5-s force): the arm must have stopped
    for _ in range(1200):
        kin.update(plant.q, plant.dq)
        plant.step(ctrl.compute(plant.q, plant.dq, plant.wrench, beh))
    assert np.abs(plant.dq).max() < 1e-4
    assert -plant.wrench[0] == pytest.approx(1000 * 0.005 / 1.1, rel=0.03)


def test_hybrid_position_axes_are_a_critically_damped_loop_at_their_bandwidth():
    """001 §15.5: on position axes the joint PD of inertia h, kp = w^2 h, kv = 2 zeta w h;
    on one axis (h is the mass) a step is half done at w t = 1.678, without overshoot."""
    model, fid, rows = one_axis()
    plant = Plant(model, fid, rows, np.zeros(1))
    _, kin, ctrl = law("hybrid", friction=(0.0,), model=(model, fid, rows), position_bandwidth=3.0)
    kin.update(plant.q, plant.dq)
    ctrl.reset(plant.q, plant.dq)
    beh = Behaviour(np.array([0.01]), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1))
    x = np.empty(1000)
    for i in range(x.size):
        kin.update(plant.q, plant.dq)
        plant.step(ctrl.compute(plant.q, plant.dq, np.zeros(1), beh))
        x[i] = plant.q[0] / 0.01
    t50 = (np.argmax(x >= 0.5) + 1) * DT
    assert t50 * 2 * math.pi * 3.0 == pytest.approx(1.678, rel=0.05)
    assert x.max() < 1.005



def test_hybrid_position_damping_scales_its_velocity_gain_and_jinv_is_accepted():
    """001 §15.5's joint PD kv = 2 ζ ω h: at the attractor, moving, the torque is -kv q̇,
    so ζ = 2 gives four times ζ = 0.5's. And the J⁻¹ projection (15.21), accepted, gives
    the pinv form's torque where the task is square and every axis a position axis."""
    model = one_axis()
    taus = []
    for zeta in (0.5, 2.0):
        _, kin, ctrl = law("hybrid", friction=(0.0,), model=model, position_damping=zeta)
        kin.update(np.zeros(1), np.array([0.1]))
        ctrl.reset(np.zeros(1), np.zeros(1))
        beh = Behaviour(kin.pose.copy(), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1))
        taus.append(ctrl.compute(np.zeros(1), np.array([0.1]), np.zeros(1), beh)[0])
    assert taus[0] < 0 and taus[1] == pytest.approx(4.0 * taus[0], rel=1e-9)
    both = []
    for projection in ("pinv", "jinv"):
        _, kin, ctrl = law("hybrid", projection=projection)
        kin.update(Q0, np.array([0.2, -0.1]))
        ctrl.reset(Q0, np.zeros(2))
        beh = Behaviour(kin.pose + [0.01, -0.02], np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2))
        both.append(ctrl.compute(Q0, np.array([0.2, -0.1]), np.zeros(2), beh))
    assert both[1] == pytest.approx(both[0], rel=1e-4)

@pytest.mark.parametrize("name", LAWS)
def test_every_law_carries_gravity(name):
    """On a SCARA whose quill carries its weight, every law holds the attractor (the
    springs stretched only by what the model does not cancel)."""
    from chamfer.controllers.plants import scara

    model, fid, rows = scara()
    assert np.linalg.norm(model.gravity.linear) > 9  # the case is not degenerate
    q0 = np.array([0.3, 1.2, 0.1, 0.0])[: model.nq]
    plant = Plant(model, fid, rows, q0)
    _, kin, ctrl = law(name, friction=np.zeros(model.nv), model=(model, fid, rows))
    kin.update(plant.q, plant.dq)
    ctrl.reset(plant.q, plant.dq)
    hold = kin.pose.copy()
    beh = Behaviour(hold.copy(), np.zeros(4), np.full(4, 2000.0), np.full(4, 80.0), np.zeros(4))
    for _ in range(1000):
        kin.update(plant.q, plant.dq)
        plant.step(ctrl.compute(plant.q, plant.dq, np.zeros(4), beh))
    kin.update(plant.q, plant.dq)
    assert abs(kin.pose[2] - hold[2]) < 1e-3


def test_impedance_ff_damps_a_redundant_arms_null_space():
    """002 eq. 3.14's posture damper: joints kicked along the null space of a 6-DOF arm
    on a 4-axis task slow down with nullspace_damping, and keep moving without it."""
    from chamfer.controllers.plants import six_dof

    def speed_after(damping):
        model, fid, rows = six_dof()
        q0 = np.array([0.1, -0.4, 0.6, 0.2, 0.5, -0.3])
        plant = Plant(model, fid, rows, q0)
        _, kin, ctrl = law("impedance_ff", friction=np.zeros(6), model=(model, fid, rows),
                           nullspace_damping=damping)
        kin.update(plant.q, plant.dq)
        ctrl.reset(plant.q, plant.dq)
        _, s, vt = np.linalg.svd(kin.J)
        plant.dq = 0.5 * vt[-1]  # a joint velocity that moves no task axis
        beh = Behaviour(kin.pose.copy(), np.zeros(4), np.full(4, 1000.0), np.full(4, 60.0), np.zeros(4))
        for _ in range(500):
            kin.update(plant.q, plant.dq)
            plant.step(ctrl.compute(plant.q, plant.dq, np.zeros(4), beh))
        return np.linalg.norm(plant.dq)

    assert speed_after(5.0) < 0.5 * speed_after(0.0)


def test_joint_target_follows_on_a_joint_whose_configuration_is_not_its_angle():
    """A continuous joint (pinocchio's RUBZ: q = (cos, sin), one velocity) is integrated
    on its manifold, not added to."""
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "j")
    model.appendBodyToJoint(j, pin.Inertia.FromSphere(1.0, 0.05), pin.SE3.Identity())
    fid = model.addFrame(pin.Frame("tool", j, 0, pin.SE3(np.eye(3), np.array([0.3, 0, 0])),
                                   pin.FrameType.OP_FRAME))
    from chamfer.controllers.kinematics import JointTarget

    kin = Kinematics(model, fid, (1,))  # task axis y
    target = JointTarget(kin)
    target.reset(pin.neutral(model))
    for _ in range(20):
        target.track(np.array([0.3 * math.sin(0.5)]), np.zeros(1))
    assert math.atan2(target.q[1], target.q[0]) == pytest.approx(0.5, abs=1e-9)


def test_nac_servo_is_critically_damped_at_its_bandwidth_on_each_joint():
    """004 eq. 4.5's joint servo to the model: kp = h w², kv = 2 ζ h w with h the mass
    matrix's diagonal where the law starts and w = 2π servo_bandwidth."""
    model, kin, ctrl = law("nac", servo_bandwidth=6.0, servo_damping=0.8)
    kin.update(Q0, np.zeros(2))
    ctrl.reset(Q0, np.zeros(2))
    h = np.diag(pin.crba(model, model.createData(), Q0))
    w = 2 * math.pi * 6.0
    np.testing.assert_allclose(ctrl.kp, h * w * w, rtol=1e-12)
    np.testing.assert_allclose(ctrl.kv, 2 * 0.8 * h * w, rtol=1e-12)


@pytest.mark.parametrize("lead", [(0.02, 0.01), (-0.01, -0.02), (0.02, -0.01), (1e-3, -1e-3)])
def test_nac_model_kinematics_are_the_models_in_the_robots_task_frame(lead):
    """The model's task pose: exact (its own kinematics, in the robot's turned and shifted
    task frame) once it leads the robot by more than exact_model_lead on any joint, either
    way; within it the robot's to first order, O(lead² · arm length)."""
    from chamfer.controllers.kinematics import TaskFrame

    model, fid, rows = two_link()
    frame = TaskFrame(origin=(0.1, -0.3, 0.0), yaw=math.pi / 3)
    kin = Kinematics(model, fid, rows, frame)
    ctrl = REGISTRY["nac"](model, kin, DT, np.zeros(2), np.full(2, 1e6), exact_model_lead=5e-3)
    q = Q0.copy()
    kin.update(q, np.zeros(2))
    ctrl.reset(q, np.zeros(2))
    ctrl.q_model[:] = q + lead
    pose, _, _ = ctrl._model_kinematics(q, list(lead))
    truth = Kinematics(model, fid, rows, frame)
    truth.update(q + lead, np.zeros(2))
    exact = max(map(abs, lead)) > 5e-3
    np.testing.assert_allclose(pose, truth.pose, rtol=0, atol=1e-12 if exact else 1e-5)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_position_law_velocity_friction_follows_the_motion_not_the_torque(direction):
    """friction_mode velocity (002 eq. 3.16): F sign(q̇) while moving, even where the
    servo's torque is braking the joint."""
    F = np.array([3.0, 2.0])
    dq = direction * np.array([0.5, 0.4])

    def tau(friction):
        _, kin, ctrl = law("position", friction, friction_mode="velocity")
        kin.update(Q0, np.zeros(2))
        ctrl.reset(Q0, np.zeros(2))
        beh = Behaviour(kin.pose.copy(), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2))
        kin.update(Q0, dq)
        return ctrl.compute(Q0, dq, np.zeros(2), beh)

    braking = tau((0.0, 0.0)) - pin.nonLinearEffects(two_link()[0], two_link()[0].createData(), Q0, dq)
    assert np.all(np.sign(braking) == -np.sign(dq))  # the case is not degenerate
    np.testing.assert_allclose(tau(F) - tau((0.0, 0.0)), F * np.sign(dq), rtol=1e-3)


def test_impedance_ff_feeds_the_attractor_acceleration_forward_through_the_task_inertia():
    """002 eq. 3.14: at rest on the attractor, an attractor acceleration a adds Jᵀ Λ a."""
    model, kin, ctrl = law("impedance_ff")
    kin.update(Q0, np.zeros(2))
    ctrl.reset(Q0, np.zeros(2))
    a = np.array([0.3, -0.2])

    def tau(acc):
        beh = Behaviour(kin.pose.copy(), np.zeros(2), np.full(2, 800.0), np.full(2, 40.0), np.zeros(2),
                        attractor_acceleration=acc)
        return ctrl.compute(Q0, np.zeros(2), np.zeros(2), beh)

    lam, _ = ctrl.task_inertia(Q0, kin.J)
    np.testing.assert_allclose(tau(a) - tau(np.zeros(2)), kin.J.T @ lam @ a, rtol=1e-9, atol=1e-12)


def test_an_unknown_friction_mode_is_refused_naming_the_choices():
    with pytest.raises(ValueError, match="friction_mode must be one of .*none.*torque"):
        law("impedance", friction_mode="viscous")


def test_nac_springs_pull_the_model_or_the_robot():
    """004 eq. 4.5 against eq. 4.1, with the robot held still 5 mm short of the attractor
    (a jam, stiction): springs from the attractor to the model let the model settle on
    the attractor; springs to the robot keep pulling the model, which runs on to its
    lead limit (anti wind-up), however far the attractor is."""
    lead = {}
    for springs in ("model", "robot"):
        model, fid, rows = one_axis()
        _, kin, ctrl = law("nac", friction=(0.0,), model=(model, fid, rows), springs=springs,
                           max_model_lead=0.05)
        q, dq = np.zeros(1), np.zeros(1)
        kin.update(q, dq)
        ctrl.reset(q, dq)
        beh = Behaviour(kin.pose + 0.005, np.zeros(1), np.full(1, 2000.0), np.full(1, 400.0), np.zeros(1))
        for _ in range(3000):
            ctrl.compute(q, dq, np.zeros(1), beh)   # the robot does not move
        lead[springs] = ctrl.q_model[0] - q[0]
    assert lead["model"] == pytest.approx(0.005, abs=1e-5)
    assert lead["robot"] == pytest.approx(0.05, abs=1e-12)


@pytest.mark.parametrize("name", COMPENSATING)
def test_a_force_axis_gets_no_torque_direction_compensation(name):
    """On a force axis at rest against a surface, compensation along the commanded force
    would add F to it, while stiction may act either way: the laws compensate the torque
    of their position axes only (base.friction_compensation)."""
    def tick(friction):
        model, kin, ctrl = law(name, friction, friction_mode="torque")
        q, dq = Q0.copy(), np.zeros(2)
        kin.update(q, dq)
        ctrl.reset(q, dq)
        beh = Behaviour(kin.pose.copy(), np.zeros(2), np.full(2, 800.0), np.full(2, 40.0),
                        np.array([5.0, -3.0]), np.array([True, True]))
        return ctrl.compute(q, dq, np.zeros(2), beh)

    np.testing.assert_allclose(tick((3.0, 2.0)), tick((0.0, 0.0)), rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_a_law_built_by_hand_gets_the_defaults_a_task_file_gets(name):
    """Parameters are declared once (``params``, and ``COMMON`` for every law): the
    constructor's own keyword defaults, which a law built in code (a test, a tool, the
    switch) runs with, are the declared ones the loader and the reference document."""
    import inspect

    from chamfer.controllers.base import COMMON

    cls = REGISTRY[name]
    declared, given = dict(COMMON), {}
    for c in reversed(cls.__mro__):
        declared.update(c.__dict__.get("params", {}))
        if "__init__" in c.__dict__:
            given.update({k: p.default for k, p in inspect.signature(c.__dict__["__init__"]).parameters.items()
                          if p.default is not inspect.Parameter.empty})
    for key, p in declared.items():
        if key in given:
            assert given[key] == p.default, (key, given[key], p.default)
    assert set(cls.__dict__.get("params", {})) <= set(given)   # every own parameter has one


def test_the_friction_blend_goes_from_the_torques_direction_to_the_motions_over_its_threshold():
    """002 Fig. 3.4: at rest the Coulomb compensation follows the torque's direction, from
    the threshold speed on the motion's, linearly in between. Torque pushing +, joint
    moving − : +F at rest, 0 at half the threshold, −F at and past it."""
    _, _, ctrl = law("impedance", friction=(2.0, 2.0), friction_mode="blend", friction_threshold=0.02)
    tau = np.array([50.0, 50.0])
    comp = [ctrl.friction_compensation(tau, np.array([-v, -v]))[0] for v in (0.0, 0.005, 0.01, 0.02, 0.1)]
    assert comp == pytest.approx([2.0, 1.0, 0.0, -2.0, -2.0], abs=1e-6)


def test_velocity_friction_compensates_each_joint_by_its_motion_and_nothing_at_rest():
    """002 eq. 3.16: F sign(q̇), whatever the torque: ±F on a moving joint, 0 on one at rest
    (the compliant mode: nothing pushes a joint that stands still)."""
    _, _, ctrl = law("impedance", friction=(2.0, 3.0), friction_mode="velocity")
    tau = np.array([50.0, -50.0])
    assert ctrl.friction_compensation(tau, np.array([-0.01, 0.0])).tolist() == [-2.0, 0.0]
    assert ctrl.friction_compensation(tau, np.array([0.0, 0.2])).tolist() == [0.0, 3.0]


@pytest.mark.parametrize("name, key", [("opspace", "nullspace_stiffness"), ("opspace", "nullspace_damping"),
                                       ("current_impedance", "nullspace_stiffness"),
                                       ("current_impedance", "nullspace_damping"),
                                       ("current_impedance", "posture"), ("impedance_ff", "nullspace_damping")])
def test_a_per_joint_parameter_of_the_wrong_length_is_refused_by_its_name(name, key):
    with pytest.raises(ValueError, match=rf"^{key}: expected 1 or 2 values, got 3$"):
        law(name, **{key: [1.0, 2.0, 3.0]})


@pytest.mark.parametrize("name", sorted(n for n in REGISTRY if n != "switch"))
def test_every_law_at_rest_on_its_attractor_commands_the_gravity_of_an_arm_of_any_axes(name):
    """On pinocchio's 6-DOF arm (joints about horizontal axes: its load changes with the
    pose, so no constant is computed once) a law at rest on its attractor commands g(q)."""
    from chamfer.controllers.plants import six_dof

    model, fid, rows = six_dof()
    q, dq = np.array([0.1, -0.4, 0.6, 0.2, 0.5, -0.3]), np.zeros(6)
    _, kin, ctrl = law(name, friction=np.zeros(6), model=(model, fid, rows))
    kin.update(q, dq)
    ctrl.reset(q, dq)
    beh = Behaviour(kin.pose.copy(), np.zeros(4), np.full(4, 800.0), np.full(4, 40.0), np.zeros(4))
    g = pin.computeGeneralizedGravity(model, model.createData(), q)
    assert np.abs(g).max() > 1.0   # the case is not degenerate
    assert ctrl.compute(q, dq, np.zeros(4), beh) == pytest.approx(g, abs=1e-9)


def test_the_current_law_refuses_another_laws_parameter():
    with pytest.raises(ValueError, match=r"^current_impedance has no parameter 'springs'$"):
        law("current_impedance", springs="model")


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_external_hybrids_offset_stops_at_max_offset_either_way(sign):
    """001 eq. 15.28's dX_f is clamped to ±max_offset: a force error ten times larger
    moves the reference no further."""
    taus = []
    for force in (1e4, 1e5):
        _, kin, ctrl = law("external")
        kin.update(Q0, np.zeros(2))
        ctrl.reset(Q0, np.zeros(2))
        beh = Behaviour(kin.pose.copy(), np.zeros(2), np.full(2, 2000.0), np.full(2, 80.0),
                        np.array([sign * force, 0.0]), np.array([True, False]))
        taus.append(ctrl.compute(Q0, np.zeros(2), np.zeros(2), beh))
    assert np.array_equal(taus[0], taus[1])


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_hybrids_force_integral_stops_at_its_limit_either_way(sign):
    """001 eq. 15.21's force-error integral is bounded by ±integral_limit: under an error
    that would wind it up by 100 N a tick, it adds exactly the limit along the force axis
    from the first tick on, and no more later."""
    def taus(limit):
        _, kin, ctrl = law("hybrid", force_integral=1000.0, integral_limit=limit)
        kin.update(Q0, np.zeros(2))
        ctrl.reset(Q0, np.zeros(2))
        beh = Behaviour(kin.pose.copy(), np.zeros(2), np.zeros(2), np.zeros(2),
                        np.array([sign * 100.0, 0.0]), np.array([True, False]))
        return [ctrl.compute(Q0, np.zeros(2), np.zeros(2), beh) for _ in range(5)], kin.J.copy()
    (two, J), (four, _) = taus(2.0), taus(4.0)
    assert np.array_equal(two[0], two[-1]) and np.array_equal(four[0], four[-1])
    assert four[-1] - two[-1] == pytest.approx(J.T @ [sign * 2.0, 0.0], rel=1e-9)


def test_the_current_laws_posture_spring_acts_in_the_null_space_of_a_redundant_task():
    """002 eq. 3.14: on the 6-DOF arm with a 4-axis task and no held rotations, at rest on
    the attractor, the law commands g + N K_n (q_n − q), N = I − Jᵀ Λ J M⁻¹."""
    from chamfer.controllers.plants import six_dof

    model, fid, rows = six_dof()
    q, dq = np.array([0.1, -0.4, 0.6, 0.2, 0.5, -0.3]), np.zeros(6)
    posture = q + np.array([0.05, -0.03, 0.02, 0.04, -0.06, 0.01])
    _, kin, ctrl = law("current_impedance", friction=np.zeros(6), model=(model, fid, rows),
                       hold_rotations=False, posture=posture, nullspace_stiffness=3.0)
    kin.update(q, dq)
    ctrl.reset(q, dq)
    beh = Behaviour(kin.pose.copy(), np.zeros(4), np.full(4, 800.0), np.full(4, 40.0), np.zeros(4))
    data = model.createData()
    M = pin.crba(model, data, q)
    Minv = np.linalg.inv(M)
    J = kin.J
    N = np.eye(6) - J.T @ np.linalg.inv(J @ Minv @ J.T) @ J @ Minv
    want = pin.computeGeneralizedGravity(model, data, q) + N @ (3.0 * (posture - q))
    assert ctrl.compute(q, dq, np.zeros(4), beh) == pytest.approx(want, abs=1e-9)


@pytest.mark.parametrize("name", ["hybrid", "external"])
def test_a_hybrid_laws_reset_starts_its_force_integral_from_zero(name):
    """001 eq. 15.21 and 15.28 integrate the force error from the law's start: a law reset
    after winding up (as ``Switch.select`` resets the law it switches to) then commands,
    with no force error, at rest on the attractor, the setpoint alone, J^T f_d + g."""
    model, kin, ctrl = law(name, friction_mode="none")
    q, dq = Q0, np.zeros(2)
    kin.update(q, dq)
    ctrl.reset(q, dq)
    beh = Behaviour(kin.pose.copy(), np.zeros(2), np.full(2, 2000.0), np.zeros(2),
                    np.array([10.0, 0.0]), np.array([True, False]))
    for _ in range(50):                # 6 N short of the 10 asked for: 1.5 N of integral
        ctrl.compute(q, dq, np.array([-4.0, 0.0]), beh)
    assert ctrl.integral[0] == pytest.approx(1.5)
    ctrl.reset(q, dq)
    g = pin.computeGeneralizedGravity(model, model.createData(), q)
    tau = ctrl.compute(q, dq, np.array([-10.0, 0.0]), beh)
    assert tau == pytest.approx(kin.J.T @ [10.0, 0.0] + g, abs=1e-9)


@pytest.mark.parametrize("name", [n for n in LAWS if n != "position"])
def test_every_force_law_at_rest_against_its_setpoint_commands_it_through_the_jacobian(name):
    """On a force axis the setpoint replaces the spring (001 eq. 15.3, 15.21, 15.28; 004
    eq. 4.1): at rest, the contact pushing back with exactly f_d and the position axis on
    its attractor, every law commands J^T f_d + g, wherever the attractor sits along the
    force axis (here 2 cm inside the surface)."""
    model, kin, ctrl = law(name)
    q, dq = Q0, np.zeros(2)
    kin.update(q, dq)
    ctrl.reset(q, dq)
    beh = Behaviour(kin.pose + np.array([0.02, 0.0]), np.zeros(2), np.full(2, 800.0), np.full(2, 40.0),
                    np.array([10.0, 0.0]), np.array([True, False]))
    g = pin.computeGeneralizedGravity(model, model.createData(), q)
    tau = ctrl.compute(q, dq, np.array([-10.0, 0.0]), beh)
    assert tau == pytest.approx(kin.J.T @ [10.0, 0.0] + g, abs=1e-9)


def test_the_torque_direction_is_a_tanh_over_five_percent_of_the_friction():
    """002 eq. 3.15's sign(τ) smoothed, so it does not chatter ±F where the torque
    crosses zero at rest: F tanh(τ / (0.05 F)), so a torque of 5 % of F gets F tanh 1."""
    F = np.array([3.0, 2.0])
    _, _, ctrl = law("impedance", friction=F, friction_mode="torque")
    comp = ctrl.friction_compensation(np.array([0.05 * 3.0, -0.05 * 2.0]), np.zeros(2))
    assert comp == pytest.approx(F * np.tanh(1.0) * [1.0, -1.0], rel=1e-6)
