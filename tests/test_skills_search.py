"""The search patterns (raster, rect_search, lissajous, circle, spiral's modes) and wiggle: velocity
against the finite difference of the position, coverage of their area, done, suspend
and resume, bounded work per tick."""

import functools
import math

import numpy as np
import pytest

from chamfer.skills import MODIFIERS, REGISTRY, search_arithmetic

ORIGIN = np.array([0.1, -0.2, 0.3, 0.4])
DT = 1e-3

CASES = {
    "raster": ("raster", dict(width=0.02, height=0.012, step=0.003, speed=0.015)),
    "raster_one_row_step": ("raster", dict(width=0.01, height=0.004, step=0.004, speed=0.02)),
    # seven legs' pairs: far enough that the closed form's pair index m is past its first few
    "rect_search": ("rect_search", dict(step=0.003, max_half_side=0.01, speed=0.015)),
    "lissajous": ("lissajous", dict(amplitude_x=0.01, amplitude_y=0.008, freq_x=0.3, freq_y=0.33,
                                    cycles=10.0)),
    "lissajous_phase": ("lissajous", dict(amplitude_x=0.01, amplitude_y=0.008, freq_x=0.3, freq_y=0.33,
                                          phase=1.2, cycles=10.0)),
    "circles": ("circle", dict(pattern="circles", step=0.003, max_radius=0.01, speed=0.015)),
    "hexagon": ("circle", dict(pattern="hexagon", step=0.003, max_radius=0.01, speed=0.015)),
    "spiral_in": ("spiral", dict(clearance=0.002, max_radius=0.01, speed=0.015, direction="in")),
    "spiral_rate": ("spiral", dict(clearance=0.002, max_radius=0.01, angular_rate=2.0)),
    "spiral_rate_in": ("spiral", dict(clearance=0.002, max_radius=0.01, angular_rate=2.0, direction="in")),
}
# (half-width x, half-width y, largest allowed distance from the path) of the area each covers
AREAS = {
    "raster": (0.01, 0.006, 0.0015), "raster_one_row_step": (0.005, 0.002, 0.00205),
    # its square to two steps out; the cell beside the start, walked on two sides only,
    # is the exception to step/2: its farthest point is step √2/(1 + √2) away
    "rect_search": (0.006, 0.006, 0.003 * math.sqrt(2) / (1 + math.sqrt(2)) + 1e-9),
    "lissajous": (0.01, 0.008, 1.1 * 0.01 / 10), "lissajous_phase": (0.01, 0.008, 2.1 * 0.01 / 10),
    "circles": (0.007, 0.007, 0.0015), "hexagon": (0.007, 0.007, 0.0015),
    # a spiral's last turn covers its disc out to max_radius - pitch/2
    "spiral_in": (0.006, 0.006, 0.0015), "spiral_rate": (0.006, 0.006, 0.0015),
    "spiral_rate_in": (0.006, 0.006, 0.0015),
}


def walk(name, params, t_max=200.0, origin=ORIGIN):
    sk = REGISTRY[name](**params)
    sk.start(origin, 0.0)
    poses, vels, t = [], [], 0.0
    while not sk.done and t < t_max:
        p, v = sk.update(t)
        poses.append(p.copy())
        vels.append(v.copy())
        t += DT
    return sk, np.array(poses), np.array(vels)


@functools.cache
def walked(case):
    """``walk`` of a case, once for the three tests that read it: whether it ended, its
    poses and velocities, read-only (a test that wrote into them would change the others')."""
    sk, P, V = walk(*CASES[case])
    P.flags.writeable = V.flags.writeable = False
    return sk.done, P, V


@pytest.mark.parametrize("case", CASES)
def test_velocity_is_the_derivative_of_the_position(case):
    done, P, V = walked(case)
    assert done, f"{case} never done"
    fd = (P[2:] - P[:-2]) / (2 * DT)  # central difference, at the samples 1..n-2
    err = np.abs(fd - V[1:-1]).max(axis=1)
    scale = np.abs(V).max()
    # corners (raster, hexagon, lead-ins) make isolated ticks differ; everywhere else they agree
    assert np.mean(err > 1e-3 * scale) < 0.005, f"{case}: velocity disagrees on {np.mean(err > 1e-3 * scale):.1%}"
    assert np.median(err) < 1e-4 * scale
    assert np.all(P[:, 2:] == ORIGIN[2:]), "only x and y move"


