"""What a task asks against what the robot has at its start pose (chamfer/feasibility.py),
and the ``{robot: ...}`` values a task reads from it."""

import math
from pathlib import Path

import numpy as np
import pytest

from chamfer.automata.errors import TaskError
from chamfer.automata.loader import load_task
from chamfer.automata.robot_values import ROBOT_VALUES
from chamfer.feasibility import CHECKS, Limit, check, measure, refused, task_demands

from cli_helpers import chamfer

ROOT = Path(__file__).parent.parent
TASKS = ROOT / "tasks"
PEG = (TASKS / "peg_in_hole.yaml").read_text()
INSERT = "behaviour: {skill: press, params: {axis: z, force: -20 N}}"


def variant(tmp_path, old, new, text=PEG):
    assert text.count(old) == 1, old
    path = tmp_path / "task.yaml"
    path.write_text(text.replace(old, new))
    line = text[:text.index(old)].count("\n") + 1
    return path, line


@pytest.fixture(scope="module")
def kinova_peg():
    return measure(load_task(TASKS / "peg_in_hole.yaml"), "kinova")


@pytest.fixture(scope="module")
def adeptone_peg():
    return measure(load_task(TASKS / "peg_in_hole.yaml"), "adeptone")


# -- the task language ---------------------------------------------------------------
def test_a_variable_can_start_from_the_robot(tmp_path):
    path, _ = variant(tmp_path, "  depth: 9 mm", "  depth: 9 mm\n  room: {robot: rz_range.up}\n"
                                                 "  push: {robot: max_force.z.down}")
    t = load_task(path)
    assert t.robot_variables == {"room": "rz_range.up", "push": "max_force.z.down"}
    assert t.variable_kinds["room"] == "angle" and t.variable_kinds["push"] == "force"
    assert math.isnan(t.variables["room"])  # the run measures it
    # --set of the variable replaces the robot's value
    assert load_task(path, {"push": "12 N"}).robot_variables == {"room": "rz_range.up"}


@pytest.mark.parametrize("new,message", [
    ("{robot: rz_rnage}", "no robot value 'rz_rnage'"),
    ("{robot: 3}", "no robot value 3"),
    ("{robot: reach, scene: x}", "a mapping is not a value"),
])
def test_a_robot_value_must_exist(tmp_path, new, message):
    path, line = variant(tmp_path, "  depth: 9 mm", f"  depth: {new}")
    with pytest.raises(TaskError) as e:
        load_task(path)
    assert e.value.line == line and message in str(e.value)
    if "rz_rnage" in new:
        assert "rz_range" in str(e.value)  # the suggestion


def test_every_robot_value_is_measured(kinova_peg, adeptone_peg):
    for at in (kinova_peg, adeptone_peg):
        for name, (kind, _) in ROBOT_VALUES.items():
            v = at.value(name)
            assert math.isfinite(v) and v >= 0, (at.name, name, v)
        assert at.value("rz_range") == min(at.value("rz_range.up"), at.value("rz_range.down"))
        assert at.value("reach") <= at.value("reach.x.up")


def test_the_run_reads_robot_values_from_the_robot_it_built(tmp_path):
    from chamfer.run import Run

    path, _ = variant(tmp_path, "  depth: 9 mm", "  depth: 9 mm\n  room: {robot: rz_range}")
    task = load_task(path)
    run = Run(task, seed=1, robot="kinova", max_time=0.002)
    run.execute()
    assert run.executor.env["room"] == pytest.approx(measure(task, "kinova").value("rz_range"), abs=1e-12)


# -- the measurements ----------------------------------------------------------------
@pytest.mark.parametrize("axis,sign", [("z", -1), ("z", 1), ("x", 1), ("y", -1)])
def test_max_force_puts_one_joint_exactly_at_its_limit(kinova_peg, axis, sign):
    """At the reported force the law's torque (Jᵀ f + gravity + friction compensation)
    reaches the named joint's limit, and no joint is beyond its own."""
    at = kinova_peg
    lim = at.max_force(axis, sign)
    col = sign * at.J[at.axes.index(axis)]

    def worst(f):
        tau = col * f + at.gravity
        return np.max(np.abs(tau) + at.friction - at.effort)

    assert worst(lim.value) == pytest.approx(0.0, abs=1e-9)
    assert worst(lim.value * 1.01) > 0 and worst(lim.value * 0.99) < 0
    k = lim.joint
    assert abs(col[k] * lim.value + at.gravity[k]) + at.friction[k] == pytest.approx(at.effort[k])
    assert at.joints[k] in lim.why


