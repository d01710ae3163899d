"""Loader errors point at the right line with a clear message: broken copies of the
reference task, one fault each."""

from dataclasses import replace
from pathlib import Path

import pytest

from chamfer.automata.errors import TaskError
from chamfer.automata.loader import load_task
from chamfer.automata.validate import validate

DATA = Path(__file__).parent / "data"
REFERENCE = (DATA / "peg_in_hole.yaml").read_text()
REPO_TASKS = Path(__file__).parent.parent / "tasks"


def broken(tmp_path, old, new):
    """Copy of the reference with ``old`` (unique) replaced; returns (path, line of new)."""
    assert REFERENCE.count(old) == 1, old
    text = REFERENCE.replace(old, new)
    path = tmp_path / "task.yaml"
    path.write_text(text)
    first = new.strip().splitlines()[0] if new.strip() else new
    line = text[:text.index(new)].count("\n") + 1 + new[:new.index(first)].count("\n") if new else 0
    return path, line


def load_error(path, **kw) -> TaskError:
    with pytest.raises(TaskError) as info:
        load_task(path, **kw)
    return info.value


def test_reference_task_loads():
    t = load_task(DATA / "peg_in_hole.yaml")
    assert t.name == "peg-in-hole" and t.robot == "adeptone"
    assert t.axes == ("x", "y", "z", "rz")
    assert t.controller.stiffness == {"x": 2000.0, "y": 2000.0, "z": 2000.0, "rz": 20.0}
    assert t.controller.damping["z"] == 600.0 and t.controller.damping["rz"] == 2.0
    assert t.scene.params["hole_diameter"] == pytest.approx(0.058)
    assert t.task_frame_origin == pytest.approx((0.55, 0.25, 0.40))
    assert t.start == pytest.approx({"x": 0.0, "y": 0.0, "z": 0.025, "rz": 0.0})
    assert t.variables == pytest.approx({"z0": 0.0, "depth": 0.009})
    assert set(t.detectors) == {"contact", "force_dropped", "inserted", "too_long"}
    assert t.detectors["contact"].options["hold"] == pytest.approx(0.020)
    assert t.initial == "approach"
    assert list(t.states) == ["approach", "search", "insert", "accept", "fault"]
    search = t.states["search"]
    assert search.behaviour.skill == "spiral"
    assert search.behaviour.params == pytest.approx(
        {"clearance": 0.0035, "speed": 0.015, "max_radius": 0.023})
    assert search.behaviour.force == {"z": -10.0}
    ins = t.states["insert"].transitions
    assert [tr.on for tr in ins] == ["inserted", "contact", "too_long"]
    assert ins[1].resume and ins[1].guard.text == "abs(z0 - z) < 2 mm"
    assert ins[1].loc.line == 56
    assert t.states["accept"].final and t.states["fault"].final
    sc = t.scenarios[0]
    assert sc.name == "nominal" and sc.seeds == list(range(1, 11))
    assert sc.expect.outcome == "accept" and sc.expect.time_below == 30.0
    assert sc.expect.visited == ["approach", "search", "insert", "accept"]


@pytest.mark.skipif(not (REPO_TASKS / "peg_in_hole.yaml").exists(), reason="no tasks/")
def test_repo_tasks_load_without_warnings():
    for path in sorted(REPO_TASKS.glob("*.yaml")):
        load_task(path)
    assert validate(REPO_TASKS / "peg_in_hole.yaml") == []