@pytest.mark.parametrize("case", CASES)
def test_the_attractor_never_jumps(case):
    _, P, V = walked(case)
    step = np.linalg.norm(np.diff(P[:, :2], axis=0), axis=1)
    assert np.linalg.norm(P[0, :2] - ORIGIN[:2]) < 1e-12, "starts where the skill starts"
    assert step.max() <= 1.01 * np.linalg.norm(V[:, :2], axis=1).max() * DT + 1e-12


@pytest.mark.parametrize("case", CASES)
def test_every_point_of_the_area_lies_near_the_path(case):
    _, P, _ = walked(case)
    hx, hy, within = AREAS[case]
    path = P[::5, :2] - ORIGIN[:2]
    grid = np.stack(np.meshgrid(np.linspace(-hx, hx, 31), np.linspace(-hy, hy, 31)), -1).reshape(-1, 2)
    # each grid point's distance to its nearest path sample, 31 grid points at a time
    d = np.sqrt(np.concatenate([((path[None] - g[:, None]) ** 2).sum(axis=2).min(axis=1)
                                for g in np.split(grid, 31)]))
    assert d.max() < within, f"{case}: a point {d.max() * 1e3:.2f} mm from the path"


@pytest.mark.parametrize("case", ["raster", "lissajous_phase", "hexagon", "spiral_in", "spiral_rate"])
def test_suspended_search_resumes_where_it_was(case):
    name, params = CASES[case]
    sk = REGISTRY[name](**params)
    sk.start(ORIGIN, 0.0)
    for t in np.arange(0.0, 3.0, DT):
        sk.update(t)
    before = sk.update(3.0)[0]
    sk.suspend(3.0)
    sk.resume(10.0)
    assert np.allclose(sk.update(10.0)[0], before)
    for t in np.arange(10.0, 10.5, DT):
        sk.update(t)
    assert np.allclose(sk.update(10.5)[0], _at(name, params, 3.5), atol=1e-9)


def _at(name, params, t_end):
    sk = REGISTRY[name](**params)
    sk.start(ORIGIN, 0.0)
    for t in np.arange(0.0, t_end, DT):
        sk.update(t)
    return sk.update(t_end)[0]


def test_rect_search_just_before_a_corner_is_still_on_the_leg_it_ends():
    """The closed form's pair index from a square root that rounds up at arc lengths
    just short of a pair's start (u = m(m+1), legs of m steps): the point is the corner,
    the direction still the ending leg's (x legs +, y legs alternating), not the next's."""
    step = 0.002
    sk = REGISTRY["rect_search"](step=step, max_half_side=1.0, speed=0.01)
    sk.start(ORIGIN, 0.0)
    for m in range(1, 40):
        s = m * (m + 1.0) * step
        while s / step >= m * (m + 1.0):  # the longest arc length the skill reads as short of it
            s = math.nextafter(s, 0.0)
        x, y, ux, uy = sk.point(s)
        c = (m + 1) // 2 if m % 2 else -(m // 2)  # the corner pair m starts from, in steps
        assert (x, y) == pytest.approx((ORIGIN[0] + c * step, ORIGIN[1] + c * step), abs=1e-12)
        assert (ux, uy) == (0.0, 1.0 if m % 2 else -1.0), f"pair {m}"


def test_raster_rows_are_evenly_spaced_within_step_and_it_ends_on_the_far_edge():
    _, P, _ = walk("raster", dict(width=0.02, height=0.01, step=0.003, speed=0.02))
    ys = np.unique(np.round(P[:, 1] - ORIGIN[1], 9)[np.abs(np.diff(P[:, 0], prepend=0)) > 1e-6])
    rows = ys[np.isin(np.round(ys, 6), np.round(np.linspace(-0.005, 0.005, 5), 6))]
    assert len(rows) >= 5  # 10 mm at most 3 mm apart: 5 rows, 2.5 mm apart
    assert P[-1, 1] - ORIGIN[1] == pytest.approx(0.005)
    # done at the last row's end (the fifth runs +x), never past the rectangle's sides
    assert P[-1, 0] - ORIGIN[0] == pytest.approx(0.01)
    assert np.abs(P[:, 0] - ORIGIN[0]).max() <= 0.01 + 1e-12
    assert np.abs(P[:, 1] - ORIGIN[1]).max() <= 0.005 + 1e-12


