"""A behaviour's stiffness, damping, spring cap and force setpoints as expressions over
the variables, robot values among them (automata/states.py ``_gains``, ``_forces``): units
checked where written, the value taken when the state is entered, the check
(chamfer/feasibility.py) at the start pose's."""

import math
from pathlib import Path

import numpy as np
import pytest

from chamfer.automata.compiler import compile_task
from chamfer.automata.errors import TaskError
from chamfer.automata.executor import Executor
from chamfer.automata.expressions import Expr
from chamfer.automata.loader import load_task
from chamfer.signal_stage import SignalStage

DATA = Path(__file__).parent / "data"
TASKS = Path(__file__).parent.parent / "tasks"
PEG = (DATA / "peg_in_hole.yaml").read_text()
SEARCH_FORCE = "      force: {z: -10 N}\n"
AXES = ("x", "y", "z", "rz")


def variant(tmp_path, gains: str, variables: str = ""):
    """The test peg program with ``gains`` added to the search's behaviour."""
    text = PEG.replace(SEARCH_FORCE, SEARCH_FORCE + gains)
    text = text.replace("  depth: 9 mm", "  depth: 9 mm\n" + variables) if variables else text
    path = tmp_path / "task.yaml"
    path.write_text(text)
    return path, text.count("\n", 0, text.index(gains)) + 1 if gains else None


def pressed(path, env=None):
    """An executor run through 40 ms, the last 20 ms in contact at 9 N (the search's
    entry), the variables set from ``env`` first (as the run sets robot values before the
    program starts): the executor, its signal stage, the start pose, the last tick's time
    and behaviour."""
    ex = Executor(compile_task(load_task(path)), AXES)
    ex.env.update(env or {})
    sb, pose = SignalStage(AXES), np.array([0.0, 0.0, 0.025, 0.0])
    ex.start(sb.update(0.0, pose, np.zeros(4), [0] * 6), pose)
    t = 0.0
    for _ in range(40):
        t = round(t + 1e-3, 9)
        b = ex.tick(sb.update(t, pose, np.zeros(4), [0, 0, 9.0, 0, 0, 0]), pose.copy())
    return ex, sb, pose, t, b


def in_search(path, env=None):
    """``pressed``, checked to be in the search."""
    run = pressed(path, env)
    assert run[0].state == "search", run[0].state
    return run


def search_gains(path, env=None):
    """The stiffness and damping the executor runs the search with."""
    b = in_search(path, env)[-1]
    return b.stiffness.tolist(), b.damping.tolist()


def test_a_stiffness_follows_a_robot_value_and_caps_to_the_written_one(tmp_path):
    path, _ = variant(tmp_path, '      stiffness: {x: "min(4000 N/m, 0.8 * push / 14 mm)", y: 3000 N/m}\n',
                      "  push: {robot: max_force.x}\n")
    spec = load_task(path).states["search"].behaviour
    assert isinstance(spec.stiffness["x"], Expr) and spec.stiffness["y"] == 3000.0
    weak, _ = search_gains(path, {"push": 14.0})
    assert weak[:2] == pytest.approx([800.0, 3000.0]) and weak[2:] == [2000.0, 20.0]
    strong, _ = search_gains(path, {"push": 500.0})
    assert strong[0] == 4000.0  # exactly the cap: a strong arm runs the written value


def test_a_force_over_a_length_is_a_stiffness(tmp_path):
    path, _ = variant(tmp_path, '      stiffness: {x: "push / 14 mm"}\n', "  push: {robot: max_force.x}\n")
    assert isinstance(load_task(path).states["search"].behaviour.stiffness["x"], Expr)
    weak, _ = search_gains(path, {"push": 14.0})
    assert weak[0] == pytest.approx(1000.0)


def test_a_damping_expression_is_evaluated_after_the_entry_actions(tmp_path):
    text = PEG.replace(SEARCH_FORCE, SEARCH_FORCE + '      damping: {x: "c * 100 N*s/m"}\n')
    text = text.replace("  depth: 9 mm", "  depth: 9 mm\n  c: 1")
    text = text.replace("  search:\n    behaviour:", "  search:\n    entry: [c = 5]\n    behaviour:")
    path = tmp_path / "task.yaml"
    path.write_text(text)
    _, damping = search_gains(path)
    assert damping[0] == pytest.approx(500.0) and damping[1:] == [300.0, 600.0, 2.0]


def test_a_child_state_inherits_the_expression_and_a_plain_value_replaces_it():
    from chamfer.automata.compiler import compile_task as compile_

    program = compile_(load_task(TASKS / "multi_tier.yaml"))
    rect = program.states["search.rectangular_search"]
    assert {s for s, _ in rect.gain_exprs} <= {"stiffness", "damping", "force"}
    for (sect, i), e in rect.gain_exprs.items():
        assert math.isnan(getattr(rect, sect)[i]) and isinstance(e, Expr)
    assert not program.states["approach"].gain_exprs