CASES = [
    # (old, new, message fragment)
    ("scenarios:", "colour: red\nscenarios:", "unknown key 'colour' in task file"),
    ("skill: spiral", "skill: spirl", "unknown skill 'spirl'"),
    ("clearance: 3.5 mm", "clearence: 3.5 mm", "skill 'spiral' has no parameter 'clearence'"),
    ("speed: 15 mm/s", "speed: 15 mm", "spiral speed expects m/s, got mm"),
    ("{x: 2000 N/m, y: 2000 N/m", "{x: 2000 mm, y: 2000 N/m", "x stiffness expects N/m, got mm"),
    ("rz: 20 N*m/rad", "rz: 20 N/m", "rz stiffness expects N*m/rad, got N/m"),
    ("z: 600 N*s/m", "z: 600 N*s", "z damping expects N*s/m, got N*s"),
    ("z: 600 N*s/m", "z: 600 N*s/q", "unknown unit 'N*s/q'"),
    ("{on: force_dropped,", "{on: force_drop,", "unknown event 'force_drop'"),
    ("{on: inserted, to: accept}", "{on: inserted, to: acept}", "unknown state 'acept'"),
    ("initial: approach", "initial: aproach", "initial state 'aproach'"),
    ("{signal: fz, above: 8 N", "{signal: fzz, above: 8 N", "unknown name 'fzz'"),
    ("{signal: fz, above: 8 N", "{signal: fz, above: 8 mm", "expects force, got length"),
    ("hold: 30 ms}", "hold: 30 mm}", "hold expects s, got mm"),
    ("{after: 60 s}", "{after: 60}", "after expects s, got a plain number"),
    ("{on: contact, do: [z0 = z]", "{on: contact, do: [z1 = z]", "cannot assign to 'z1'"),
    ("if: abs(z0 - z) < 2 mm", "if: abs(zz - z) < 2 mm", "unknown name 'zz'"),
    ("if: abs(z0 - z) < 2 mm", "if: __import__('os')", "function '__import__' not allowed"),
    ("if: abs(z0 - z) < 2 mm", "if: ().__class__", "not allowed"),
    ("if: abs(z0 - z) < 2 mm", "if: z.real > 0", "attribute access not allowed"),
    ("force: {z: -10 N}", "force: {rx: -10 N}", "axis 'rx' is not an axis of the robot"),
    ("force: {z: -10 N}", "force: {z: -10 mm}", "z force expects N, got mm"),
    ("params: {axis: z, force: -15 N}", "params: {axis: q, force: -15 N}", "'q' is not an axis"),
    ("  fault: {final: true}", "  fail: {final: true}", "missing final state 'fault'", "states:"),
    ("  accept: {final: true}", "  accept: {}", "missing final state 'accept'", "  accept: {}"),
    ("stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}",
     "stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m}", "missing rz",
     "  stiffness: {x"),
    ("  type: nac", "  type: nacc", "unknown controller type 'nacc'"),
    ("robot: adeptone", "robot: puma", "unknown robot 'puma'"),
    ("  depth: 9 mm", "  depth: 9 mm\n  z0: 1 mm", "duplicate key 'z0'", "  z0: 1 mm"),
    ("  depth: 9 mm", "  fz: 9 mm", "has the name of a signal"),
    ("  too_long:      {after: 60 s}", "  too_long:      {afterwards: 60 s}", "cannot tell its kind"),
    ("  too_long:      {after: 60 s}", "  too_long:      {after: 60 s, hold: 1 s}", "unknown key 'hold'"),
    ("  inserted:      {signal: z0 - z, above: depth}",
     "  inserted:      {signal: z0 - z, above: depth, below: 1 mm}", "exactly one of"),
    ("    transitions:\n      - {on: inserted",
     "    transition:\n      - {on: inserted", "unknown key 'transition' in state 'insert'"),
    ("resume: true}", "resume: yes please}", "resume must be true or false"),
    ("  insert:\n", "  in.sert:\n", "must not contain '.'"),
    ("outcome: accept", "outcome: success", "outcome must be one of"),
    ("visited: [approach, search, insert, accept]", "visited: [approach, serch, insert, accept]",
     "unknown state 'serch'"),
    ("visited: [approach, search, insert, accept]", "visited: [approach, {initial: []}, accept]",
     "expect visited: a state is named by a string, got a mapping"),
    ("time_below: 30 s", "time_below: 30 N", "time_below expects s, got N"),
    ("time_below: 30 s", "time_below: {adeptone: 30 s, ur5: 9 s}", "time_below: unknown robot 'ur5'"),
    ("time_below: 30 s", "time_below: {kinova: 45 s}", "time_below: no value for the file's robot 'adeptone'"),
    ("time_below: 30 s", "time_below: {adeptone: 30 s, kinova: 40 s, kinova_gen3_lite: 45 s}",
     "time_below: kinova given twice ('kinova_gen3_lite' is its alias)"),
    # visited, events and outcome per robot: the same resolution, each value read as the plain one
    ("visited: [approach, search, insert, accept]",
     "visited: {adeptone: [approach, accept], ur5: [approach]}", "visited: unknown robot 'ur5'"),
    ("visited: [approach, search, insert, accept]", "visited: {kinova: [approach, accept]}",
     "visited: no value for the file's robot 'adeptone'"),
    ("visited: [approach, search, insert, accept]",
     "visited: {adeptone: [approach, accept], kinova: [approach, serch]}",
     "expect visited on kinova: unknown state 'serch'"),
    ("outcome: accept", "outcome: {adeptone: accept, kinova: success}",
     "outcome on kinova must be one of accept, fault, got 'success'"),
    ("outcome: accept", "outcome: {kinova: fault}", "outcome: no value for the file's robot 'adeptone'"),
    ("outcome: accept", "outcome: accept, events: {adeptone: [contact], kinova: [contakt]}",
     "expect events on kinova: unknown event 'contakt'"),
    ("time_below: 30 s", "time_below: {adeptone: 30 s, kinova: 45 N}", "time_below on kinova expects s"),
    ("    seeds: [1, 2", "    seeds: [1.5, 2", "seed must be an integer"),
    ("{on: done, to: fault}", "{on: done, to: fault, after: 1}", "unknown key 'after' in transition"),
    ("      params: {clearance: 3.5 mm, speed: 15 mm/s, max_radius: 23 mm}",
     "      params: {speed: 15 mm/s, max_radius: 23 mm}", "needs parameter 'clearance'",
     "      params: {speed"),
]