def test_the_kinova_pushes_down_far_harder_than_it_lifts(kinova_peg):
    # gravity on the shoulder: pushing down it helps, lifting it costs
    assert kinova_peg.value("max_force.z.down") > 3 * kinova_peg.value("max_force.z.up")


def test_rz_range_is_the_wrists_room_inside_the_supervisors_margin(kinova_peg):
    at = kinova_peg
    k = at.wrist()
    assert at.joints[k] == "joint_6"
    rate = abs(at.J[at.axes.index("rz"), k])
    total = at.value("rz_range.up") + at.value("rz_range.down")
    assert total == pytest.approx((at.hi[k] - at.lo[k]) / rate)


def test_reach_walks_until_a_joint_limit_or_full_stretch(kinova_peg):
    at = kinova_peg
    lim = at.travel("z", 1)
    assert 0 < lim.value <= 0.25
    assert lim.why in ("the arm's full stretch", "the workspace's 0.25 m") or lim.why.endswith("limit")
    # a short walk is a prefix of a long one: the same arm, the same stop
    assert at.travel("z", 1) is lim


# -- the check -----------------------------------------------------------------------
def test_the_thesis_tasks_pass_on_the_adeptone_without_errors():
    for name in ("peg_in_hole", "sun_gear", "multi_tier", "forward_clutch", "keyed_maze"):
        errors, _ = refused(load_task(TASKS / f"{name}.yaml"), "adeptone")
        assert errors == [], (name, errors)


@pytest.mark.parametrize("robot", ["adeptone", "kinova"])
def test_an_impossible_press_is_refused_on_both_robots_with_its_line(tmp_path, robot):
    path, line = variant(tmp_path, INSERT, INSERT.replace("-20 N", "-200 N"))
    errors, _ = refused(load_task(path), robot)
    assert len(errors) == 1, errors
    where, message = errors[0].split(": ", 1)
    assert where == f"{path}:{line}:{PEG.splitlines()[line - 1].index('-20 N') + 1}"
    assert "press force 200 N along -z" in message and f"the {robot}" in message


def test_a_demand_near_the_limit_is_a_warning_and_strict_makes_it_an_error(tmp_path, kinova_peg):
    up = kinova_peg.value("max_force.x.up")
    path, _ = variant(tmp_path, "      force: {z: -10 N}", f"      force: {{z: -10 N, x: {0.95 * up:.3f} N}}")
    task = load_task(path)
    errors, warnings = refused(task, "kinova")
    assert errors == [] and len(warnings) == 1 and "warning: force setpoint" in warnings[0]
    errors, warnings = refused(task, "kinova", strict=True)
    assert len(errors) == 1 and warnings == []


def test_a_turn_beyond_the_wrist_is_refused_and_robot_values_fit_it_in(tmp_path):
    """The AdeptOne flange's -190..328 deg is refused on the Kinova's wrist; the task's
    entry clips it to what the robot says it has."""
    clutch = (TASKS / "forward_clutch.yaml").read_text()
    entry = clutch[clutch.index("    entry: [\"rz_lo"):].splitlines()[0]
    path, line = variant(tmp_path, entry, "    entry: []", clutch)
    errors, _ = refused(load_task(path), "kinova")
    assert errors and all("twist_spiral rz_m" in e and "joint_6" in e for e in errors)
    errors, warnings = refused(load_task(TASKS / "forward_clutch.yaml"), "kinova", strict=True)
    assert errors == [] and warnings == []


def test_a_signal_dependent_parameter_is_not_guessed():
    """The maze's identification turns from wherever the key is (``heading: rz + ...``):
    not a demand the start pose can judge."""
    task = load_task(TASKS / "keyed_maze.yaml")
    found = check(task, measure(task, "kinova"))
    assert all(":128:" not in str(f) for f in found)