def test_spiral_defaults_are_unchanged():
    # the default spiral (out, constant speed) is today's: same attractor on every tick
    a = REGISTRY["spiral"](clearance=0.0035, speed=0.015, max_radius=0.023)
    b = REGISTRY["spiral"](clearance=0.0035, speed=0.015, max_radius=0.023, direction="out", angular_rate=0.0)
    a.start(ORIGIN, 0.0)
    b.start(ORIGIN, 0.0)
    for t in np.arange(0.0, 2.0, DT):
        pa, va = a.update(t)
        pb, vb = b.update(t)
        assert np.array_equal(pa, pb) and np.array_equal(va, vb)


def test_spiral_in_reaches_the_outer_end_first_and_is_done_at_the_centre():
    sk, P, _ = walk("spiral", dict(clearance=0.002, max_radius=0.01, speed=0.015, direction="in"))
    r = np.hypot(*(P[:, :2] - ORIGIN[:2]).T)
    assert r.max() == pytest.approx(0.01, abs=2e-5)
    k = int(np.argmax(r))
    assert np.all(np.diff(r[k:][::50]) <= 1e-9), "winds inwards"
    assert r[-1] < 1e-4 and sk.done


def test_constant_angular_rate_spiral_turns_at_its_rate():
    _, P, _ = walk("spiral", dict(clearance=0.002, max_radius=0.01, angular_rate=2.0))
    theta = np.unwrap(np.arctan2(*(P[100:, :2] - ORIGIN[:2]).T[::-1]))
    assert np.median(np.diff(theta)) / DT == pytest.approx(2.0, rel=1e-3)


@pytest.mark.parametrize("pattern", ["circles", "hexagon"])
def test_a_ring_is_found_in_closed_form_late_in_a_search_too(pattern):
    # the quadratic's root, then at most a rounding correction: no walk over the rings
    sk = REGISTRY["circle"](pattern=pattern, step=0.001, max_radius=0.1, speed=0.5)
    sk.start(ORIGIN, 0.0)
    calls = []
    before = sk._before
    sk._before = lambda k: calls.append(k) or before(k)
    for t in (0.5, 10.0, 60.0):
        calls.clear()
        sk.update(t)
        assert len(calls) <= 4, f"{len(calls)} ring evaluations at t = {t}"
    assert not sk.done


@pytest.mark.parametrize("pattern", ["circles", "hexagon"])
def test_a_ring_s_closed_form_root_is_exact_inside_every_ring(pattern):
    """Inside a ring (away from its ends, where rounding may put the root one ring off)
    the quadratic's root is that ring: the guard checks it, twice, and takes no step.
    A root off by a ring that the guard puts right would cost a tick more work, and one
    off by more than its four steps would walk the wrong ring."""
    sk = REGISTRY["circle"](pattern=pattern, step=0.001, max_radius=0.1, speed=0.5)
    sk.start(ORIGIN, 0.0)
    calls = []
    before = sk._before
    sk._before = lambda k: calls.append(k) or before(k)
    for k in range(1, sk.rings + 1):
        lo, hi = before(k), before(k + 1)
        for frac in (0.01, 0.25, 0.5, 0.75, 0.99):
            calls.clear()
            assert sk._ring(lo + frac * (hi - lo)) == k
            assert len(calls) <= 2, f"ring {k} at {frac}: the guard stepped ({calls})"


@pytest.mark.parametrize("pattern", ["circles", "hexagon"])
def test_a_ring_starts_at_its_own_arc_length_not_a_float_before(pattern):
    """At each ring's first arc length the ring is that ring, and one float before it
    the one inside: there the quadratic's root rounds to either side, and the guard
    steps it back (down from above, up from below)."""
    sk = REGISTRY["circle"](pattern=pattern, step=0.001, max_radius=0.1, speed=0.5)
    sk.start(ORIGIN, 0.0)
    for k in range(2, sk.rings + 1):
        u = sk._before(k)
        assert (sk._ring(math.nextafter(u, -math.inf)), sk._ring(u)) == (k - 1, k), f"ring {k}"