@pytest.mark.parametrize("case", CASES, ids=[c[2][:40] for c in CASES])
def test_error_line_and_message(tmp_path, case):
    old, new, message = case[:3]
    path, line = broken(tmp_path, old, new)
    if len(case) > 3:  # the error points at another line than the edit's first one
        lines = path.read_text().splitlines()
        line = next(i for i, x in enumerate(lines, 1) if x.startswith(case[3]))
    err = load_error(path)
    assert message in err.message
    assert err.file == str(path)
    assert err.line == line, str(err)
    s = str(err)
    assert s.startswith(f"{path}:{err.line}:{err.col}: ") and "\n" not in s


def test_error_column_points_at_value(tmp_path):
    path, line = broken(tmp_path, "{on: inserted, to: accept}", "{on: inserted, to: acept}")
    err = load_error(path)
    text = path.read_text().splitlines()[line - 1]
    assert text[err.col - 1:].startswith("acept")


def test_yaml_syntax_error_has_line(tmp_path):
    path, line = broken(tmp_path, "{on: too_long, to: fault}\n  search:",
                        "{on: too_long, to: fault\n  search:")
    err = load_error(path)
    assert "YAML syntax error" in err.message
    assert line <= err.line <= line + 3


def test_on_is_not_a_boolean():
    # YAML 1.1 reads `on` as true; the loader must keep it a key
    t = load_task(DATA / "peg_in_hole.yaml")
    assert t.states["approach"].transitions[0].on == "contact"


def test_overrides(tmp_path):
    t = load_task(DATA / "peg_in_hole.yaml",
                  overrides={"scene.seed": "7", "variables.depth": "8 mm",
                             "states.search.behaviour.params.speed": "20 mm/s"})
    assert t.scene.seed == 7
    assert t.variables["depth"] == pytest.approx(0.008)
    assert t.states["search"].behaviour.params["speed"] == pytest.approx(0.020)
    err = load_error(DATA / "peg_in_hole.yaml", overrides={"variables.depth": "8 furlong"})
    assert err.file == "<override variables.depth>"
    err = load_error(DATA / "peg_in_hole.yaml", overrides={"nothing.here": "1"})
    assert "no 'nothing'" in err.message


