"""twist_spiral: the forward clutch's x-y spiral with the flange turning limit to limit."""

import math
import warnings

import numpy as np
import pytest

from chamfer.skills import REGISTRY


def twist(**kw):
    params = dict(clearance=0.00023, speed=0.02, max_radius=0.002, turn_speed=2.0,
                  rz_min=-1.0, rz_max=2.0) | kw
    return REGISTRY["twist_spiral"](**params)


def run(s, t_end, dt=0.001):
    out = []
    for t in np.arange(0.0, t_end, dt):
        p, v = s.update(float(t))
        out.append((float(t), p.copy(), v.copy(), s.done))
    return out


def test_turns_to_the_farther_limit_first_and_reverses_at_each():
    s = twist()
    s.start(np.array([0.0, 0.0, 0.01, 0.8]), 0.0)   # 1.8 rad from rz_min, 1.2 from rz_max
    trace = run(s, 3.5)
    rz = np.array([p[3] for _, p, _, _ in trace])
    wz = np.array([v[3] for _, _, v, _ in trace])
    assert wz[0] == -2.0 and rz[1] < rz[0]                   # towards rz_min
    assert rz.min() == pytest.approx(-1.0, abs=2e-3) and rz.max() == pytest.approx(2.0, abs=2e-3)
    assert np.all((rz >= -1.0 - 1e-9) & (rz <= 2.0 + 1e-9))
    flips = np.flatnonzero(np.diff(np.sign(wz)))
    assert len(flips) == 2                                    # at -1 (t 0.9 s), at 2 (t 2.4 s)
    assert [trace[i][0] for i in flips] == pytest.approx([0.9, 2.4], abs=2e-3)
    # the other way round when the far limit is the upper one
    s = twist()
    s.start(np.array([0.0, 0.0, 0.0, -0.5]), 0.0)
    assert s.update(0.0)[1][3] == 2.0


def test_done_after_max_reversals_and_a_twist_alone_holds_x_y():
    s = twist(max_radius=0.0, max_reversals=2)
    s.start(np.array([0.0012, -0.0004, 0.0, 0.5]), 0.0)
    trace = run(s, 4.0)
    done_at = next(t for t, _, _, done in trace if done)
    assert done_at == pytest.approx(0.75 + 1.5, abs=2e-3)     # 1.5 rad to a limit, then 3 rad
    assert all(np.allclose(p[:3], [0.0012, -0.0004, 0.0]) and np.allclose(v[:3], 0) for _, p, v, _ in trace)


def test_done_at_the_first_reversal_with_max_reversals_1():
    s = twist(max_radius=0.0, max_reversals=1)
    s.start(np.array([0.0, 0.0, 0.0, 0.5]), 0.0)
    done_at = next(t for t, _, _, done in run(s, 2.0) if done)
    assert done_at == pytest.approx(0.75, abs=2e-3)             # 1.5 rad to the first limit


def test_reversals_are_counted_from_the_start_when_it_turns_down_first():
    """From near rz_max the turn starts falling (the unfolded coordinate past one span):
    the reversals still count from zero, at rz_min after 2.5 rad and at rz_max 3 rad on."""
    s = twist(max_radius=0.0, max_reversals=2)
    s.start(np.array([0.0, 0.0, 0.0, 1.5]), 0.0)
    trace = run(s, 4.0)
    assert trace[0][2][3] == -2.0                                # towards rz_min
    done_at = next(t for t, _, _, done in trace if done)
    assert done_at == pytest.approx(1.25 + 1.5, abs=2e-3)