@pytest.mark.parametrize("pattern", ["circles", "hexagon"])
@pytest.mark.parametrize("rings", [1, 2, 3, 5, 8])
def test_a_disc_reaching_exactly_a_ring_s_cover_needs_that_many_rings(pattern, rings):
    """max_radius exactly the cover of ring n (n steps; a hexagon's: step/2 past its
    n-th apothem) is searched by n rings, not n + 1 (the rounding of the exact ratio
    is not counted as a ring more)."""
    step = 0.003
    apothem = 0.5 * (1 + math.sqrt(3) / 2) * step
    reach = rings * step if pattern == "circles" else step / 2 + rings * apothem
    sk = REGISTRY["circle"](pattern=pattern, step=step, max_radius=reach)
    sk.start(ORIGIN, 0.0)
    assert sk.rings == rings


def test_a_raster_s_lead_in_runs_at_its_speed_to_the_first_corner():
    """From the centre to the corner (-w/2, -h/2), half the diagonal long, at ``speed``."""
    w, h, v = 0.02, 0.012, 0.015
    sk = REGISTRY["raster"](width=w, height=h, step=0.003, speed=v)
    sk.start(ORIGIN, 0.0)
    _, vel = sk.update(0.1)
    assert np.linalg.norm(vel[:2]) == pytest.approx(v, rel=1e-12)
    pose, _ = sk.update(math.hypot(w, h) / 2 / v)
    assert pose[:2] == pytest.approx(ORIGIN[:2] - [w / 2, h / 2], abs=1e-12)


def test_a_lissajous_without_a_lead_in_starts_on_the_figure():
    """φ = 0: the figure starts where the skill does, so there is no lead-in and the
    first tick's velocity is already the figure's, (A ω_x, B ω_y)."""
    sk = REGISTRY["lissajous"](amplitude_x=0.01, amplitude_y=0.008, freq_x=0.3, freq_y=0.33)
    sk.start(ORIGIN, 0.0)
    pose, vel = sk.update(0.0)
    assert np.array_equal(pose, ORIGIN)
    assert vel[:2] == pytest.approx([0.01 * 2 * math.pi * 0.3, 0.008 * 2 * math.pi * 0.33], rel=1e-12)


def test_theta_at_from_a_cold_start_inverts_the_arc_length_where_a_spiral_makes_one():
    """theta_at without a last θ (0) guesses θ from the spiral's small-angle arc length
    a θ²/2, then takes three Newton steps: at an outward spiral's second tick (s = v dt)
    and at an inward spiral's outer end (s its whole length, the first point after the
    move out) the result is the arc length's inverse to rounding."""
    from chamfer.skills.spiral import _arc_length, theta_at

    a = 0.003 / (2 * math.pi)
    for s in (0.01 * DT, _arc_length(a, 0.01 / a), _arc_length(a, 0.02 / a)):
        assert _arc_length(a, theta_at(a, 0.0, s)) == pytest.approx(s, rel=1e-12)


@pytest.mark.parametrize("warm", [0.005444, 0.05, 0.144, 0.158, 0.3])
def test_theta_at_the_centre_is_zero_from_any_warm_start(warm):
    """Newton on the convex arc length approaches θ = 0 from above, but its step's
    rounding near 0 can land just below it; theta_at clamps there, so θ is never
    negative and at arc length 0 is 0 (to rounding) whatever θ it started from."""
    from chamfer.skills.spiral import theta_at

    th = theta_at(0.003 / (2 * math.pi), warm, 0.0)
    assert 0.0 <= th < 1e-15


def test_wiggle_adds_a_sinusoid_on_its_axis_and_keeps_the_skill_s_state():
    axes = ("x", "y", "z", "rz")
    inner = REGISTRY["press"](axis="z", force=-20.0)
    w = MODIFIERS["wiggle"](inner, axes, axis="rz", amplitude=math.radians(2), frequency=3.0)
    w.start(ORIGIN, 0.0)
    assert w.axis_forces() == {"z": -20.0} and w.started and not w.done
    P, V = zip(*[(p.copy(), v.copy()) for p, v in (w.update(t) for t in np.arange(0, 1, DT))])
    P, V = np.array(P), np.array(V)
    assert np.allclose(P[:, :3], ORIGIN[:3])
    assert P[0, 3] == ORIGIN[3]  # starts at zero offset: no jump
    assert np.abs(P[:, 3] - ORIGIN[3]).max() == pytest.approx(math.radians(2), rel=1e-3)
    fd = (P[2:, 3] - P[:-2, 3]) / (2 * DT)
    assert np.allclose(fd, V[1:-1, 3], atol=1e-4 * np.abs(V[:, 3]).max())
    assert np.array_equal(inner.origin, ORIGIN), "the wrapped skill's own arrays are not touched"
    w.suspend(1.0)
    w.resume(5.0)  # in phase after the pause
    assert w.update(5.0)[0][3] == pytest.approx(ORIGIN[3] + math.radians(2) * math.sin(2 * math.pi * 3.0 * 1.0))


