"""Skill behaviour the pattern tests leave: goto from anywhere (a straight walk at its
speed that stops, done, on the target), screw_insert's end and its refusals, and wiggle
over its wrapped skill (its defaults, suspend and resume in phase). No physics."""

import math

import numpy as np
import pytest

from chamfer.skills import REGISTRY
from chamfer.skills.wiggle import Wiggle

AXES = ("x", "y", "z", "rz")


def _walk(skill, start, ticks, dt=1e-3):
    skill.start(np.array(start, float), 0.0)
    return [tuple(np.array(a, float) for a in skill.update(k * dt)) for k in range(1, ticks + 1)]


@pytest.mark.parametrize("start, target", [
    ((0.010, -0.020, 0.03, 0.2), (0.030, 0.005)),     # both axes, from off the origin
    ((-0.004, 0.002, 0.0, 0.0), (-0.004, 0.012)),     # along y alone
    ((0.004, 0.002, 0.0, 0.0), (-0.016, 0.002)),      # along -x alone
])
def test_goto_walks_straight_at_its_speed_and_stops_done_on_the_target(start, target):
    speed = 0.02
    g = REGISTRY["goto"](x=target[0], y=target[1], speed=speed)
    d = math.hypot(target[0] - start[0], target[1] - start[1])
    steps = _walk(g, start, int(d / speed / 1e-3) + 50)
    u = np.subtract(target, start[:2]) / d
    for k, (pose, vel) in enumerate(steps[:int(d / speed / 1e-3) - 1], start=1):
        s = speed * k * 1e-3
        assert pose[:2] == pytest.approx(np.array(start[:2]) + u * s, abs=1e-12)
        assert vel[:2] == pytest.approx(u * speed, abs=1e-12)
        assert pose[2:] == pytest.approx(start[2:]) and not vel[2:].any()
    pose, vel = steps[-1]
    assert g.done
    assert pose[:2] == pytest.approx(target, abs=1e-12) and not vel.any()
    assert pose[2:] == pytest.approx(start[2:])


@pytest.mark.parametrize("direction, unit", [("+x", (1, 0)), ("-y", (0, -1))])
def test_sweep_is_done_at_its_distance_and_holds_there(direction, unit):
    """Boundary location's drag (004 §5.5.1): along its direction at its speed, done
    after ``distance`` with the attractor left there and still."""
    start = (0.01, -0.02, 0.003, 0.1)
    s = REGISTRY["sweep"](direction=direction, speed=0.01, distance=0.004)
    steps = _walk(s, start, 600)  # 0.4 s to go, then 0.2 s more
    pose, vel = steps[199]        # half way
    assert pose[:2] == pytest.approx(np.add(start[:2], np.multiply(unit, 0.002)), abs=1e-12)
    assert vel[:2] == pytest.approx(np.multiply(unit, 0.01))
    assert steps[398][1][:2] == pytest.approx(np.multiply(unit, 0.01))  # still walking at 0.399 s
    for pose, vel in steps[400:]:
        assert pose[:2] == pytest.approx(np.add(start[:2], np.multiply(unit, 0.004)), abs=1e-12)
        assert not vel.any() and pose[2:] == pytest.approx(start[2:])
    assert s.done


def test_goto_is_done_on_the_tick_it_arrives():
    g = REGISTRY["goto"](x=0.01, y=0.0, speed=0.01)     # 1 s to go
    _walk(g, (0.0, 0.0, 0.0, 0.0), 999)
    assert not g.done
    g.update(1.0)
    assert g.done


def test_goto_where_it_already_is_is_done_at_once():
    g = REGISTRY["goto"](x=0.01, y=0.02, speed=0.01)
    pose, vel = _walk(g, (0.01, 0.02, 0.0, 0.0), 1)[0]
    assert g.done and not vel.any() and pose[:2] == pytest.approx([0.01, 0.02])


def test_screw_insert_ends_on_its_depth_and_turn_and_holds_done():
    s = REGISTRY["screw_insert"](depth=0.01, turn=0.5, speed=0.005)    # 2 s
    steps = _walk(s, (0.0, 0.0, 0.02, 0.1), 2000)
    pose, vel = steps[-1]
    assert s.done and not vel.any()
    assert pose[2] == pytest.approx(0.01) and pose[3] == pytest.approx(0.6)
    mid_pose, mid_vel = steps[999]                      # half way: half of each
    assert mid_pose[2] == pytest.approx(0.015) and mid_pose[3] == pytest.approx(0.35)
    assert mid_vel[2] == pytest.approx(-0.005) and mid_vel[3] == pytest.approx(0.25)


def test_screw_insert_backs_out_along_the_helix():
    s = REGISTRY["screw_insert"](depth=-0.002, turn=-0.1, speed=0.004)  # 0.5 s
    pose, vel = _walk(s, (0.0, 0.0, 0.0, 0.0), 100)[-1]
    assert vel[2] == pytest.approx(0.004) and vel[3] == pytest.approx(-0.2)
    assert pose[2] == pytest.approx(0.0004)


def test_screw_insert_refuses_a_speed_that_never_arrives():
    for speed in (0.0, -0.001):
        with pytest.raises(ValueError, match="'speed' must be positive"):
            REGISTRY["screw_insert"](depth=0.01, turn=0.1, speed=speed)


def test_wiggle_refuses_an_unknown_parameter_by_name():
    with pytest.raises(TypeError, match="wiggle has no parameter 'amplitud'"):
        Wiggle(REGISTRY["hold"](), AXES, amplitud=0.01, frequency=1.0, zz=1)


@pytest.mark.parametrize("values, got", [
    (dict(amplitude=math.inf, frequency=1.0), "amplitude must be finite and not negative, got inf"),
    (dict(amplitude=0.1, frequency=math.nan), "frequency must be finite and not negative, got nan"),
    (dict(amplitude=-0.1, frequency=1.0), "amplitude must be finite and not negative, got -0.1"),
    (dict(frequency=1.0), "amplitude must be finite and not negative, got None"),   # missing
])
def test_wiggle_refuses_an_amplitude_or_frequency_that_is_not_a_finite_non_negative_number(values, got):
    """Its own check (wiggle's parameters are not Skill parameters): an infinite or NaN
    amplitude would reach the attractor, and through the law the motors."""
    with pytest.raises(ValueError, match=f"^wiggle {got}$"):
        Wiggle(REGISTRY["hold"](), AXES, **values)


def test_wiggle_defaults_to_rz():
    w = Wiggle(REGISTRY["hold"](), AXES, amplitude=0.1, frequency=1.0)
    w.start(np.zeros(4), 0.0)
    pose, vel = w.update(0.25)                         # a quarter period: the peak
    assert pose[3] == pytest.approx(0.1) and pose[:3] == pytest.approx([0, 0, 0])


def test_wiggle_pauses_with_its_skill_and_resumes_in_phase():
    w = Wiggle(REGISTRY["hold"](), AXES, axis="x", amplitude=0.01, frequency=1.0)
    w.start(np.zeros(4), 0.0)
    w.update(0.1)
    w.suspend(0.1)
    w.resume(5.0)                                      # 4.9 s away: no time passed for it
    pose, _ = w.update(5.15)
    assert pose[0] == pytest.approx(0.01 * math.sin(2 * math.pi * 0.25))