def test_missing_file(tmp_path):
    err = load_error(tmp_path / "nope.yaml")
    assert "cannot read" in err.message and err.line == 1


def test_nested_states_load(tmp_path):
    text = REFERENCE.replace("""  search:
    behaviour:""", """  search:
    initial: boundary
    states:
      boundary:
        behaviour: {skill: hold}
        transitions:
          - {on: contact, to: spiral_search}
      spiral_search:
        behaviour: {skill: spiral, params: {clearance: 3.5 mm, max_radius: 23 mm}}
        transitions:
          - {on: done, to: fault}
    behaviour:""")
    path = tmp_path / "nested.yaml"
    path.write_text(text)
    t = load_task(path)
    s = t.states["search"]
    assert s.initial == "boundary" and list(s.states) == ["boundary", "spiral_search"]
    assert s.states["spiral_search"].path == "search.spiral_search"
    bad = text.replace("initial: boundary", "initial: boundry")
    path.write_text(bad)
    assert "initial 'boundry' is not a substate" in load_error(path).message


def test_validate_warnings(tmp_path):
    text = REFERENCE.replace("  accept: {final: true}", """  limbo:
    behaviour: {skill: hold}
  orphan:
    behaviour: {skill: hold}
    transitions:
      - {on: too_long, to: fault}
  accept: {final: true}""").replace("      - {on: done, to: fault}", "      - {on: done, to: limbo}")
    path = tmp_path / "warn.yaml"
    path.write_text(text)
    w = validate(path)
    assert any("'orphan' is unreachable" in x for x in w), w
    assert any("'limbo' is not final and has no outgoing transition" in x for x in w), w
    assert not any("'limbo' is unreachable" in x for x in w)
    assert all(x.startswith(f"{path}:") for x in w)


def test_a_variable_can_start_from_a_scene_parameter(tmp_path):
    path, _ = broken(tmp_path, "  depth: 9 mm", "  depth: {scene: plate_thickness}")
    t = load_task(path)
    assert t.scene_variables == {"depth": "plate_thickness"}
    assert t.variables["depth"] == pytest.approx(0.011) and t.variable_kinds["depth"] == "length"
    # --set of the scene parameter moves the variable with it; --set of the variable unbinds it
    assert load_task(path, {"scene.params.plate_thickness": "8 mm"}).variables["depth"] == pytest.approx(0.008)
    assert load_task(path, {"depth": "6 mm"}).scene_variables == {}


@pytest.mark.parametrize("new,message", [
    ("{scene: plate_thicknes}", "no scene parameter 'plate_thicknes'"),
    ("{scene: plate_thickness, x: 1}", "a mapping is not a value"),
    ("{scene: 3}", "a mapping is not a value"),
])
def test_a_scene_bound_variable_names_a_real_parameter(tmp_path, new, message):
    path, line = broken(tmp_path, "  depth: 9 mm", f"  depth: {new}")
    e = load_error(path)
    assert e.line == line and message in str(e)


def test_the_run_starts_a_scene_bound_variable_from_the_scene_it_builds():
    from chamfer.run import Run

    task = load_task(REPO_TASKS / "multi_tier.yaml")
    assert Run(task, seed=1).executor.variables["layers"] == 6
    assert Run(task, seed=1, scene_params={"layers": 2}).executor.variables["layers"] == 2


def test_a_bound_per_robot_is_the_files_robots_value_and_each_robots_own(tmp_path):
    path, _ = broken(tmp_path, "time_below: 30 s", "time_below: {adeptone: 30 s, kinova_gen3_lite: 45 s}")
    ex = load_task(path).scenarios[0].expect
    assert ex.time_below == 30.0 and ex.per_robot == {"time_below": {"adeptone": 30.0, "kinova": 45.0}}
    assert ex.on("kinova").time_below == 45.0 and ex.on("adeptone").time_below == 30.0
    assert ex.on("kinova").visited == ex.visited          # only the per-robot bounds change
    plain = load_task(DATA / "peg_in_hole.yaml").scenarios[0].expect
    assert plain.per_robot == {} and plain.on("kinova") is plain   # one value: every robot's


