"""Switching laws and gains between states: no torque jump (controllers/switch.py)."""

import numpy as np
import pytest

from chamfer.controllers import Behaviour, Kinematics, Switch
from chamfer.controllers.plants import Plant, two_link

DT = 1e-3


def switching_run(blend_time, gain_time=0.0, force_step=False):
    model, fid, rows = two_link()
    plant = Plant(model, fid, rows, np.array([0.2, 1.6]))
    kin = Kinematics(model, fid, rows)
    sw = Switch(model, kin, DT, np.zeros(2), np.full(2, 1e6), initial="implicit",
                laws={"implicit": {}, "nac": {}}, blend_time=blend_time, gain_time=gain_time)
    kin.update(plant.q, plant.dq)
    sw.reset(plant.q, plant.dq)
    start = kin.pose.copy()
    beh = Behaviour(start.copy(), np.zeros(2), np.array([800.0, 800.0]), np.array([40.0, 40.0]),
                    np.zeros(2))
    taus = []
    for i in range(1500):
        t = i * DT
        # a moving attractor, so the two laws' torques differ at the switch
        beh.attractor[0] = start[0] + 0.02 * np.sin(2 * np.pi * t)
        beh.attractor_velocity[0] = 0.02 * 2 * np.pi * np.cos(2 * np.pi * t)
        if force_step and i == 700:
            beh.force_axis[1] = True
            beh.force[1] = 10.0
        kin.update(plant.q, plant.dq)
        if i == 500:
            sw.select("nac", plant.q, plant.dq)
        tau = sw.compute(plant.q, plant.dq, plant.wrench, beh)
        taus.append(tau.copy())
        plant.step(tau)
    return np.array(taus)


def max_jump(taus, lo, hi):
    return np.abs(np.diff(taus[lo:hi], axis=0)).max()


def test_law_switch_is_bumpless():
    hard = switching_run(blend_time=DT)      # one tick: a plain switch
    soft = switching_run(blend_time=0.05)
    background = max_jump(soft, 100, 490)     # tick-to-tick change with no switch
    assert max_jump(hard, 495, 510) > 5 * background   # the plain switch jumps
    assert max_jump(soft, 495, 600) < 2 * background   # the blended one does not


def test_gain_and_setpoint_steps_are_ramped():
    hard = switching_run(blend_time=0.05, force_step=True)
    soft = switching_run(blend_time=0.05, gain_time=0.02, force_step=True)
    background = max_jump(soft, 100, 490)
    # a 10 N step on a new force axis: stepped torque without smoothing, ramped with it
    assert max_jump(hard, 695, 710) > 5 * background
    assert max_jump(soft, 695, 760) < max_jump(hard, 695, 710) / 3


def test_select_unknown_law_fails_and_same_law_is_a_no_op():
    model, fid, rows = two_link()
    kin = Kinematics(model, fid, rows)
    sw = Switch(model, kin, DT, np.zeros(2), np.full(2, 1e6), initial="nac", laws={"nac": {}})
    q = np.zeros(2)
    kin.update(q, q)
    sw.reset(q, q)
    sw.select("nac", q, q)
    assert sw.previous is None
    with pytest.raises(KeyError):
        sw.select("hybrid", q, q)


def test_both_laws_of_a_blend_get_the_sensed_load():
    """The Kinova's current law sets its friction compensation's direction from the sensed
    joint load (002 §3.3, RobotState.load): under the switch, the active law and the old
    one during the blend get it as the law alone would, tick for tick."""
    from chamfer.controllers import REGISTRY
    from chamfer.controllers.plants import six_dof

    model, fid, rows = six_dof()
    laws = {"current_impedance": {"friction_mode": "blend"}, "stiffness": {}}
    args = (model, Kinematics(model, fid, rows), DT, np.full(model.nv, 0.4), np.full(model.nv, 1e3))
    sw = Switch(*args, laws=laws, initial="current_impedance", blend_time=0.005, gain_time=0.0)
    alone = {n: REGISTRY[n](*args, **p) for n, p in laws.items()}
    q = np.array([0.1, -0.4, 0.6, 0.2, 0.5, -0.3])
    args[1].update(q, np.zeros(6))
    for law in (sw, *alone.values()):
        law.reset(q, np.zeros(6))
    b = Behaviour(args[1].pose + [0.01, 0.0, 0.0, 0.0], np.zeros(4), np.full(4, 200.0), np.full(4, 5.0),
                  np.zeros(4))
    load = np.array([0.8, -0.6, 0.5, -0.7, 0.9, -0.5])
    for tick in range(6):
        # moving (the load is taken) then at rest (the held load sets the direction)
        dq = np.full(6, 0.05) if tick % 3 == 0 else np.full(6, 1e-3)
        args[1].update(q, dq)
        if tick == 2:
            sw.select("stiffness", q, dq)
            alone["stiffness"].reset(q, dq)
        tau = sw.compute(q, dq, np.zeros(4), b, load)
        old = alone["current_impedance"].compute(q, dq, np.zeros(4), b, load)
        if tick < 2:
            assert np.array_equal(tau, old), tick
            continue
        new = alone["stiffness"].compute(q, dq, np.zeros(4), b, load)
        s = min((tick - 1) * DT / 0.005, 1.0)
        assert tau == pytest.approx(old + s * s * (3 - 2 * s) * (new - old), abs=1e-9), tick