def test_wiggle_passes_done_through():
    inner = REGISTRY["raster"](width=0.002, height=0.002, step=0.002, speed=0.05)
    w = MODIFIERS["wiggle"](inner, ("x", "y", "z", "rz"), axis="x", amplitude=0.0005, frequency=2.0)
    w.start(ORIGIN, 0.0)
    t = 0.0
    while not w.done and t < 5:
        w.update(t)
        t += DT
    assert w.done and inner.done


@pytest.mark.parametrize("name,params,match", [
    ("raster", dict(width=0.0, height=0.01, step=0.002), "positive"),
    ("circle", dict(step=-0.001, max_radius=0.01), "positive"),
    ("lissajous", dict(amplitude_x=0.01, amplitude_y=0.01, freq_x=0.0), "positive"),
    ("lissajous", dict(amplitude_x=0.0, amplitude_y=0.0),
     "^lissajous amplitudes must not be negative, and one must be positive$"),
])
def test_degenerate_patterns_are_refused_on_start(name, params, match):
    with pytest.raises(ValueError, match=match):  # by the Param declaration, when made
        REGISTRY[name](**params).start(ORIGIN, 0.0)


@pytest.mark.parametrize("ax, ay", [(0.01, 0.0), (0.0, 0.01)])
def test_a_lissajous_on_one_axis_is_a_line(ax, ay):
    """One amplitude zero is allowed (the other positive): a back-and-forth on one axis."""
    sk, P, _ = walk("lissajous", dict(amplitude_x=ax, amplitude_y=ay, cycles=1.0))
    assert sk.done
    assert np.ptp(P[:, 0]) == pytest.approx(2 * ax, abs=1e-6) and np.ptp(P[:, 1]) == pytest.approx(2 * ay, abs=1e-6)


def test_a_wiggle_on_an_axis_the_task_has_not_is_refused_by_name():
    with pytest.raises(ValueError, match="wiggle axis 'ry' is not a task axis \\(x, y, z, rz\\)"):
        MODIFIERS["wiggle"](REGISTRY["press"](axis="z", force=-5.0), ("x", "y", "z", "rz"),
                            axis="ry", amplitude=0.01, frequency=1.0)


# ----------------------------------------------------------------- in a task file
from pathlib import Path  # noqa: E402

from chamfer.automata import Executor, TaskError, compile_task  # noqa: E402
from chamfer.automata.jsonschema import task_schema  # noqa: E402
from chamfer.automata.loader import load_task_text  # noqa: E402
from chamfer.signal_stage import SignalStage  # noqa: E402

HEAD = (Path(__file__).parent / "data" / "minimal.yaml").read_text().split("variables:")[0]
AXES = ("x", "y", "z", "rz")


def _task(states: str, templates: str = ""):
    return load_task_text(HEAD + "variables: {amp: 1 deg}\ndetectors:\n  contact: {signal: fz, above: 8 N}\n"
                          + templates + "initial: s\nstates:\n" + states
                          + "  accept: {final: true}\n  fault: {final: true}\n", "t.yaml")


def _attractors(task, seconds):
    ex = Executor(compile_task(task), AXES)
    sb = SignalStage(AXES)
    pose = np.zeros(4)
    ex.start(sb.update(0.0, pose, np.zeros(4), [0.0] * 6), pose)
    out = []
    for k in range(1, int(seconds / DT) + 1):
        b = ex.tick(sb.update(k * DT, pose, np.zeros(4), [0.0] * 6), pose)
        out.append((b.attractor.copy(), b.force.copy(), b.force_axis.copy()))
    return ex, out


def test_wiggle_inside_a_behaviour_wiggles_the_skill_s_attractor():
    t = _task("  s:\n    behaviour:\n      skill: press\n      params: {axis: z, force: -20 N}\n"
              "      wiggle: {axis: rz, amplitude: amp * 2, frequency: 3 Hz}\n"
              "    transitions: [{on: contact, to: accept}]\n")
    ex, out = _attractors(t, 1.0)
    rz = np.array([a[3] for a, _, _ in out])
    assert np.abs(rz).max() == pytest.approx(math.radians(2), rel=1e-3)  # the expression, on entry
    assert out[-1][1][2] == -20.0 and out[-1][2][2], "the press's force still applies"
    assert np.all(np.array([a[:3] for a, _, _ in out]) == 0.0)


