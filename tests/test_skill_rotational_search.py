"""rotational_search: a guarded turn, a swept band, and a band over an x-y rectangle."""

import math

import numpy as np
import pytest

from chamfer.skills import REGISTRY


def run(skill, t1, dt=1e-3):
    return np.array([skill.update(t)[0] for t in np.arange(0.0, t1, dt)])


def test_a_turn_goes_to_its_heading_at_its_rate_and_is_done_there():
    s = REGISTRY["rotational_search"](heading=math.radians(100), rate=math.radians(50))
    s.start(np.array([0.1, 0.2, 0.3, math.radians(40)]), 0.0)
    path = run(s, 2.0)
    assert np.all(path[:, :3] == [0.1, 0.2, 0.3])
    k = int(round(1.2 / 1e-3))  # 60° at 50°/s
    assert math.degrees(path[k - 200, 3]) == pytest.approx(40 + 50 * 1.0, abs=0.1)
    assert math.degrees(path[-1, 3]) == pytest.approx(100, abs=1e-9)
    assert s.done and s.update(3.0)[1][3] == 0.0


def test_a_band_is_swept_within_its_edges_then_done():
    s = REGISTRY["rotational_search"](heading=0.0, amplitude=math.radians(15), rate=math.radians(60), sweeps=2)
    s.start(np.zeros(4), 0.0)
    path = np.degrees(run(s, 3.0)[:, 3])
    assert path.min() == pytest.approx(-15, abs=0.1) and path.max() == pytest.approx(15, abs=0.1)
    # slew 15° (0.25 s) then two sweeps of 60° (2 s): done at 2.25 s
    t = 0.0
    s2 = REGISTRY["rotational_search"](heading=0.0, amplitude=math.radians(15), rate=math.radians(60), sweeps=2)
    s2.start(np.zeros(4), 0.0)
    while not s2.done:
        s2.update(t)
        t += 1e-3
    assert t == pytest.approx(2.25, abs=2e-3)


def test_a_band_over_the_rectangle_suspends_and_resumes_where_it_was():
    kw = dict(heading=0.0, amplitude=math.radians(10), rate=math.radians(90), step=0.004, speed=0.008,
              max_half_side=0.006)
    a = REGISTRY["rotational_search"](**kw)
    a.start(np.zeros(4), 0.0)
    whole = run(a, 7.0)
    rect = REGISTRY["rect_search"](step=0.004, speed=0.008, max_half_side=0.006)
    rect.start(np.zeros(4), 0.0)
    slew = int(round(10 / 90 / 1e-3))  # x-y wait for the key to reach the band's edge
    assert np.all(whole[:slew, :3] == 0.0)
    assert np.allclose(whole[slew:, :3], run(rect, 7.0 - slew * 1e-3)[:, :3], atol=1e-5)
    assert a.done and rect.done
    assert np.degrees(np.abs(whole[:, 3])).max() == pytest.approx(10, abs=0.1)
    b = REGISTRY["rotational_search"](**kw)
    b.start(np.zeros(4), 0.0)
    b.update(1.0)
    b.suspend(1.0)
    b.resume(5.0)  # four seconds away: the attractor picks up where it was
    assert np.allclose(b.update(5.5)[0], a.update(1.5)[0])


def test_once_the_rectangle_is_done_the_key_stays_where_it_was():
    """The x-y search ends the skill; rz holds the angle it had then, and the attractor
    is still, however long the state goes on."""
    s = REGISTRY["rotational_search"](heading=0.0, amplitude=math.radians(10), rate=math.radians(90),
                                      step=0.004, speed=0.02, max_half_side=0.004)
    s.start(np.zeros(4), 0.0)
    t = 0.0
    while not s.done:
        t += 1e-3
        pose, _ = s.update(t)
    for later in (t + 0.05, t + 0.1234, t + 3.0):
        p, v = s.update(later)
        assert np.array_equal(p, pose) and not v.any()


def test_the_rectangle_starts_where_the_key_reaches_the_band():
    """A band half a turn away: the peg stays over the spiral's start (often the hole,
    after a recentre) until the key is there, not already 4 mm off when it arrives."""
    s = REGISTRY["rotational_search"](heading=math.pi, amplitude=math.radians(12), rate=math.radians(90),
                                      step=0.004, speed=0.008, max_half_side=0.01)
    s.start(np.array([0.002, 0.003, 0.0, 0.0]), 0.0)
    path = run(s, 3.0)
    reached = int(np.argmax(np.degrees(path[:, 3]) >= 180 - 12 - 1e-9))
    assert reached == pytest.approx(168 / 90 / 1e-3, abs=2)
    assert np.allclose(path[:reached, :2], [0.002, 0.003])
    assert np.hypot(*(path[reached + 500, :2] - [0.002, 0.003])) > 0.003  # then it walks


def test_a_band_entered_from_above_starts_at_its_upper_edge():
    """From 40° (the tool off the task's x-y origin) into the ±15° band about 0°: the key
    turns down to the nearer edge, +15°, at its rate, then sweeps down from there."""
    s = REGISTRY["rotational_search"](heading=0.0, amplitude=math.radians(15), rate=math.radians(60), sweeps=1)
    s.start(np.array([0.1, -0.3, 0.3, math.radians(40)]), 0.0)
    path = np.degrees(run(s, 1.2)[:, 3])
    k = int(round(25 / 60 / 1e-3))   # 25° at 60°/s
    assert path[k // 2] == pytest.approx(40 - 12.5, abs=0.1)
    assert path[k] == pytest.approx(15, abs=0.1)
    assert path[k + 100] == pytest.approx(15 - 6, abs=0.1)   # and on down


def test_a_heading_held_during_an_x_y_search_has_no_angular_velocity():
    """amplitude 0 with an x-y search: once the turn reaches the heading, rz stays there
    while the rectangle grows, and its velocity is 0 (the finite difference of a constant)."""
    s = REGISTRY["rotational_search"](heading=math.radians(10), rate=math.radians(50),
                                      max_half_side=0.004, step=0.002, speed=0.01)
    s.start(np.zeros(4), 0.0)
    out = [s.update(t) for t in np.arange(0.0, 1.0, 1e-3)]   # the turn takes 0.2 s
    assert not s.done
    rz = np.array([p[3] for p, _ in out[300:]])
    w = np.array([v[3] for _, v in out[300:]])
    assert np.all(rz == math.radians(10)) and np.all(w == 0.0)
    assert np.ptp([p[0] for p, _ in out[300:]]) > 0.001          # the x-y search moves meanwhile