def test_validate_robot_and_run_refuse_with_exit_2(tmp_path):
    path, line = variant(tmp_path, INSERT, INSERT.replace("-20 N", "-200 N"))
    r = chamfer("validate", path, "--robot", "kinova", cwd=tmp_path)
    assert r.returncode == 2 and f"{path}:{line}:" in r.stderr and "Traceback" not in r.stderr
    r = chamfer("run", path, "--robot", "adeptone", "--log", tmp_path / "ev.jsonl", cwd=tmp_path)
    assert r.returncode == 2 and f"{path}:{line}:" in r.stderr
    assert not (tmp_path / "ev.jsonl").exists()  # refused before anything moved
    r = chamfer("validate", TASKS / "peg_in_hole.yaml", "--robot", "kinova", "--strict", cwd=tmp_path)
    assert r.returncode == 0, r.stderr


def test_the_gear_hunt_is_judged_the_way_it_drifts(tmp_path):
    """+1 / -2 pitches drift to -rz: its turn that way is max_turn, up only one pitch.
    The sun gear's 150 deg is beyond the Kinova wrist's room that way; the task file
    takes the room from the robot."""
    sun = (TASKS / "sun_gear.yaml").read_text()
    old = 'max_turn: "min(150 deg, wrist - 14 deg)"'
    path, line = variant(tmp_path, old, "max_turn: 150 deg", sun)
    errors, _ = refused(load_task(path), "kinova")
    assert len(errors) == 1 and f":{line}:" in errors[0] and "-150 deg" in errors[0], errors
    errors, warnings = refused(load_task(TASKS / "sun_gear.yaml"), "kinova", strict=True)
    assert errors == [] and warnings == []


@pytest.mark.parametrize("press, entry, also, warned", [
    ("200 N", "press = min(press, 0.5 * push)", "", True),    # the clip binds: 200 N never runs
    ("-200 N", "press = max(-0.5 * push, press)", "", True),  # the same, from below
    ("20 N", "press = min(press, 0.5 * push)", "", False),    # within it
    ("200 N", "press = min(press + 1 N, 0.5 * push)", "", False),   # not a clip of the value itself
    ("200 N", "press = min(press, 0.5 * push)", "press = 300 N", False),   # another action sets it
])
def test_a_value_as_written_that_an_entry_clips_at_once_is_a_warning(tmp_path, adeptone_peg, kinova_peg,
                                                                      press, entry, also, warned):
    """``press: 200 N`` with the initial state's ``press = min(press, 0.5 * push)`` (push
    the arm's push down at the start pose): the written 200 N never runs. A warning at the
    state, on the task's own robot only (on another the clip adapts the file to it)."""
    text = PEG.replace("  depth: 9 mm ", f"  press: {press}\n  push: {{robot: max_force.z.down}}\n  depth: 9 mm ", 1)
    text = text.replace("  approach:\n", f"  approach:\n    entry: ['{entry}']\n", 1)
    if also:   # a transition's action sets it too
        text = text.replace("do: [z0 = z]", f"do: [z0 = z, {also}]", 1)
    path = tmp_path / "task.yaml"
    path.write_text(text)
    task = load_task(path)
    found = [f for f in check(task, adeptone_peg) if "never runs" in f.message]
    line = text[:text.index("  approach:\n")].count("\n") + 1
    assert [(f.level, f.loc.line) for f in found] == ([("warning", line)] if warned else []), found
    if warned:
        push = adeptone_peg.value("max_force.z.down")
        assert found[0].message == (f"state 'approach': its entry {entry!r} makes press "
                                    f"{math.copysign(0.5 * push, float(press.split()[0])):.4g} N where it "
                                    f"is written {press} (the adeptone at the start pose): the value as "
                                    "written never runs")
    assert not [f for f in check(task, kinova_peg) if "never runs" in f.message]


