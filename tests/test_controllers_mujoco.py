"""The laws on the simulated AdeptOne (MuJoCo plant with 004 ch. 3's friction: 8, 4.5,
12 N·m/N, 0.37 N·m), pressing the peg on the plate away from the hole."""

import numpy as np
import pytest

from chamfer.controllers import REGISTRY, Behaviour, Kinematics, TaskFrame
from chamfer.hardware import ROBOTS
from chamfer.scenes import build_scene

ORIGIN = (0.55, 0.25, 0.40)
START = (0.63, 0.25, 0.405, 0.0)  # 80 mm off the hole centre: on the plate, 5 mm above


def run(name, schedule, T, **params):
    """Run law ``name`` for T s; ``schedule(t, beh, start)`` edits the behaviour each
    tick. Returns per-tick filtered task wrench and pose error to the attractor."""
    scene = build_scene("peg_in_hole", {}, 1, ORIGIN)
    robot = ROBOTS["adeptone"](scene, START)
    frame = TaskFrame(ORIGIN)
    kin = Kinematics(robot.model, robot.tool_frame, robot.axis_rows, frame)
    ctrl = REGISTRY[name](robot.model, kin, robot.dt, robot.friction, robot.effort_limit, **params)
    s = robot.read()
    kin.update(s.q, s.dq)
    ctrl.reset(s.q, s.dq)
    rows = list(robot.axis_rows)
    start = kin.pose.copy()
    beh = Behaviour(start.copy(), np.zeros(4), np.array([2000.0, 2000.0, 2000.0, 20.0]),
                    np.array([300.0, 300.0, 600.0, 2.0]), np.zeros(4))
    alpha = 1 - np.exp(-2 * np.pi * 50 * robot.dt)  # the run loop's 50 Hz wrench filter
    w = np.zeros(4)
    n = int(round(T / robot.dt))
    W, E = np.zeros((n, 4)), np.zeros((n, 4))
    for i in range(n):
        schedule(i * robot.dt, beh, start)
        s = robot.read()
        kin.update(s.q, s.dq)
        w += alpha * ((frame.R6t @ s.wrench)[rows] - w)
        robot.write(ctrl.compute(s.q, s.dq, w, beh))
        W[i], E[i] = w, kin.pose - beh.attractor
    return W, E


def move_then_press(t, beh, start):
    """0-0.5 s: attractor ramps 8 mm x, 4 mm y, 20 mrad rz (free space), then holds;
    from 1.5 s press z with 30 N, from 3.5 s with 15 N."""
    r = min(t / 0.5, 1.0)
    beh.attractor[[0, 1, 3]] = start[[0, 1, 3]] + r * np.array([0.008, 0.004, 0.02])
    if t >= 1.5:
        beh.force_axis[2] = True
        beh.force[2] = -30.0 if t < 3.5 else -15.0


def test_nac_holds_attractor_and_contact_force_far_better_than_implicit_force_control():
    """004 §4.2–4.5: under IFC Coulomb friction leaves the arm short of a steady
    attractor (F/K: ~8 mm here) and the contact force off its setpoint; NAC's model
    tracking servo rejects it."""
    out = {}
    for name in ("nac", "implicit"):
        W, E = run(name, move_then_press, 5.5)
        out[name] = (np.hypot(E[-1000:, 0], E[-1000:, 1]).mean(),
                     abs(W[-1000:, 2].mean() - 15.0))
    print("xy error mm, force error N:", {k: (v[0] * 1e3, v[1]) for k, v in out.items()})
    (nac_xy, nac_f), (ifc_xy, ifc_f) = out["nac"], out["implicit"]
    assert nac_xy < 0.5e-3 and ifc_xy > 3e-3  # measured 0.08 mm vs 7.6 mm
    assert nac_f < 0.05 and ifc_f > 2 * nac_f  # measured 0.00 N vs 0.17 N


def press_15(t, beh, start):
    beh.force_axis[2] = True
    beh.force[2] = -15.0


# how long each law presses: implicit force control, the slowest, touches down at 1.47 s
# and is steady from 3 s (over 3-5 s: std 0.04 N, drift 0.06 N; over 2-4 s: std 0.53 N,
# drift 0.71 N, which fails); every other law touches down by 0.31 s and over 2-4 s is
# within std 0.04 N, drift 0.03 N, 0.03 N of 15 N (stiffness: its own 0.31 N chatter,
# the same over any later 2 s); measured against each law's last 2 s of 10
PRESS_TIME = {"nac": 4.0, "implicit": 5.0, "stiffness": 4.0, "impedance": 4.0,
              "impedance_ff": 4.0, "opspace": 4.0, "hybrid": 4.0, "external": 4.0}


@pytest.mark.parametrize("name", list(PRESS_TIME))
def test_contact_is_stable_pressing_the_plate_until_settled(name):
    """Each force-capable law presses 15 N on the stiff MuJoCo plate (``PRESS_TIME``):
    contact is never lost after touch-down, and over the last 2 s the force does not
    chatter and does not drift."""
    W, _ = run(name, press_15, PRESS_TIME[name])
    fz = W[:, 2]
    touch = int(np.argmax(fz > 5.0))
    assert touch > 0 and touch < 1500
    after, steady = fz[touch + 500:], fz[-2000:]
    drift = steady[1000:].mean() - steady[:1000].mean()
    print(f"{name}: fz mean {steady.mean():.3f} N, std {steady.std():.4f} N, drift {drift:+.4f} N (last 2 s)")
    assert after.min() > 10.0  # contact kept
    assert steady.std() < 0.5  # no chatter
    assert abs(drift) < 0.2    # settled: the last second's mean is the one before's
    assert abs(steady.mean() - 15.0) < 1.0
