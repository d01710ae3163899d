"""Skills as attractor generators: geometry of the spiral, suspend and resume."""

import math

import numpy as np
import pytest

from chamfer.skills import REGISTRY


def spiral(**kw):
    params = dict(clearance=0.0035, speed=0.015, max_radius=0.023) | kw
    return REGISTRY["spiral"](**params)


def sample(skill, t0, t1, dt=1e-3):
    return np.array([skill.update(t)[0] for t in np.arange(t0, t1, dt)])


def test_spiral_pitch_follows_the_clearance_and_speed_is_constant():
    s = spiral()
    s.start(np.array([0.1, 0.2, 0.3, 0.0]), 0.0)
    path = sample(s, 0.0, 20.0)
    r = np.hypot(path[:, 0] - 0.1, path[:, 1] - 0.2)
    theta = np.unwrap(np.arctan2(path[:, 1] - 0.2, path[:, 0] - 0.1))
    turns = theta / (2 * math.pi)
    # r grows by one pitch (1.5 x clearance) per turn
    k = np.searchsorted(turns, [2.0, 3.0])
    assert r[k[1]] - r[k[0]] == pytest.approx(1.5 * 0.0035, rel=0.02)
    step = np.linalg.norm(np.diff(path[:, :2], axis=0), axis=1)
    assert np.median(step) / 1e-3 == pytest.approx(0.015, rel=0.01)
    assert np.all(path[:, 2] == 0.3)


def test_every_point_of_the_disc_lies_within_the_clearance_of_the_path():
    s = spiral()
    s.start(np.zeros(4), 0.0)
    path = sample(s, 0.0, 40.0, dt=5e-3)[:, :2]
    grid = np.stack(np.meshgrid(np.linspace(-0.015, 0.015, 25), np.linspace(-0.015, 0.015, 25)), -1).reshape(-1, 2)
    d = np.min(np.linalg.norm(grid[:, None, :] - path[None, :, :], axis=2), axis=1)
    assert d.max() < 0.0035


def test_spiral_is_done_at_max_radius():
    s = spiral(max_radius=0.005)
    s.start(np.zeros(4), 0.0)
    t = 0.0
    while not s.done and t < 10:
        s.update(t)
        t += 1e-3
    assert s.done and t < 10


def test_suspended_spiral_resumes_where_it_was():
    s = spiral()
    s.start(np.zeros(4), 0.0)
    before = s.update(5.0)[0]
    s.suspend(5.0)
    s.resume(9.0)  # 4 s away: the pause does not count
    assert np.allclose(s.update(9.0)[0], before)
    fresh = spiral()
    fresh.start(np.zeros(4), 9.0)
    assert np.linalg.norm(fresh.update(9.0)[0][:2]) < 1e-9


def test_press_declares_its_force_axis_and_unknown_params_are_refused():
    p = REGISTRY["press"](axis="z", force=-20.0)
    p.start(np.ones(4), 0.0)
    assert p.axis_forces() == {"z": -20.0}
    with pytest.raises(TypeError, match="no parameter"):
        REGISTRY["hold"](force=1.0)


def test_an_inward_spiral_at_a_slow_angular_rate_turns_at_that_rate():
    """direction: in with angular_rate 0.5 rad/s: after the move out to max_radius the
    attractor's angle about the start falls at 0.5 rad/s (not at the constant speed)."""
    s = spiral(direction="in", angular_rate=0.5)
    s.start(np.array([0.1, 0.2, 0.3, 0.0]), 0.0)
    t_out = 0.023 / 0.015
    t = np.arange(t_out + 0.2, t_out + 2.2, 1e-3)
    path = np.array([s.update(x)[0] for x in np.concatenate([np.arange(0.0, t[0], 1e-3), t])])[-len(t):]
    theta = np.unwrap(np.arctan2(path[:, 1] - 0.2, path[:, 0] - 0.1))
    assert np.diff(theta) / 1e-3 == pytest.approx(-0.5, rel=1e-3)


