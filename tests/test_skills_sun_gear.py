"""The sun gear's skills (004 §4.4): the +1 / -2 pitch hunt and the screw insertion."""

import math

import numpy as np
import pytest

from chamfer.skills import REGISTRY

PITCH = math.radians(24.0)
SPEED = math.radians(30.0)


def hunt(**kw):
    return REGISTRY["gear_hunt"](**(dict(pitch=PITCH, speed=SPEED) | kw))


def rz_path(skill, t0, t1, dt=1e-3):
    out = [skill.update(t) for t in np.arange(t0, t1, dt)]
    return np.array([p[3] for p, _ in out]), np.array([v[3] for _, v in out])


def test_hunt_turns_one_pitch_forward_then_two_back_and_drifts_one_back_per_cycle():
    s = hunt()
    s.start(np.array([0.1, 0.2, 0.003, 0.5]), 0.0)
    cycle = 3 * PITCH / SPEED
    rz, w = rz_path(s, 0.0, 2 * cycle)
    rz -= 0.5
    assert rz.max() == pytest.approx(PITCH, abs=1e-3)            # first stroke: +1 pitch
    k = int(round(cycle / 1e-3)) - 1
    assert rz[k] == pytest.approx(-PITCH, abs=2e-3)              # after a cycle: -1 net
    assert rz.min() == pytest.approx(-2 * PITCH, abs=2e-3)       # second cycle: 0 to -2
    assert set(np.unique(np.round(w / SPEED, 6))) == {-1.0, 1.0}  # constant speed, both ways
    p, _ = s.update(1.0)
    assert tuple(p[:3]) == (0.1, 0.2, 0.003)                     # the other axes hold


def test_hunt_is_done_at_the_flange_limit_and_holds_there():
    s = hunt(max_turn=math.radians(60.0))
    s.start(np.zeros(4), 0.0)
    t = 0.0
    while not s.done and t < 60:
        t += 1e-3
        pose, vel = s.update(t)
    assert s.done and t < 60
    assert pose[3] == pytest.approx(-math.radians(60.0)) and vel[3] == 0.0


def test_suspended_hunt_resumes_where_it_was():
    s = hunt()
    s.start(np.zeros(4), 0.0)
    before = s.update(1.3)[0]
    s.suspend(1.3)
    s.resume(7.0)
    assert np.allclose(s.update(7.0)[0], before)


def test_hunt_rejects_a_zero_pitch():
    with pytest.raises(ValueError):
        hunt(pitch=0.0).start(np.zeros(4), 0.0)


def test_screw_insert_descends_and_turns_in_proportion_then_holds():
    s = REGISTRY["screw_insert"](depth=0.010, turn=math.radians(8.0), speed=0.005)
    s.start(np.array([0.0, 0.0, 0.001, 0.2]), 0.0)
    pose, vel = s.update(1.0)                                     # half way
    assert pose[2] == pytest.approx(0.001 - 0.005)
    assert pose[3] == pytest.approx(0.2 + math.radians(4.0))
    assert vel[2] == pytest.approx(-0.005) and vel[3] == pytest.approx(math.radians(8.0) / 2.0)
    assert not s.done
    pose, vel = s.update(2.5)
    assert s.done and pose[2] == pytest.approx(-0.009) and not vel.any()


def test_screw_insert_backs_out_along_the_helix():
    s = REGISTRY["screw_insert"](depth=-0.0015, turn=-math.radians(1.2), speed=0.005)
    s.start(np.zeros(4), 0.0)
    pose, vel = s.update(0.1)
    assert vel[2] > 0 and vel[3] < 0 and pose[2] > 0 and pose[3] < 0