def test_spiral_about_the_given_centre_after_a_lead_in():
    s = twist(x=0.0, y=0.0, turn_speed=0.0, max_rate=1000.0)
    s.start(np.array([0.0006, 0.0008, 0.0, 0.0]), 0.0)       # 1 mm from the centre
    trace = run(s, 3.0)
    xy = np.array([p[:2] for _, p, _, _ in trace])
    k = 50                                                    # 1 mm at 20 mm/s: 50 ms
    assert np.linalg.norm(xy[k]) < 1e-5                       # at the centre
    assert np.allclose(xy[25], [0.0003, 0.0004], atol=1e-6)   # on the way there, straight
    assert trace[25][2][:2] == pytest.approx([-0.6 * 0.02, -0.8 * 0.02], rel=1e-12)   # at its speed
    r = np.linalg.norm(xy[k:], axis=1)
    assert np.all(np.diff(r) > -1e-9)                         # then winds outward
    # every point of the disc lies within pitch / 2 of the path (pitch 1.5 x clearance)
    done_at = next(i for i, (_, _, _, done) in enumerate(trace) if done)
    path = xy[k:done_at]
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.0018, 0.0018, size=(300, 2))
    pts = pts[np.linalg.norm(pts, axis=1) < 0.0018]
    gap = max(np.min(np.linalg.norm(path - q, axis=1)) for q in pts)
    assert gap <= 0.75 * 0.00023 + 2e-5
    assert all(p[3] == 0.0 for _, p, _, _ in trace)           # turn_speed 0: no turn


def test_the_spiral_winds_about_a_centre_off_both_axes():
    """x and y of the centre each on their own axis: the path's points stay within the
    spiral's reach of (x, y), and its farthest excursion from it lies on every side."""
    s = twist(x=0.0012, y=-0.0007, turn_speed=0.0)
    s.start(np.array([0.0012, -0.0007, 0.0, 0.0]), 0.0)      # at the centre: no lead-in
    xy = np.array([p[:2] for _, p, _, _ in run(s, 2.0)]) - [0.0012, -0.0007]
    assert np.linalg.norm(xy, axis=1).max() <= 0.002 + 1e-9
    assert xy[:, 0].min() < -0.0005 and xy[:, 0].max() > 0.0005
    assert xy[:, 1].min() < -0.0005 and xy[:, 1].max() > 0.0005


def test_a_start_at_the_centre_computes_no_lead_in_direction():
    """With no lead-in (the start is the centre) there is no direction to walk it in:
    no 0/0, no NaN kept in the skill, no warning from numpy."""
    s = twist(x=0.0012, y=-0.0007)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s.start(np.array([0.0012, -0.0007, 0.0, 0.0]), 0.0)
        s.update(0.001)
    assert np.all(np.isfinite(s.lead_dir))


def test_angular_rate_near_the_centre_is_limited():
    fast = twist(x=0.0, y=0.0, turn_speed=0.0, max_rate=1000.0)
    slow = twist(x=0.0, y=0.0, turn_speed=0.0, max_rate=10.0)
    for s in (fast, slow):
        s.start(np.zeros(4), 0.0)
    tf, ts = run(fast, 1.0), run(slow, 1.0)

    def angle_rate(trace):
        a = np.unwrap([math.atan2(p[1], p[0]) for _, p, _, _ in trace[20:300]])
        return np.max(np.abs(np.diff(a))) / 0.001

    assert angle_rate(tf) > 40.0
    assert angle_rate(ts) < 10.5
    # the velocity it reports is the derivative of its pose
    xy = np.array([p[:2] for _, p, _, _ in ts])
    v = np.array([v[:2] for _, _, v, _ in ts])
    assert np.allclose(np.diff(xy, axis=0)[200:800] / 0.001, v[200:800], atol=2e-4)


def test_suspended_twist_resumes_where_it_was():
    s = twist()
    s.start(np.array([0.0, 0.0, 0.0, 0.0]), 0.0)
    run(s, 0.5)
    p_before, _ = s.update(0.5)
    s.suspend(0.5)
    s.resume(10.0)
    p_after, _ = s.update(10.0)
    assert np.allclose(p_before, p_after)


def test_bad_limits_are_refused():
    s = twist(rz_min=1.0, rz_max=1.0)
    with pytest.raises(ValueError, match=r"^twist_spiral needs rz_max > rz_min$"):
        s.start(np.zeros(4), 0.0)