def test_a_path_events_or_outcome_per_robot_is_each_robots_own_and_unheld_where_left_out(tmp_path):
    """visited, events and outcome per robot go through the same resolution as a bound:
    the file's robot's value is the field's, another robot's replaces it on that robot,
    and a robot the mapping leaves out is held to none of it (exact goes with its list)."""
    path, _ = broken(tmp_path, "outcome: accept, time_below: 30 s",
                     "outcome: {adeptone: accept, kinova_gen3_lite: fault}, time_below: 30 s, exact: true,\n"
                     "             events: {adeptone: [contact, inserted], kinova: [contact]}")
    text = path.read_text().replace("visited: [approach, search, insert, accept]",
                                    "visited: {adeptone: [approach, search, insert, accept], kinova: [approach, fault]}")
    path.write_text(text)
    ex = load_task(path).scenarios[0].expect
    assert (ex.outcome, ex.visited, ex.events) == ("accept", ["approach", "search", "insert", "accept"],
                                                    ["contact", "inserted"])
    kin = ex.on("kinova")
    assert (kin.outcome, kin.visited, kin.events, kin.exact) == ("fault", ["approach", "fault"], ["contact"], True)
    assert ex.on("adeptone") == replace(ex)
    # a robot none of the mappings names: nothing of them held, exact with no list neither
    other = replace(ex, per_robot={k: {"adeptone": v["adeptone"]} for k, v in ex.per_robot.items()}).on("kinova")
    assert (other.outcome, other.visited, other.events, other.exact) == (None, [], [], False)
    assert other.time_below == 30.0 and other.peak_force_below == ex.peak_force_below   # plain: every robot's


def test_exact_per_robot_makes_only_that_robots_path_exact(tmp_path):
    """``exact: {adeptone: true, kinova: false}``: the AdeptOne's list is its whole path,
    the Kinova's (not traced) stays a subsequence; a robot left out is not held exact."""
    path, _ = broken(tmp_path, "outcome: accept, time_below: 30 s",
                     "outcome: accept, time_below: 30 s, exact: {adeptone: true, kinova: false}")
    path.write_text(path.read_text().replace(
        "visited: [approach, search, insert, accept]",
        "visited: {adeptone: [approach, search, insert, accept], kinova: [search, accept]}"))
    ex = load_task(path).scenarios[0].expect
    assert ex.exact is True and ex.on("adeptone").exact is True
    kin = ex.on("kinova")
    assert (kin.visited, kin.exact) == (["search", "accept"], False)
    other = replace(ex, per_robot={k: {"adeptone": v["adeptone"]} for k, v in ex.per_robot.items()}).on("kinova")
    assert other.exact is False


def test_a_scenario_may_expect_the_supervisors_fault_event(tmp_path):
    """``events: [fault]``: the supervisor's fault (automata/executor.py) is an event a
    scenario may expect beside the file's detectors and ``done``; a misspelt one is not."""
    path, _ = broken(tmp_path, "outcome: accept, time_below: 30 s",
                     "outcome: fault, time_below: 30 s, events: [contact, done, fault]")
    assert load_task(path).scenarios[0].expect.events == ["contact", "done", "fault"]
    path, line = broken(tmp_path, "outcome: accept, time_below: 30 s", "outcome: fault, time_below: 30 s, events: [faults]")
    e = load_error(path)
    assert e.line == line and "faults" in str(e)


@pytest.mark.parametrize("edit, message", [
    ("exact: {adeptone: true, kinova: 1}", "exact on kinova must be true or false, got 1"),
    ("exact: {kinova: true}", "exact: no value for the file's robot 'adeptone'"),
])
def test_exact_per_robot_refusals(tmp_path, edit, message):
    path, line = broken(tmp_path, "outcome: accept, time_below: 30 s",
                        f"outcome: accept, time_below: 30 s, {edit}")
    e = load_error(path)
    assert e.line == line and message in str(e)