def test_wiggle_without_a_skill_wiggles_about_the_entry_pose_and_merges_from_a_template():
    t = _task("  s:\n    behaviour: {use: jiggle, wiggle: {amplitude: 0.5 mm}}\n"
              "    transitions: [{on: contact, to: accept}]\n",
              "behaviours:\n  jiggle: {wiggle: {axis: x, amplitude: 1 mm, frequency: 2 Hz}}\n")
    _, out = _attractors(t, 1.0)
    x = np.array([a[0] for a, _, _ in out])
    assert np.abs(x).max() == pytest.approx(0.0005, rel=1e-3)


def test_wiggle_params_are_read_with_their_units():
    t = _task("  s:\n    behaviour:\n      skill: raster\n      params: {width: 10 mm, height: 10 mm, step: 2 mm}\n"
              "      wiggle: {axis: rz, amplitude: 1 deg, frequency: 1 Hz}\n"
              "    transitions: [{on: contact, to: accept}, {on: done, to: fault}]\n")
    assert t.states["s"].behaviour.modifiers == {"wiggle": {"axis": "rz", "amplitude": pytest.approx(math.radians(1)),
                                                            "frequency": 1.0}}


@pytest.mark.parametrize("body,message", [
    ("wiggle: {axis: rz, amplitude: 2 mm, frequency: 3 Hz}", "wiggle amplitude expects rad, got mm"),
    ("wiggle: {axis: x, amplitude: 2 deg, frequency: 3 Hz}", "wiggle amplitude expects m, got deg"),
    ("wiggle: {axis: rz, amplitude: 2 deg}", "wiggle needs parameter 'frequency'"),
    ("wiggle: {axis: rz, amplitude: 2 deg, frequency: 3 Hz, phase: 1}", "wiggle has no parameter 'phase'"),
    ("wiggle: {axis: q, amplitude: 2 deg, frequency: 3 Hz}", "'q' is not an axis"),
    ("skill: circle\n      params: {pattern: hex, step: 2 mm, max_radius: 9 mm}",
     "circle pattern: 'hex' is not one of circles, hexagon; did you mean 'hexagon'?"),
    ("skill: spiral\n      params: {clearance: 2 mm, max_radius: 9 mm, direction: inward}",
     "spiral direction: 'inward' is not one of out, in"),
])
def test_bad_wiggles_and_choices_name_the_line(body, message):
    with pytest.raises(TaskError) as info:
        _task(f"  s:\n    behaviour:\n      {body}\n    transitions: [{{on: contact, to: accept}}]\n")
    assert message in str(info.value)
    assert info.value.line >= 10


def test_the_json_schema_knows_wiggle_and_the_choices():
    b = task_schema()["$defs"]["behaviour"]
    assert set(b["properties"]["wiggle"]["properties"]) == {"axis", "amplitude", "frequency"}
    circle = next(c for c in b["allOf"] if c["if"]["properties"]["skill"]["const"] == "circle")
    assert circle["then"]["properties"]["params"]["properties"]["pattern"]["enum"] == ["circles", "hexagon"]


def test_rect_search_s_attractor_never_jumps():
    """Sampled every hundredth of a step along the whole rectangle, each point is within
    that arc length of the one before (the closed form's pair index, near each pair's
    start, is the path's)."""
    from chamfer.skills import REGISTRY

    step, speed = 0.004, 0.008
    s = REGISTRY["rect_search"](step=step, speed=speed, max_half_side=0.02)
    s.start(np.zeros(4), 0.0)
    dt = step / 100 / speed
    pts = np.array([s.update(k * dt)[0][:2] for k in range(int(1.5 / dt))])
    jumps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert jumps.max() <= step / 100 * (1 + 1e-9)