@pytest.mark.parametrize("robot, warned", [(None, True), ("adeptone", True), ("kinova", False)])
def test_validate_warns_of_a_clip_as_written_on_the_tasks_own_robot_without_the_flag(robot, warned, capsys):
    """multi_tier's ``press = min(press, 0.5 * min(push_x, push_y))`` at ``--set press=200N``:
    the task's own robot (its default, the AdeptOne) gives the start pose's push, so plain
    `chamfer validate` warns as ``--robot adeptone`` does (once); on another robot the clip
    adapts the file to it; at the file's own 20 N nothing binds."""
    from chamfer import cli

    path = str(TASKS / "multi_tier.yaml")
    extra = ["--robot", robot] if robot else []
    assert cli.main(["validate", path, "--set", "press=200N", *extra]) == 0
    err = capsys.readouterr().err
    hits = [line for line in err.splitlines() if "never runs" in line]
    assert hits == ([f"{path}:89:3: warning: state 'approach': its entry 'press = min(press, 0.5 * min(push_x, "
                     "push_y))' makes press 26.66 N where it is written 200 N (the adeptone at the start pose): "
                     "the value as written never runs"] if warned else []), err
    assert cli.main(["validate", path, "--set", "press=200N", "--strict", *extra]) == (2 if warned else 0)
    capsys.readouterr()
    assert cli.main(["validate", path, *extra]) == 0
    assert "never runs" not in capsys.readouterr().err


# -- the law the robot runs ----------------------------------------------------------
def test_max_stiffness_is_the_bound_the_kinova_law_applies(kinova_peg, adeptone_peg):
    """{robot: max_stiffness.rz} is what current_impedance's gain limit leaves of a stiff
    yaw at the start pose; the AdeptOne's flange holds far more than any task asks."""
    import pinocchio as pin

    from chamfer.controllers import REGISTRY
    from chamfer.hardware import ROBOTS
    from chamfer.run import task_world

    at = kinova_peg
    task = load_task(TASKS / "peg_in_hole.yaml")
    frame, scene, start = task_world(task, task.scene.seed)
    robot = ROBOTS["kinova"](scene, start)
    try:
        law = REGISTRY["current_impedance"](robot.model, at.kin, robot.dt, robot.friction, robot.effort_limit)
        Minv = pin.computeMinverse(robot.model, law.data, at.q)
        A = at.J @ Minv @ at.J.T
        behaviour = type("B", (), {"stiffness": np.full(4, 1e6), "damping": np.full(4, 1e-3)})()
        held = [1.0] * (law.n_task - 4)  # the rotations it holds: not asked about here
        k, _ = law._gains(np.diag([*np.diag(A), *held]), behaviour)
    finally:
        robot.close()
    assert at.value("max_stiffness.rz") == pytest.approx(k[3], rel=1e-9)
    assert at.value("max_stiffness.rz") < 20       # a light wrist: below the thesis tasks' spring
    assert adeptone_peg.value("max_stiffness.rz") > 100
    assert adeptone_peg.value("max_stiffness.x") > 50000


NAC_PARAMS = "  type: nac\n  servo_bandwidth: 12 Hz\n  params: {friction_mode: torque}"


def test_a_law_parameter_the_kinova_law_lacks_is_refused_where_written(tmp_path):
    path, line = variant(tmp_path, "  type: nac", NAC_PARAMS)
    task = load_task(path)
    errors, _ = refused(task, "kinova")
    assert len(errors) == 1, errors  # friction_mode is the Kinova law's too: it carries over
    assert errors[0].startswith(f"{path}:{line + 1}:3: controller parameter 'servo_bandwidth'")
    assert "runs 'nac' as 'current_impedance'" in errors[0]
    assert refused(task, "adeptone") == ([], [])  # NAC itself has it


def test_the_kinova_law_never_drops_a_parameter_silently():
    from chamfer.controllers import REGISTRY

    at = measure(load_task(TASKS / "peg_in_hole.yaml"), "kinova")
    with pytest.raises(ValueError, match="servo_bandwidth"):
        REGISTRY["current_impedance"](at.model, at.kin, 0.001, np.zeros(6), np.ones(6),
                                      servo_bandwidth=12.0)


class _Room:
    """A robot at its start pose with the room given per direction (no model: ms)."""

    name, axes, pose = "kinova", ("x", "y", "z", "rz"), np.array([0.3, 0.0, 0.1, 0.0])

    def __init__(self, **room):
        self.room = {way: Limit(metres, None, why) for way, (metres, why) in room.items()}

    def travel(self, axis, sign):
        return self.room[f"{'+-'[sign < 0]}{axis}"]