@pytest.mark.parametrize("rate", [0.0, 4.0])
def test_an_inward_spiral_ends_still_at_its_centre(rate):
    """direction: in, at constant speed or angular rate: on the tick it is done the
    attractor is back where the skill started, its velocity zero (no feed-forward left)."""
    s = spiral(direction="in", angular_rate=rate, max_radius=0.006, speed=0.05)  # < 1 s
    s.start(np.array([0.1, 0.2, 0.3, 0.0]), 0.0)
    t = 0.0
    while not s.done and t < 60.0:
        t += 1e-3
        pose, vel = s.update(t)
    assert s.done and pose == pytest.approx([0.1, 0.2, 0.3, 0.0], abs=1e-12) and vel.tolist() == [0.0] * 4


def test_a_skill_started_from_whole_numbers_moves_in_floats():
    """The pose the skill starts from is copied as floats: a start given in whole
    numbers (a list or an int array) still moves by fractions of a metre."""
    for start in ([0, 0, 0, 0], np.zeros(4, dtype=int)):
        g = REGISTRY["goto"](x=0.01, y=0.0, speed=0.02)
        g.start(start, 0.0)
        pose, vel = g.update(0.1)
        assert pose.dtype == float and pose[0] == pytest.approx(0.002, rel=1e-12)


def test_a_skill_is_started_only_by_start():
    """``started`` (the executor's choice between a fresh start and a resume) is false
    for a skill made and not yet started, true from ``start`` on."""
    g = REGISTRY["goto"](x=0.01, y=0.0, speed=0.02)
    assert not g.started and not g.done
    g.start(np.zeros(4), 0.0)
    assert g.started


def test_a_skill_without_a_required_parameter_names_it():
    with pytest.raises(TypeError, match=r"^skill 'goto' needs parameter 'x'$"):
        REGISTRY["goto"](y=0.0)


def test_every_declared_default_has_its_declared_sign():
    """``Skill.__init__`` checks the values written (or computed on entry), not the
    defaults: a skill's ``_begin`` relies on a default speed or stroke having the sign
    its ``Param`` declares, so each one must."""
    from chamfer.skills import MODIFIERS

    for cls in (*REGISTRY.values(), *MODIFIERS.values()):
        for k, spec in cls.params.items():
            if isinstance(spec.default, float) and (spec.positive or spec.nonnegative):
                assert spec.problem(spec.default) is None, (cls.name, k, spec.default)


def test_a_skill_parameter_not_positive_when_its_state_is_entered_is_a_fault_naming_it():
    """``step: z0`` is an expression, evaluated on entry (z0 = 0 mm): the value the
    skill is made with is refused by its declaration, so the run stands in ``fault``
    with the reason and never starts the raster (a few ms: a load, no physics)."""
    from pathlib import Path

    from chamfer.automata.compiler import compile_task
    from chamfer.automata.executor import Executor
    from chamfer.automata.loader import load_task_text
    from chamfer.signal_stage import SignalStage

    axes = ("x", "y", "z", "rz")
    text = (Path(__file__).parent / "data" / "minimal.yaml").read_text().replace(
        "  wait:\n", "  wait:\n    behaviour: {skill: raster, params: {width: 4 mm, height: 4 mm, step: z0}}\n")
    ex = Executor(compile_task(load_task_text(text, "t.yaml")), axes)
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(SignalStage(axes).update(0.0, pose, np.zeros(4), [0.0] * 6), pose)
    assert ex.state == "fault"
    assert ex.events[-1].reason == "skill 'raster' in state 'wait': parameter 'step' must be positive, got 0.0"