@pytest.mark.parametrize("ax, fx, ay, fy", [(0.01, 0.3, 0.008, 0.33), (0.004, 0.3, 0.008, 0.33)])
def test_a_lissajous_lead_in_runs_at_the_figure_s_peak_speed(ax, fx, ay, fy):
    """With φ ≠ 0 the attractor is led to (0, B sin φ) at 2π·max(A f_x, B f_y), the
    figure's peak speed, whichever axis has it, then continues on the figure."""
    sk = REGISTRY["lissajous"](amplitude_x=ax, amplitude_y=ay, freq_x=fx, freq_y=fy, phase=1.2)
    sk.start(ORIGIN, 0.0)
    peak = 2 * math.pi * max(ax * fx, ay * fy)
    pose, vel = sk.update(0.01)
    assert vel[1] == pytest.approx(peak, rel=1e-12) and not vel[0]
    assert pose[1] - ORIGIN[1] == pytest.approx(peak * 0.01, rel=1e-12)
    lead = ay * math.sin(1.2) / peak
    assert sk.update(lead)[0][:2] == pytest.approx(ORIGIN[:2] + [0.0, ay * math.sin(1.2)], abs=1e-12)


@pytest.mark.parametrize("pattern", ["circles", "hexagon"])
def test_a_circle_search_is_done_after_its_last_ring_where_that_ring_began(pattern):
    """The path's length, summed ring by ring: a move out (the first from the centre)
    then the ring's loop (2π r, or a hexagon's 6 r); at that arc length it is done, back
    at the last ring's start on +x, and not a step before."""
    step, reach = 0.003, 0.01
    sk = REGISTRY["circle"](pattern=pattern, step=step, max_radius=reach, speed=0.015)
    sk.start(ORIGIN, 0.0)
    if pattern == "hexagon":
        apothem = 0.5 * (1 + math.sqrt(3) / 2) * step
        d = apothem * 2 / math.sqrt(3)
        radii = [k * d for k in range(1, math.ceil((reach - step / 2) / apothem - 1e-9) + 1)]
        length = sum(d + 6 * r for r in radii)
    else:
        radii = [(k - 0.5) * step for k in range(1, math.ceil(reach / step - 1e-9) + 1)]
        length = radii[0] + sum(step + 2 * math.pi * r for r in radii) - step
    assert sk.length == pytest.approx(length, rel=1e-12)
    x, y, _, _ = sk.point(length - 1e-6)
    assert not sk.done and math.hypot(x - ORIGIN[0] - radii[-1], y - ORIGIN[1]) < 2e-6
    x, y, _, _ = sk.point(sk.length)
    assert sk.done
    assert (x, y) == pytest.approx((ORIGIN[0] + radii[-1], ORIGIN[1]), abs=1e-12)


@pytest.mark.parametrize("rate", [0.5, 1.0])
def test_an_outward_spiral_at_a_slow_angular_rate_turns_at_that_rate(rate):
    """angular_rate at or below 1 rad/s is a rate too: θ = rate·t, r = aθ (not the
    constant-speed default)."""
    sk = REGISTRY["spiral"](clearance=0.002, max_radius=0.01, angular_rate=rate)
    sk.start(ORIGIN, 0.0)
    a = 1.5 * 0.002 / (2 * math.pi)
    for t in (0.5, 2.0, 4.0):
        pose, vel = sk.update(t)
        th = rate * t
        assert pose[:2] - ORIGIN[:2] == pytest.approx([a * th * math.cos(th), a * th * math.sin(th)], abs=1e-12)
    assert not sk.done


@pytest.mark.parametrize("pattern, reach, ring", [
    ("circles", 0.003, 0.0015),                                 # max_radius = step: the ring at step/2
    ("hexagon", 0.0015, 0.5 * (1 + math.sqrt(3) / 2) * 0.003 * 2 / math.sqrt(3)),  # step/2: corners
])
def test_a_disc_within_one_ring_is_searched_by_that_ring_alone(pattern, reach, ring):
    """A disc that the first ring already covers (every point within step/2 of it) is
    searched by that ring: the walk never goes farther out than it, and is done."""
    sk, P, _ = walk("circle", dict(pattern=pattern, step=0.003, max_radius=reach, speed=0.015))
    assert sk.done
    assert np.max(np.hypot(P[:, 0] - ORIGIN[0], P[:, 1] - ORIGIN[1])) == pytest.approx(ring, rel=1e-6)


def test_a_rect_search_with_a_step_too_small_for_floats_is_done_where_it_started():
    """step 1e-320 m (positive, finite): 2·max_half_side/step overflows, so there is no
    path to walk; the skill is done at once, at its start (not a search that never ends)."""
    sk = REGISTRY["rect_search"](step=1e-320, max_half_side=0.01)
    sk.start(ORIGIN, 0.0)
    pose, vel = sk.update(0.5)
    assert sk.done and pose[:2] == pytest.approx(ORIGIN[:2]) and not np.any(vel[:2])