def test_one_radius_too_large_is_one_located_line_naming_the_worst_direction(tmp_path):
    """``max_radius: 1e9 mm`` is one value: one finding at it, the direction with the
    least room first with its numbers, the other short directions after it."""
    path, line = variant(tmp_path, "max_radius: 23 mm", "max_radius: 1e9 mm")
    stretch, box = "the arm's full stretch", "the workspace's 0.25 m"
    at = _Room(**{"+x": (0.145, stretch), "-x": (0.25, box), "+y": (0.25, box), "-y": (0.25, box)})
    (d,) = [d for d in task_demands(load_task(path), at) if d.what == "spiral radius"]
    f = CHECKS[d.kind](d, at)
    assert (f.level, f.loc.line) == ("error", line)
    assert f.message == ("spiral radius 1000000000 mm, the kinova reaches 145 mm along +x from the start "
                         "pose (the arm's full stretch); 250 mm along -x, +y, -y (the workspace's 0.25 m)")
    # within the room one way and near it another: a warning naming only that one
    at = _Room(**{"+x": (0.145, stretch), "-x": (0.02, box), "+y": (0.25, box), "-y": (0.25, box)})
    d = d.__class__(d.kind, d.axis, 0.019, d.loc, d.what)
    f = CHECKS[d.kind](d, at)
    assert (f.level, f.message) == ("warning", "spiral radius 19 mm, the kinova reaches 20 mm along -x "
                                               "from the start pose (the workspace's 0.25 m)")
    d = d.__class__(d.kind, d.axis, 0.01, d.loc, d.what)
    assert CHECKS[d.kind](d, at) is None


def test_a_value_an_action_gives_is_checked_and_a_guarded_one_under_its_guard(tmp_path):
    """``push = 200 N`` on entering the insert (or on the transition into it) is a value
    the press will ask: a demand at the press's line, named with the action. Behind an
    ``if:`` the start pose cannot judge (``z0`` is the run's) it is asked too, named with
    its guard and marked guarded (a warning at most, below); ``push = push + 1 N`` reads
    a variable the run changes: not guessed."""
    text = PEG.replace("  depth: 9 mm", "  depth: 9 mm\n  push: 20 N")
    insert = INSERT.replace("-20 N", '"-push"')
    text = text.replace(INSERT, insert)
    found = "- {on: force_dropped, do: [z0 = z], to: insert}"

    def presses(old, new):
        path, _ = variant(tmp_path, old, new, text)
        return {(d.value, d.what, d.loc.line) + ((True,) if d.guarded else ())
                for d in task_demands(load_task(path), _Room())
                if d.what.endswith("press force") and d.loc.line > 50}

    line = text[:text.index(insert)].count("\n") + 1
    assert presses(insert, "entry: [push = 200 N]\n    " + insert) == {
        (-20.0, "press force", line + 1), (-200.0, "with push = 200 N, press force", line + 1)}
    assert presses(found, found.replace("z0 = z", "z0 = z, push = 200 N")) == {
        (-20.0, "press force", line), (-200.0, "with push = 200 N, press force", line)}
    assert presses(found, found.replace("do: [z0 = z]", "if: z0 < 1 mm, do: [push = 200 N]")) == {
        (-20.0, "press force", line), (-200.0, "with push = 200 N (if z0 < 1 mm), press force", line, True)}
    assert presses(found, found.replace("z0 = z", "push = push + 1 N")) == {(-20.0, "press force", line)}