def test_the_smoothed_behaviour_carries_each_gain_in_its_own_place():
    # the law reads the filtered copy: its stiffness, damping and force must be the
    # filtered stiffness, damping and force (first tick: the behaviour's own), and follow
    # a step in each at the filter's rate, each in its own field
    model, fid, rows = two_link()
    kin = Kinematics(model, fid, rows)
    sw = Switch(model, kin, DT, np.zeros(2), np.full(2, 1e6), initial="implicit",
                laws={"implicit": {}}, blend_time=0.0, gain_time=0.02)
    beh = Behaviour(np.array([0.1, 0.2]), np.array([0.01, 0.0]), np.array([800.0, 700.0]),
                    np.array([40.0, 30.0]), np.array([0.0, 5.0]), np.array([False, True]))
    f = sw._smooth(beh)
    for name in ("attractor", "attractor_velocity", "stiffness", "damping", "force", "force_axis"):
        np.testing.assert_array_equal(getattr(f, name), getattr(beh, name), err_msg=name)
    beh.stiffness = np.array([1800.0, 700.0])
    f = sw._smooth(beh)
    a = 1.0 - np.exp(-DT / 0.02)
    np.testing.assert_allclose(f.stiffness, [800.0 + a * 1000.0, 700.0])
    np.testing.assert_array_equal(f.damping, [40.0, 30.0])
    np.testing.assert_array_equal(f.force, [0.0, 5.0])


def test_a_reset_switch_runs_as_a_new_one_mid_blend_and_after_gain_steps():
    """``reset`` starts the law from the robot's state (Controller.reset): a blend under
    way ends (the active law alone, not the cross-fade with the old one) and the gain
    filter starts again from the behaviour's own gains, not from the arrays it filtered
    before. So a switch reset in the middle of a blend, after a stiffness step, gives a
    new switch's torques, tick for tick, through the next gain steps."""
    model, fid, rows = two_link()
    kin = Kinematics(model, fid, rows)
    q, dq = np.array([0.2, 1.6]), np.array([0.05, -0.02])
    kin.update(q, dq)

    def switch(initial):
        sw = Switch(model, kin, DT, np.zeros(2), np.full(2, 1e6), initial=initial,
                    laws={"implicit": {}, "nac": {}}, blend_time=0.05, gain_time=0.02)
        sw.reset(q, dq)
        return sw

    beh = Behaviour(kin.pose + [0.01, -0.02], np.zeros(2), np.array([800.0, 800.0]),
                    np.array([40.0, 40.0]), np.zeros(2))
    used = switch("implicit")
    for _ in range(5):
        used.compute(q, dq, np.zeros(2), beh)
    beh.stiffness = np.array([2000.0, 300.0])       # the filter ramps towards it
    used.select("nac", q, dq)
    for _ in range(3):                              # mid-blend, mid-ramp
        used.compute(q, dq, np.zeros(2), beh)
    used.reset(q, dq)
    fresh = switch("nac")
    for tick in range(6):
        if tick == 3:
            beh.stiffness = np.array([500.0, 1200.0])
        a = used.compute(q, dq, np.zeros(2), beh)
        b = fresh.compute(q, dq, np.zeros(2), beh)
        assert np.array_equal(a, b), tick