def test_a_band_entered_from_above_counts_its_sweeps_from_the_upper_edge():
    """From 40° into the ±15° band about 0° with one sweep: the turn to the nearer edge,
    +15° (25° at 60°/s), then one sweep of 60° (1 s): done at 1.417 s, not after a turn
    to the far edge (55°: 1.917 s)."""
    sk, P, _ = walk("rotational_search", dict(heading=0.0, amplitude=math.radians(15),
                                              rate=math.radians(60), sweeps=1.0),
                    origin=np.array([0.1, -0.3, 0.3, math.radians(40)]))
    assert sk.done and len(P) * DT == pytest.approx(25 / 60 + 1, abs=2e-3)


@pytest.mark.parametrize("name, kw", [
    ("rotational_search", dict(heading=0.3, amplitude=math.radians(20), rate=math.radians(90), step=0.004,
                               speed=0.008, max_half_side=0.006)),
    ("rotational_search", dict(heading=-1.0, amplitude=math.radians(15), rate=math.radians(60), sweeps=2)),
    ("rotational_search", dict(heading=math.radians(10), rate=math.radians(50), max_half_side=0.004, step=0.002,
                               speed=0.01)),
    ("rect_search", dict(step=0.003, speed=0.02, max_half_side=0.009)),
    ("sweep", dict(direction="-y", speed=0.02, distance=0.1)),
    ("goto", dict(x=0.07, y=-0.05, speed=0.015)),
], ids=["band_over_rectangle", "band", "heading_over_rectangle", "rect_search", "sweep", "goto"])
def test_the_search_kernel_gives_pythons_numbers(name, kw):
    """The searches' tick (``search_tick``) compiled by numba and run as Python, from the
    start (the rotational search's slew) along every leg to the end and past it: the same
    pose, velocity, done and stop time to the bit."""
    s = REGISTRY[name](**kw)
    s.start(np.array([0.01, -0.02, 0.03, 0.4]), 0.0)
    compiled = search_arithmetic.SEARCH.jitted()
    c = [float(x) for x in s._c]   # the constants and the stop time: lists to Python, arrays to numba
    py_end, done = [float(s._t_end[0])], False
    nb_end, nb_done = np.array(py_end), False
    for k in range(0, 9000, 3):
        t = k * 1e-3
        pose, vel = np.array(s.origin), np.zeros(4)
        done = search_arithmetic.search_tick(t, done, c, py_end, pose, vel)
        got_pose, got_vel = np.array(s.origin), np.zeros(4)
        nb_done = compiled(t, nb_done, np.array(c), nb_end, got_pose, got_vel)
        assert nb_done == done and nb_end[0] == py_end[0]
        assert np.array_equal(got_pose.view(np.int64), pose.view(np.int64))
        assert np.array_equal(got_vel.view(np.int64), vel.view(np.int64))
    assert done  # the whole course was walked


def test_a_run_s_skills_have_their_kernels_before_its_loop(monkeypatch):
    """A search's kernel is made ready when the run is built: at the search state's entry
    inside the loop numba's cache load took 5-8 ms (a cold compilation most of a second),
    a tick far over a real robot's 1 kHz budget."""
    from pathlib import Path

    from chamfer.automata import load_task
    from chamfer.jit import Kernel
    from chamfer.run import Run

    kernels = {k for cls in REGISTRY.values() for k in cls.kernels}
    assert search_arithmetic.SEARCH in kernels and len(kernels) >= 2   # the searches' and the spiral's
    for k in kernels:   # unresolved, as in a fresh process
        monkeypatch.setattr(k, "_resolved", None)
    first, in_loop = [], [False]
    real = Kernel.resolve

    def resolve(self):
        if self._resolved is None:
            first.append((self, in_loop[0]))
        return real(self)

    monkeypatch.setattr(Kernel, "resolve", resolve)
    task = load_task(Path(__file__).parent.parent / "tasks" / "peg_in_hole.yaml")
    run = Run(task, seed=1, max_time=3.0)   # past the contact, into the spiral search
    in_loop[0] = True
    run.execute()
    assert "search" in run.executor.visited
    spiral = REGISTRY["spiral"].kernels[0]
    assert (spiral, False) in first and not [k for k, late in first if late]