def test_a_guard_the_start_pose_decides_includes_or_excludes_its_value(tmp_path):
    """A guard's operands that read only what the start pose knows (a variable no action
    changes, the pose, the wrist's room) are judged there: one false leaves the value out,
    all true ask it as if unguarded; an operand the run decides (``z0``) makes it guarded."""
    text = PEG.replace("  depth: 9 mm", "  depth: 9 mm\n  push: 20 N\n  soft: true")
    insert = INSERT.replace("-20 N", '"-push"')
    text = text.replace(INSERT, insert)
    found = "- {on: force_dropped, do: [z0 = z], to: insert}"

    def asked(guard):
        path, _ = variant(tmp_path, found, found.replace("do: [z0 = z]", f"if: {guard}, do: [push = 200 N]"), text)
        return {(d.what, d.guarded) for d in task_demands(load_task(path), _Room())
                if d.value == -200.0 and d.what.endswith("press force")}

    assert asked("not soft") == set()                             # false at the start: left out
    assert asked("soft and z0 < 1 mm") == {("with push = 200 N (if soft and z0 < 1 mm), press force", True)}
    assert asked("not soft and z0 < 1 mm") == set()               # one known operand false
    assert asked("soft and z > 0.05 m") == {("with push = 200 N, press force", False)}  # the pose: z = 0.1 m
    assert asked("soft and z > 0.2 m") == set()
    assert asked("soft or z0 < 1 mm") == {("with push = 200 N (if soft or z0 < 1 mm), press force", True)}


def test_a_guarded_demand_beyond_the_robot_is_a_warning(tmp_path, kinova_peg):
    """The press's 200 N behind ``if: z0 < 1 mm`` is beyond the Gen3 Lite; the run may
    never take it: a warning at the press, naming the guard (unguarded, an error)."""
    text = PEG.replace("  depth: 9 mm", "  depth: 9 mm\n  push: 20 N").replace(INSERT, INSERT.replace("-20 N", '"-push"'))
    found = "- {on: force_dropped, do: [z0 = z], to: insert}"
    for guard, level in (("if: z0 < 1 mm, ", "warning"), ("", "error")):
        path, _ = variant(tmp_path, found, found.replace("do: [z0 = z]", f"{guard}do: [push = 200 N]"), text)
        (f,) = [f for f in check(load_task(path), kinova_peg) if "push = 200 N" in f.message]
        assert f.level == level and ("(if z0 < 1 mm)" in f.message) == bool(guard), f


def test_the_mazes_half_turn_goes_the_way_its_guard_gives_the_wrist_room(tmp_path):
    """keyed_maze's ``turn = -180 deg`` waits behind ``rz_room_up < rz_room_down``: at the
    Gen3 Lite's start pose the wrist has more room up, so the turn down is not asked (it
    would be 180 deg against 65 deg of room). With that operand one the run decides (the
    force's sign, say), the turn down is asked, as a warning naming the guard."""
    text = (TASKS / "keyed_maze.yaml").read_text()
    task = load_task(TASKS / "keyed_maze.yaml")
    at = measure(task, "kinova")
    assert at.rz_room(1).value > at.rz_room(-1).value
    assert not [f for f in check(task, at) if "turn = -180 deg" in f.message]
    for old, new in ((" rz_room_up >= rz_room_down, do: [turn = 180 deg]", " fz >= 0 N, do: [turn = 180 deg]"),
                     (" rz_room_up < rz_room_down, do: [turn = -180 deg]", " fz < 0 N, do: [turn = -180 deg]")):
        assert text.count(old) == 1
        text = text.replace(old, new)
    path = tmp_path / "maze.yaml"
    path.write_text(text)
    found = [f for f in check(load_task(path), at) if "turn = -180 deg" in f.message]
    assert found and all(f.level == "warning" and "(if above == 'DS' and not flipped and fz < 0 N)" in f.message
                         for f in found), found


def test_a_gain_expression_not_positive_at_the_start_is_a_warning_at_it(tmp_path, adeptone_peg):
    """``z: z0 / depth * 2000 N/m`` is 0 N/m with z0 at its start value: entering the state
    would fault the run; ``validate`` says so where it is written, as a warning (the
    state's own ``entry:`` may set z0 first). Positive there, nothing."""
    for value, warned in (("z0 / depth * 2000 N/m", True), ("(z0 + depth) / depth * 2000 N/m", False)):
        path, line = variant(tmp_path, INSERT, INSERT[:-1] + f", stiffness: {{z: '{value}'}}}}")
        found = [f for f in check(load_task(path), adeptone_peg) if "not positive" in f.message]
        assert [(f.level, f.loc.line) for f in found] == ([("warning", line)] if warned else []), found
        if warned:
            assert found[0].message == (f"state 'insert': z stiffness {value} is 0 at the start pose, "
                                        "not positive: entering it would fault the run")