@pytest.mark.parametrize("gain,variables,message,col", [
    ('{x: "min(4000 N/m, 0.8 * push)"}', "  push: {robot: max_force.x}\n",
     "min() mixes stiffness and force", 21),
    ('{x: "0.8 * push"}', "  push: {robot: max_force.x}\n", "x stiffness expects", 21),
    ('{x: "push * 14 mm"}', "  push: {robot: max_force.x}\n", "x stiffness expects stiffness, got torque", 21),
    ('{x: "push / 14 mm * 1 s"}', "  push: {robot: max_force.x}\n", "x stiffness expects stiffness, got damping", 21),
    ('{x: "min(4000 N/m, 0.8 * pish / 14 mm)"}', "  push: {robot: max_force.x}\n",
     "unknown name 'pish'", 21),
    ('{x: "2000 N/m - 3000 N/m"}', "", "x stiffness must be positive", 21),
    ('{x: "1e300 N/m * 1e300"}', "", "constant part evaluates to inf, not a finite value", 21),
    ("{x: 1e400 N/m}", "", "x stiffness: expected a finite value, got '1e400 N/m'", 21),
    ("{x: .nan}", "", "x stiffness: expected a finite value", 21),
    ("{x: 4000 mm}", "", "x stiffness expects N/m, got mm", 21),
    ('{rz: "20 N/m"}', "", "rz stiffness expects N*m/rad", 22),
])
def test_a_bad_gain_expression_is_refused_where_it_is_written(tmp_path, gain, variables, message, col):
    path, line = variant(tmp_path, f"      stiffness: {gain}\n", variables)
    with pytest.raises(TaskError) as e:
        load_task(path)
    assert message in str(e.value), str(e.value)
    assert e.value.line == line and e.value.col >= col, str(e.value)


def test_a_gain_that_evaluates_to_nothing_positive_faults_the_run(tmp_path):
    path, _ = variant(tmp_path, '      stiffness: {x: "min(4000 N/m, push / 14 mm)"}\n',
                      "  push: {robot: max_force.x}\n")
    ex, *_, b = pressed(path, {"push": -1.0})
    assert ex.outcome == "fault"
    assert "x stiffness" in ex.events[-1].reason and "not a finite positive value" in ex.events[-1].reason
    assert np.isfinite(b.stiffness).all()


def test_the_validator_checks_a_gain_expression_at_its_start_pose_value(tmp_path):
    """NAC's model stability (004 eq. 4.3 per tick) is checked with the value the
    expression takes on the robot: max_force.x over 0.1 um is far beyond it."""
    from chamfer.feasibility import refused

    path, line = variant(tmp_path, '      stiffness: {x: "push / 0.0001 mm"}\n',
                         "  push: {robot: max_force.x}\n")
    errors, _ = refused(load_task(path), "adeptone")
    assert any(f":{line}:" in e and "makes NAC's model unstable" in e for e in errors), errors


# -- max_spring_force: a spring the arm can hold ---------------------------------------

def test_a_capped_spring_holds_the_attractor_cap_over_stiffness_from_the_pose():
    from chamfer.behaviour import held_attractor

    att, pose = np.array([0.05, -0.002, 0.0, -0.3]), [0.0, 0.0, 0.0, 0.0]
    out = held_attractor(att, pose, [4000.0, 4000.0, 2000.0, 20.0], [16.0, 16.0, math.inf, 2.0])
    # x: 200 N asked, held at 16 N / 4000 N/m; y: 8 N, within; z: no cap; rz: -6 N*m -> -2
    assert out.tolist() == [0.004, -0.002, 0.0, -0.1]
    assert att.tolist() == [0.05, -0.002, 0.0, -0.3]   # the skill's own array untouched
    assert held_attractor(att, [0.01, 0.0, 0.0, 0.0], [100.0, 100.0, 100.0, 10.0], [16.0] * 4) is att  # within: itself


def capped_search(path, env, pose):
    """The attractor the executor hands the law in the search, the tool at ``pose``."""
    ex, sb, at, t, _ = in_search(path, env)
    skill = ex.tick(sb.update(t + 1e-3, at, np.zeros(4), [0, 0, 9.0, 0, 0, 0]), at.copy()).attractor.copy()
    return skill, ex.tick(sb.update(t + 2e-3, pose, np.zeros(4), [0, 0, 9.0, 0, 0, 0]), pose).attractor


