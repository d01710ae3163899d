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