# ---------------------------------------- every skill's velocity is its position's derivative
# (the attractor's velocity is the law's feed-forward: 004 §4.3's virtual attractor moves,
# and the spring's damping acts on the difference). One case per registered skill and per
# modifier, each moving on every axis it drives, about a second long; a new skill without
# a case here fails the coverage test below.
START = np.array([0.1, -0.2, 0.3, 0.4])
VELOCITY_CASES = {
    "circle": dict(pattern="hexagon", step=0.002, max_radius=0.004, speed=0.015),
    "gear_hunt": dict(pitch=0.4, speed=1.0, forward=1.0, back=2.0),
    "goto": dict(x=0.108, y=-0.195, speed=0.01),
    "hold": {},
    "lissajous": dict(amplitude_x=0.004, amplitude_y=0.003, freq_x=1.0, freq_y=1.1, phase=1.2, cycles=1.0),
    "press": dict(axis="z", force=-10.0),
    "raster": dict(width=0.006, height=0.004, step=0.002, speed=0.02),
    "rect_search": dict(step=0.002, max_half_side=0.004, speed=0.02),
    "rotational_search": dict(heading=0.0, amplitude=0.2, rate=1.0, sweeps=2.0, step=0.002, speed=0.01,
                              max_half_side=0.003),
    "screw_insert": dict(depth=0.004, turn=2.0, speed=0.005),
    "spiral": dict(clearance=0.001, max_radius=0.003, speed=0.02),
    "sweep": dict(direction="-y", speed=0.01, distance=0.006),
    # a lead-in to a centre 2 mm off on both axes, the spiral, the flange reversing at ±0.6 rad
    "twist_spiral": dict(clearance=0.0005, max_radius=0.002, speed=0.02, x=0.1012, y=-0.1984, turn_speed=2.0,
                         rz_min=-0.6, rz_max=0.6),
    "wiggle": dict(axis="y", amplitude=0.001, frequency=3.0),   # over a goto
}
# the largest median difference, as a share of the axis's largest speed: the central
# difference's own error on a curve, (ω dt)²/6, is below 1e-4. twist_spiral's walk takes
# its speed, rate-limited near the centre, from the last tick's θ: while that speed ramps
# up (by ṙ/r = max_rate/θ a second) the velocity lags the pose's by a tick, 0.1-0.4 % of
# the spiral's own speed there.
VELOCITY_MEDIAN = {"twist_spiral": 1e-3}


def _trajectory(name, params, seconds=1.0, dt=1e-3):
    from chamfer.skills import MODIFIERS

    if name in MODIFIERS:
        sk = MODIFIERS[name](REGISTRY["goto"](**VELOCITY_CASES["goto"]), ("x", "y", "z", "rz"), **params)
    else:
        sk = REGISTRY[name](**params)
    sk.start(START, 0.0)
    out = [tuple(a.copy() for a in sk.update(k * dt)) for k in range(int(seconds / dt) + 1)]
    return np.array([p for p, _ in out]), np.array([v for _, v in out])


def test_every_skill_and_modifier_has_a_velocity_case():
    from chamfer.skills import MODIFIERS

    assert set(VELOCITY_CASES) == set(REGISTRY) | set(MODIFIERS)


@pytest.mark.parametrize("name", VELOCITY_CASES)
def test_every_skill_s_velocity_is_the_derivative_of_its_position(name):
    """On each axis the central difference of the pose is the velocity the skill gives,
    but on the few ticks where the path turns a corner, reverses or ends; an axis the
    skill does not move has neither position change nor velocity."""
    dt = 1e-3
    P, V = _trajectory(name, VELOCITY_CASES[name], dt=dt)
    fd = (P[2:] - P[:-2]) / (2 * dt)
    for ax in range(4):
        v, d = V[1:-1, ax], fd[:, ax]
        scale = np.abs(V[:, ax]).max()
        if scale == 0.0:
            assert np.all(P[:, ax] == START[ax]), f"{name}: axis {ax} moves without a velocity"
            continue
        off = np.abs(d - v) > 1e-3 * scale
        assert off.mean() < 0.02, f"{name}: axis {ax} differs on {off.sum()} of {len(v)} ticks"
        assert np.median(np.abs(d - v)) < VELOCITY_MEDIAN.get(name, 1e-4) * scale, f"{name}: axis {ax}"