def test_max_spring_force_follows_a_robot_value_and_holds_a_stopped_tool_s_attractor(tmp_path):
    path, _ = variant(tmp_path, '      max_spring_force: {x: "0.8 * push"}\n', "  push: {robot: max_force.x}\n")
    spec = load_task(path).states["search"].behaviour
    assert isinstance(spec.max_spring_force["x"], Expr)
    program = compile_task(load_task(path))
    assert program.states["approach"].max_spring_force is None   # no cap written: none
    skill, att = capped_search(path, {"push": 10.0}, np.array([0.010, 0.0, 0.025, 0.0]))
    # 10 mm off, 2000 N/m asks 20 N: held at 8 N / 2000 N/m = 4 mm from the tool
    assert att[0] == pytest.approx(0.006, abs=1e-12) and abs(skill[0]) < 1e-3
    assert att[1:].tolist() == pytest.approx(skill[1:].tolist(), abs=1e-5)  # y, z, rz: the skill's
    _, free = capped_search(path, {"push": 1000.0}, np.array([0.010, 0.0, 0.025, 0.0]))
    assert abs(free[0]) < 1e-3   # 800 N: not reached, the skill's attractor


@pytest.mark.parametrize("cap,message,col", [
    ("{x: 40 mm}", "x max_spring_force expects N, got mm", 28),
    ("{rz: 2 N}", "rz max_spring_force expects N*m", 29),
    ('{x: "push / 1 mm"}', "x max_spring_force expects force, got stiffness", 28),
    ("{x: -3 N}", "x max_spring_force must be positive", 28),
])
def test_a_bad_spring_cap_is_refused_where_it_is_written(tmp_path, cap, message, col):
    path, line = variant(tmp_path, f"      max_spring_force: {cap}\n", "  push: {robot: max_force.x}\n")
    with pytest.raises(TaskError) as e:
        load_task(path)
    assert message in str(e.value), str(e.value)
    assert e.value.line == line and e.value.col >= col, str(e.value)


def test_a_spring_cap_that_evaluates_to_nothing_positive_faults_the_run(tmp_path):
    path, _ = variant(tmp_path, '      max_spring_force: {x: "0.8 * push"}\n', "  push: {robot: max_force.x}\n")
    ex = pressed(path, {"push": -1.0})[0]
    assert ex.outcome == "fault"
    assert "x max_spring_force" in ex.events[-1].reason, ex.events[-1].reason


# -- force setpoints: a press the arm can make ------------------------------------------

def force_variant(tmp_path, force: str):
    """The test peg program with the search's force setpoint ``force`` and ``push`` a robot
    value; the line where ``force`` is written."""
    text = PEG.replace(SEARCH_FORCE, f"      force: {force}\n")
    text = text.replace("  depth: 9 mm", "  depth: 9 mm\n  push: {robot: max_force.z}")
    path = tmp_path / "task.yaml"
    path.write_text(text)
    return path, text.count("\n", 0, text.index(f"force: {force}")) + 1


def test_a_force_setpoint_follows_a_robot_value_and_caps_to_the_written_one(tmp_path):
    path, _ = force_variant(tmp_path, '{z: "-min(10 N, 0.5 * push)"}')
    assert isinstance(load_task(path).states["search"].behaviour.force["z"], Expr)
    weak = in_search(path, {"push": 14.0})[-1]
    assert weak.force.tolist() == [0.0, 0.0, -7.0, 0.0] and weak.force_axis.tolist()[2]
    strong = in_search(path, {"push": 500.0})[-1]
    assert strong.force.tolist()[2] == -10.0   # exactly the written value on a strong arm


@pytest.mark.parametrize("force,message", [
    ('{z: "push / 1 mm"}', "z force expects force, got stiffness"),
    ('{z: "-300 N"}', "above the safety limit of 200 N"),
    ('{z: "-min(10 N, 0.5 * pish)"}', "unknown name 'pish'"),
    ("{z: 10 mm}", "expects N, got mm"),
    ('{rz: "-push"}', "rz force expects torque"),
])
def test_a_bad_force_setpoint_is_refused_where_it_is_written(tmp_path, force, message):
    path, line = force_variant(tmp_path, force)
    with pytest.raises(TaskError) as e:
        load_task(path)
    assert message in str(e.value), str(e.value)
    assert e.value.line == line, str(e.value)


def test_a_force_setpoint_that_evaluates_to_nothing_finite_faults_the_run(tmp_path):
    path, _ = force_variant(tmp_path, '{z: "-0.5 * push"}')
    ex, *_, b = pressed(path, {"push": math.nan})
    assert ex.outcome == "fault"
    assert "z force = nan, not a finite value" in ex.events[-1].reason, ex.events[-1].reason
    assert np.isfinite(b.force).all()


def test_the_validator_checks_a_force_expression_at_its_start_pose_value(tmp_path):
    """Ten times what the arm can press with, evaluated on the robot: refused at its line."""
    from chamfer.feasibility import refused

    path, line = force_variant(tmp_path, '{z: "-10 * push"}')
    errors, _ = refused(load_task(path), "adeptone")
    assert any(f":{line}:" in e and "force setpoint" in e for e in errors), errors
