"""What the loader refuses, and what it reads, section by section: each case a copy of
the reference task with one edit, and the exact ``line:col: message`` it must give, the
place found in the edited text (so a case says *where* as well as *what*)."""

import math
from types import SimpleNamespace

import pytest

from chamfer.automata.errors import TaskError
from chamfer.automata.loader import load_task
from chamfer.automata.robot_values import ROBOT_VALUES
from chamfer.automata.validate import validate
from test_automata_loader import REFERENCE

CONTROLLER = REFERENCE[REFERENCE.index("controller:"):REFERENCE.index("\nscene:")]
SCENARIO = "  - name: nominal\n    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n"


def edited(tmp_path, old, new):
    assert old == new == "" or REFERENCE.count(old) == 1, old
    path = tmp_path / "task.yaml"
    path.write_text(REFERENCE.replace(old, new))
    return path


def place(path, needle, nth=0):
    """``line:col`` of the ``nth`` occurrence of ``needle`` in the file (1-based)."""
    text = path.read_text()
    i = -1
    for _ in range(nth + 1):
        i = text.index(needle, i + 1)
    line = text.count("\n", 0, i) + 1
    return f"{line}:{i - text.rfind(chr(10), 0, i)}"


def refusal(path, **kw) -> str:
    with pytest.raises(TaskError) as info:
        load_task(path, **kw)
    e = info.value
    assert e.file == str(path)
    return f"{e.line}:{e.col}: {e.message}"


# (old, new, the text the error points at, its message)
CASES = {
    "controller_not_a_mapping": (
        CONTROLLER, "controller: nac\n", "nac\n",
        "controller must be a mapping (key: value), got 'nac'"),
    "law_param_not_finite": (
        "  type: nac ", "  type: nac\n  params: {friction_threshold: .inf}\n ",
        ".inf", "controller 'nac' parameter 'friction_threshold': expected a finite value, got inf"),
    "law_param_under_params_unknown": (
        "  type: nac ", "  type: nac\n  params: {springz: robot}\n ",
        "springz", "unknown parameter 'springz' of controller 'nac' (known: friction_mode, "
        "friction_threshold, torque_rate, springs, servo_bandwidth, servo_damping, "
        "friction_velocity, max_model_lead, exact_model_lead); did you mean 'springs'?"),
    "law_param_given_twice": (
        "  type: nac ", "  type: nac\n  springs: robot\n  params: {springs: model}\n ",
        "springs: model", "controller parameter 'springs' given twice"),
    "name_not_a_string": (
        "name: peg-in-hole", "name: [peg]", "[peg]", "name must be a string"),
    "max_time_zero": (
        "initial: approach", "max_time: 0 s\ninitial: approach", "0 s\ninitial",
        "max_time must be positive, got '0 s'"),
    "variable_bad_name": (
        "  depth: 9 mm ", "  9depth: 9 mm ", "9depth",
        "variable name '9depth' must be a name (letters, digits, '_', starting with a letter)"),
    "variable_mapping_in_a_list": (
        "  depth: 9 mm ", "  depth: [1, {a: 2}] ", "{a: 2}",
        "variable 'depth': a mapping is not a value (use a number, a value with units, "
        "true/false, a string or a list)"),
    "variable_mapping": (
        "  depth: 9 mm ", "  depth: {a: 2} ", "{a: 2}",
        "variable 'depth': a mapping is not a value (use a number, a value with units, "
        "true/false, a string, a list, {scene: <scene parameter>} or {robot: <robot value>})"),
    "variable_unknown_robot_value": (
        "  depth: 9 mm ", "  depth: {robot: reech} ", "reech",
        "variable 'depth': no robot value 'reech' (robot values: " + ", ".join(ROBOT_VALUES)
        + "); did you mean 'reach'?"),
    "template_not_a_mapping": (
        "initial: approach", "behaviours:\n  push: 3\ninitial: approach", "3\ninitial",
        "behaviour template 'push' must be a mapping (key: value), got 3"),
    "injection_signal_not_a_name": (
        SCENARIO, SCENARIO + "    inject: [{at: 1 s, signal: 3, value: 0 N}]\n", "3, value",
        "injection signal must be a name, got 3"),
    "injection_offset_not_finite": (
        SCENARIO, SCENARIO + "    inject: [{at: 1 s, signal: fz, add: .inf}]\n", ".inf",
        "injection add: expected a finite value, got inf"),
    "scenario_seed_negative": (
        "    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]", "    seed: -1", "-1\n",
        "seed must be an integer >= 0, got -1"),
    "trials_seed_negative": (
        "    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]", "    trials: 3\n    seed: -2", "-2\n",
        "seed must be an integer >= 0, got -2"),
    "merge_key": (
        "  too_long:      {after: 60 s}", "  too_long: {<<: {after: 60 s}}", "<<",
        "YAML merge keys (<<) are not allowed in task files"),
    "set_tag": (
        "  depth: 9 mm ", "  depth: !!set {a: null} ", "!!set",
        "YAML tag 'tag:yaml.org,2002:set' is not allowed in task files"),
    "omap_tag": (
        "  depth: 9 mm ", "  depth: !!omap [{a: 1}] ", "!!omap",
        "YAML tag 'tag:yaml.org,2002:omap' is not allowed in task files"),
}


CASES |= {
    "task_frame_origin_of_two": (
        "  origin: [0.55 m, 0.25 m, 0.40 m]", "  origin: [0.55 m, 0.25 m]", "[0.55 m, 0.25",
        "task_frame origin must be a list of 3 lengths [x, y, z]"),
    "task_frame_yaw_a_force": (
        "  origin: [0.55 m, 0.25 m, 0.40 m]", "  origin: [0.55 m, 0.25 m, 0.40 m]\n  yaw: 3 N", "3 N\n",
        "task_frame yaw expects rad, got N"),
    "template_bad_name": (
        "initial: approach", "behaviours:\n  9push: {skill: press, params: {axis: z, force: -5 N}}\n"
        "initial: approach", "9push",
        "behaviour template name '9push' must be a name (letters, digits, '_', starting with a letter)"),
    "success_rate_not_a_mapping": (
        "    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n    expect: {",
        "    trials: 4\n    expect: {success_rate: 0.9, ", "0.9",
        "success_rate must be a mapping (key: value), got 0.9"),
    "expect_unknown_event": (
        "visited: [approach, search, insert, accept]}", "events: [contact, contakt]}", "contakt",
        "expect events: unknown event 'contakt'; did you mean 'contact'?"),
    "states_not_a_mapping": (
        REFERENCE[REFERENCE.index("states:\n"):REFERENCE.index("\nscenarios:")], "states: [approach]\n",
        "[approach]", "states must be a mapping (key: value), got a list"),
}


APPROACH = "behaviour: {skill: press, params: {axis: z, force: -15 N}}"
STALL = "  stuck: {stall: vz, below: 1 mm/s, force: fz, above: 5 N, "


def nested(levels: int) -> str:
    """The reference's states with a state ``deep`` whose substates go ``levels`` down."""
    text = "  fault: {final: true}\n  deep:\n"
    for i in range(levels):
        ind = "  " * (2 + 2 * i)
        text += f"{ind}initial: n{i}\n{ind}states:\n{ind}  n{i}:\n"
    return text + "  " * (2 + 2 * levels) + "transitions: [{on: too_long, to: fault}]\n"


CASES |= {
    "direction_unknown": (
        APPROACH, "behaviour: {skill: sweep, params: {direction: +z}}", "+z}",
        "sweep direction: '+z' is not a direction (+x, -x, +y, -y)"),
    "torque_above_the_wrist": (  # under the 200 N force limit: checked as a torque
        APPROACH, "behaviour: {skill: press, params: {axis: rz, force: -150 N*m}}", "-150 N*m",
        "press force -150 N·m: 150 N·m is above the 4.394 N·m the adeptone's wrist can exert"),
    "substates_without_initial": (
        "  fault: {final: true}", "  fault: {final: true}\n  spare: {states: {s1: {}}}", "states: {s1",
        "state 'spare' has substates but no 'initial'"),
    "states_nested_17_levels": (
        "  fault: {final: true}\n", nested(17), "n16:", "states nested deeper than 16 levels"),
    "hold_negative": (
        "hold: 20 ms}", "hold: -20 ms}", "-20 ms", "hold must not be negative"),
    "hysteresis_of_another_unit": (
        "above: 8 N, hold: 20 ms}", "above: 8 N, hold: 20 ms, hysteresis: 1 mm}", "1 mm}",
        "detector 'contact' hysteresis expects N, got mm"),
    "stall_lowpass_a_force": (
        "  too_long:      {after: 60 s}", "  too_long:      {after: 60 s}\n" + STALL + "lowpass: 5 N}",
        "5 N}", "detector 'stuck' lowpass expects Hz, got N"),
}


DETECTORS = REFERENCE[REFERENCE.index("detectors:\n"):REFERENCE.index("\ninitial:")]
RATE = "    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n    expect: {"

CASES |= {
    "damping_not_a_mapping": (
        "  damping:   {x: 300 N*s/m, y: 300 N*s/m, z: 600 N*s/m, rz: 2 N*m*s/rad}", "  damping:   [300 N*s/m]",
        "[300 N*s/m]", "controller damping must be a mapping (key: value), got a list"),
    "detectors_not_a_mapping": (
        DETECTORS, "detectors: [contact]\n", "[contact]", "detectors must be a mapping (key: value), got a list"),
    "scene_not_a_mapping": (
        REFERENCE[REFERENCE.index("scene:"):REFERENCE.index("task_frame:")], "scene: [peg_in_hole]\n\n",
        "[peg_in_hole]", "scene must be a mapping (key: value), got a list"),
    "variable_string_too_long": (
        "  depth: 9 mm ", "  s: " + "a" * 1001 + "\n  depth: 9 mm ", "a" * 1001,
        "variable 's': string longer than 1000 characters"),
    "scenario_without_name": (
        "  - name: nominal\n", "  - seed: 1\n", "seed: 1\n    seeds", "scenario needs 'name'"),
    "seeds_not_a_list": (
        "    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]", "    seeds: 3", "3\n    expect", "seeds must be a list of integers"),
    "seeds_empty": (
        "    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]", "    seeds: []", "[]", "seeds must be a list of integers, at least one"),
    "success_rate_above_1": (
        RATE, "    trials: 4\n    expect: {success_rate: {at_least: 1.5}, ", "1.5",
        "success_rate at_least must be between 0 and 1, got 1.5"),
    "rate_key_without_trials": (
        "    expect: {", "    expect: {success_rate: {at_least: 0.5}, ", "success_rate",
        "unknown key 'success_rate' in expect (the rate keys need 'trials: N') (allowed: outcome, "
        "time_below, peak_force_below, visited, events, exact, paths)"),
}


def test_states_nest_16_levels_deep(tmp_path):
    st = load_task(edited(tmp_path, "  fault: {final: true}\n", nested(16))).states["deep"]
    for i in range(16):
        st = st.states[f"n{i}"]
    assert st.path == "deep." + ".".join(f"n{i}" for i in range(16)) and not st.states


@pytest.mark.parametrize("case", CASES)
def test_refusal_is_located(tmp_path, case):
    old, new, needle, message = CASES[case]
    path = edited(tmp_path, old, new)
    assert refusal(path) == f"{place(path, needle)}: {message}"


def test_law_parameters_under_params_and_beside_type(tmp_path):
    path = edited(tmp_path, "  type: nac ",
                  "  type: nac\n  friction_mode: torque\n  params: {springs: robot, "
                  "servo_bandwidth: 20 Hz}\n ")
    t = load_task(path)
    assert t.controller.params == {"friction_mode": "torque", "springs": "robot",
                                   "servo_bandwidth": 20.0}
    assert t.controller.locs["springs"].line == 12
    stiff = t.controller.locs["stiffness.z"]
    assert f"{stiff.line}:{stiff.col}" == place(path, "2000 N/m, rz")


def test_a_dead_channel_injects_nan_and_an_offset_is_a_force(tmp_path):
    t = load_task(edited(tmp_path, SCENARIO, SCENARIO + "    inject: [{at: 1 s, for: 60 ms, signal: fz, "
                         "value: .nan}, {at: 2 s, signal: tz, add: 0.5 N*m}]\n"))
    dead, offset = t.scenarios[0].inject
    assert math.isnan(dead.value) and (dead.at, dead.duration, dead.signal) == (1.0, 0.06, "fz")
    assert offset.add == 0.5 and offset.duration == 0.0 and offset.signal == "tz"


def test_trials_start_at_the_given_seed_or_the_scenes(tmp_path):
    seeds = "    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]"
    own = load_task(edited(tmp_path, seeds, "    trials: 3\n    seed: 7"))
    assert own.scenarios[0].seeds == [7, 8, 9] and own.scenarios[0].trials == 3
    scene = load_task(edited(tmp_path, seeds + "\n", "    trials: 2\n").with_name("task.yaml"),
                      {"scene.seed": "4"})
    assert scene.scenarios[0].seeds == [4, 5]


def test_statistical_expectations_are_read(tmp_path):
    t = load_task(edited(tmp_path, "    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n"
                         "    expect: {outcome: accept,",
                         "    trials: 5\n    expect: {time_mean_below: 20 s, time_p95_below: 0.5 min, "
                         "success_rate: {at_least: 0.8}, outcome: accept,"))
    ex = t.scenarios[0].expect
    assert (ex.time_mean_below, ex.time_p95_below) == (20.0, 30.0)
    assert ex.success_rate == (0.8, 0.95)


def test_actions_after_a_reset_are_kept(tmp_path):
    t = load_task(edited(tmp_path, "do: [z0 = z], to: search}", "do: [reset(search), z0 = z], to: search}"))
    acts = t.states["approach"].transitions[0].actions
    assert [type(a).__name__ for a in acts] == ["Reset", "Assignment"]
    assert acts[1].target == "z0"


def test_an_override_may_be_a_value_not_text(tmp_path):
    t = load_task(edited(tmp_path, "", ""), {"scene.seed": 3, "depth": "8 mm"})
    assert t.scene.seed == 3 and t.variables["depth"] == pytest.approx(0.008)


def test_an_override_reaches_a_list_item_and_names_an_unknown_variable(tmp_path):
    path = edited(tmp_path, "", "")
    assert load_task(path, {"task_frame.origin.2": "0.45 m"}).task_frame_origin == pytest.approx((0.55, 0.25, 0.45))
    with pytest.raises(TaskError) as info:
        load_task(path, {"dept": "8 mm"})
    e = info.value
    assert (e.file, e.line, e.col, e.message) == (
        "<override dept>", 1, 1, "override 'dept': no variable 'dept' (variables: z0, depth); "
        "use a dotted path for other values")


@pytest.mark.parametrize("key, message", [
    ("task_frame.origin.5", "override 'task_frame.origin.5': bad index '5'"),
    ("task_frame.origin.x", "override 'task_frame.origin.x': bad index 'x'"),
    ("controller.stiffnes.z", "override 'controller.stiffnes.z': no 'stiffnes' in the task file"),
])
def test_a_bad_override_path_is_refused_at_the_override(tmp_path, key, message):
    """Not in the file: the refusal is placed at the override itself, line 1."""
    with pytest.raises(TaskError) as info:
        load_task(edited(tmp_path, "", ""), {key: "1 m"})
    e = info.value
    assert (e.file, e.line, e.col, e.message) == (f"<override {key}>", 1, 1, message)


def test_a_file_of_exactly_the_size_limit_is_read_to_its_end(tmp_path):
    from chamfer.automata.source import MAX_BYTES
    head = REFERENCE + "# " + "x" * 10 + "\n"
    tail = "max_time: 50 s\n"
    pad = MAX_BYTES - len(head.encode()) - len(tail) - 1
    path = tmp_path / "big.yaml"
    path.write_text(head + "#" * pad + "\n" + tail)
    assert path.stat().st_size == MAX_BYTES
    assert load_task(path).max_time == 50.0
    path.write_text(head + "#" * (pad + 1) + "\n" + tail)
    assert refusal(path) == f"1:1: cannot read task file: larger than {MAX_BYTES} bytes"


def test_every_robot_value_has_the_quantity_of_its_name(tmp_path):
    """``max_force`` a force (a torque about rz), ``reach`` a length, ``rz_range`` an
    angle, ``max_stiffness`` a stiffness: each one direction or the lesser of both."""
    kinds = {"rz_range": "angle", "reach": "length"}
    for a in ("x", "y", "z"):
        kinds |= {f"max_force.{a}": "force", f"reach.{a}": "length", f"max_stiffness.{a}": "stiffness"}
    kinds |= {"max_force.rz": "torque", "max_stiffness.rz": "rot_stiffness"}
    want = {}
    for name, kind in kinds.items():
        want[name] = kind
        if name not in ("reach",) and not name.startswith("max_stiffness"):
            want |= {f"{name}.up": kind, f"{name}.down": kind}
    from chamfer.automata.robot_values import _table
    assert {k: v[0] for k, v in _table().items()} == want  # the table as built, and as read
    assert {k: v[0] for k, v in ROBOT_VALUES.items()} == want
    assert all(len(v[1]) > 10 for v in ROBOT_VALUES.values())  # each is described
    variables = "".join(f"  v{i}: {{robot: {n}}}\n" for i, n in enumerate(want))
    t = load_task(edited(tmp_path, "  depth: 9 mm ", variables + "  depth: 9 mm "))
    assert t.robot_variables == {f"v{i}": n for i, n in enumerate(want)}
    assert all(t.variable_kinds[f"v{i}"] == want[n] for i, n in enumerate(want))


@pytest.mark.parametrize("hold, warns", [("0 s", True), ("500 ms", False)])
def test_a_self_loop_on_a_level_detector_warns_only_without_hold(tmp_path, hold, warns):
    path = edited(tmp_path, "      - {on: done, to: fault}",
                  "      - {on: done, to: fault}\n      - {on: force_dropped, to: search}")
    path.write_text(path.read_text().replace("below: 2 N, hold: 30 ms", f"below: 2 N, hold: {hold}")
                    .replace("{on: force_dropped, do: [z0 = z], to: insert}", "{on: too_long, to: insert}"))
    loop = [w for w in validate(path) if "re-enters 'search'" in w]
    assert len(loop) == int(warns)
    if warns:
        assert loop[0].endswith("needs no time to fire again: it would fire every tick")
        assert loop[0].startswith(f"{path}:{place(path, '{on: force_dropped, to: search}')}: warning: ")


GUARD = "if: abs(z0 - z) < 2 mm,"


@pytest.mark.parametrize("new, needle", [
    ("if: abs(z0 - z) < 2 mm and q > 1,", "q > 1"),          # plain: at the name
    ("if: 'abs(z0 - z) < 2 mm and q > 1',", "q > 1"),        # quoted as read: the same
    ('if: "abs(z0 - z) < 2 mm and q > 1",', "q > 1"),
    ('if: "abs(z0 - z) < 2 mm and \\x71 > 1",', '"abs'),    # an escape: at the scalar
    ("if: 'z0 < 1 mm and ''a'' == q',", "'z0"),              # a quote doubled: the same
])
def test_an_expression_error_points_inside_the_expression(tmp_path, new, needle):
    path = edited(tmp_path, GUARD, new)
    assert refusal(path).startswith(f"{place(path, needle)}: unknown name 'q' (signals and variables: ")


def test_an_expression_on_several_lines_is_placed_at_its_start(tmp_path):
    path = edited(tmp_path, "  inserted:      {signal: z0 - z, above: depth}",
                  "  inserted:\n    signal: >-\n      z0 - z\n      + q\n    above: depth")
    assert refusal(path).startswith(f"{place(path, '>-')}: unknown name 'q'")


def test_an_action_error_points_inside_the_action(tmp_path):
    path = edited(tmp_path, "do: [z0 = z], to: search}", "do: [z0 = z + q], to: search}")
    assert refusal(path).startswith(f"{place(path, 'q]')}: unknown name 'q'")
    path = edited(tmp_path, "do: [z0 = z], to: search}", "do: ['z0 = fz'], to: search}")
    assert refusal(path) == place(path, "fz'") + ": cannot assign force to 'z0', which holds length"


SCENE = REFERENCE[REFERENCE.index("scene:"):REFERENCE.index("task_frame:")]
FIXTURES = {"peg_in_hole": {"peg_diameter": SimpleNamespace(quantity="length")},
            "files": {"clearance": SimpleNamespace(quantity="length")}}


def scene(tmp_path, text):
    """The reference with its scene section replaced, and the part files it may name."""
    (tmp_path / "parts").mkdir(exist_ok=True)
    for f in ("peg.stl", "plate.STL", "cell.xml", "peg.xml"):
        (tmp_path / "parts" / f).write_text("")
    return edited(tmp_path, SCENE, text + "\n")


FILES = "scene:\n  fixture: {mesh: parts/plate.STL, units: mm}\n  part: {mesh: parts/peg.stl, mass: 0.2 kg}\n"


def test_a_scene_from_files_is_read_in_si_and_against_the_task_files_folder(tmp_path):
    path = scene(tmp_path, FILES.replace("units: mm}", "units: mm, at: [1 cm, 0, 2 mm], sectors: 12, "
                                         "uncertainty: {x: 2 mm, rz: 3 deg}, collision: hull}")
                 + "  seed: 4\n  params: {clearance: 0.5 mm}")
    sc = load_task(path, fixtures=FIXTURES).scene
    fx, part = sc.fixture_file, sc.part
    assert fx["path"] == str(tmp_path / "parts" / "plate.STL") and fx["source"] == "mesh"
    assert fx["scale"] == 1e-3 and fx["at"] == pytest.approx([0.01, 0.0, 0.002])
    assert fx["sectors"] == 12 and fx["collision"] == "hull"
    assert fx["uncertainty"] == pytest.approx({"x": 0.002, "rz": math.radians(3)})
    assert part["path"] == str(tmp_path / "parts" / "peg.stl") and part["mass"] == pytest.approx(0.2)
    assert part["scale"] == 1.0 and "collision" not in part and "color" not in part
    (tmp_path / "b").mkdir()
    assert scene_of(tmp_path / "b", FILES.replace("units: mm}", "units: mm, color: [1, 0.5, 0]}")
                    ).fixture_file["color"] == [1.0, 0.5, 0.0, 1.0]
    assert sc.seed == 4 and sc.params == {"clearance": pytest.approx(0.0005)}
    for key, needle in (("params.clearance", "0.5 mm"), ("part.mass", "0.2 kg"),
                        ("fixture.mesh", "parts/plate"), ("part", "{mesh: parts/peg")):
        assert f"{sc.locs[key].line}:{sc.locs[key].col}" == place(path, needle), key


SCENE_CASES = {
    "file_fixture_without_part": (
        "scene:\n  fixture: {mesh: parts/plate.STL}", "fixture:",
        "scene with a fixture from a file needs its part: {mesh: FILE, units: mm, mass: 0.2 kg}"),
    "part_with_builtin_fixture": (
        "scene:\n  fixture: peg_in_hole\n  part: {mesh: parts/peg.stl}", "{mesh: parts/peg",
        "a part from a file goes with a fixture from a file (fixture: {mesh: ...} or {mjcf: ...}); "
        "a built-in fixture brings its own part"),
    "unknown_fixture_close": (
        "scene:\n  fixture: peg_in_hol", "peg_in_hol", "unknown fixture 'peg_in_hol' (did you mean 'peg_in_hole'?)"),
    "unknown_fixture_far": (
        "scene:\n  fixture: gearbox", "gearbox",
        "unknown fixture 'gearbox' (known: files, peg_in_hole; or a mapping: {mesh: FILE})"),
    "unknown_param_of_fixture": (
        "scene:\n  fixture: peg_in_hole\n  params: {peg_diametre: 5 mm}", "peg_diametre",
        "unknown scene parameter 'peg_diametre' for fixture 'peg_in_hole'; did you mean 'peg_diameter'? "
        "(known: peg_diameter)"),
    "unknown_param_of_files": (
        FILES + "  params: {depth: 5 mm}", "depth: 5",
        "unknown scene parameter 'depth' for a scene from files (known: clearance)"),
    "source_neither": (
        FILES.replace("mesh: parts/plate.STL, ", ""), "{units",
        "scene fixture: give exactly one of 'mesh' (STL, OBJ, PLY) or 'mjcf'"),
    "mesh_of_xml": (
        FILES.replace("parts/plate.STL", "parts/cell.xml"), "parts/cell.xml",
        "scene fixture mesh 'parts/cell.xml': expected a .stl or .obj or .ply file"),
    "mjcf_of_stl": (
        FILES.replace("mesh: parts/plate.STL, units: mm", "mjcf: parts/plate.STL"), "parts/plate.STL",
        "scene fixture mjcf 'parts/plate.STL': expected a .xml file"),
    "mjcf_with_units": (
        FILES.replace("mesh: parts/plate.STL", "mjcf: parts/cell.xml"), "units",
        "scene fixture 'units' applies to a mesh: an MJCF is in metres (scale a mesh with "
        "<mesh scale=\"0.001 0.001 0.001\">)"),
    "collision_unknown": (
        FILES.replace("units: mm}", "units: mm, collision: convex}"), "convex",
        "scene fixture collision must be one of sectors, coacd, hull, got 'convex'"),
    "sectors_too_few": (
        FILES.replace("units: mm}", "units: mm, sectors: 2}"), "2}",
        "scene fixture sectors must be an integer 3-720, got 2"),
    "at_of_two": (
        FILES.replace("units: mm}", "units: mm, at: [0, 0]}"), "[0, 0]",
        "scene fixture at must be [x, y, z] lengths, got a list"),
    "mass_and_density": (
        FILES.replace("mass: 0.2 kg}", "mass: 0.2 kg, density: 1000 kg/m^3}"), "{mesh: parts/peg",
        "scene part: give 'mass' or 'density', not both"),
    "scene_unknown_key": (
        "scene:\n  fixture: peg_in_hole\n  sed: 3", "sed", "unknown key 'sed' in scene (allowed: fixture, "
        "part, seed, params); did you mean 'seed'?"),
    "param_of_the_wrong_quantity": (
        "scene:\n  fixture: peg_in_hole\n  params: {peg_diameter: 5 N}", "5 N",
        "scene parameter 'peg_diameter' expects m, got N"),
    "depth_a_force": (
        FILES.replace("units: mm}", "units: mm, depth: 3 N}"), "3 N",
        "scene fixture depth expects m, got N"),
    "color_out_of_range": (
        FILES.replace("units: mm}", "units: mm, color: [2, 0, 0]}"), "[2, 0, 0]",
        "color must be [r, g, b] (or with alpha), each 0-1, got a list"),
    "color_of_two": (
        FILES.replace("units: mm}", "units: mm, color: [0, 0]}"), "[0, 0]",
        "color must be [r, g, b] (or with alpha), each 0-1, got a list"),
    "scene_seed_text": (
        "scene:\n  fixture: peg_in_hole\n  seed: one", "one\ntask_frame", "scene seed must be an integer >= 0, got 'one'"),
}


@pytest.mark.parametrize("case", SCENE_CASES)
def test_scene_refusal_is_located(tmp_path, case):
    text, needle, message = SCENE_CASES[case]
    path = scene(tmp_path, text)
    with pytest.raises(TaskError) as info:
        load_task(path, fixtures=FIXTURES)
    assert f"{info.value.line}:{info.value.col}: {info.value.message}" == f"{place(path, needle)}: {message}"


def scene_of(tmp_path, text):
    return load_task(scene(tmp_path, text), fixtures=FIXTURES).scene


def test_a_scenario_parameter_of_a_scene_from_files_without_any(tmp_path):
    """A scene from files has only the parameters its own ``params:`` writes: with none,
    the refusal says so, and where a variable is changed instead."""
    path = scene(tmp_path, FILES)
    path.write_text(path.read_text().replace(SEEDS, SEEDS + "    params: {depth: 5 mm}\n"))
    with pytest.raises(TaskError) as info:
        load_task(path, fixtures=FIXTURES)
    assert f"{info.value.line}:{info.value.col}: {info.value.message}" == (
        f"{place(path, 'depth: 5')}: scenario 'nominal': unknown scene parameter 'depth' "
        "(this scene has no parameters; a variable is set with --set)")


def test_booleans_in_any_capitalisation_a_leading_point_and_exact(tmp_path):
    """``True``/``FALSE`` are booleans (YAML 1.2's spellings, not 1.1's ``yes``), ``.5 mm``
    a length, and ``exact: true`` is kept with its visited list."""
    path = edited(tmp_path, "  depth: 9 mm ", "  depth: .5 mm\n  a: True\n  b: FALSE\n  c: yes ")
    path.write_text(path.read_text().replace("visited: [approach, search, insert, accept]}",
                                             "visited: [approach, search, insert, accept], exact: true}"))
    t = load_task(path)
    assert t.variables["depth"] == pytest.approx(0.0005) and t.variable_kinds["depth"] == "length"
    assert (t.variables["a"], t.variables["b"], t.variables["c"]) == (True, False, "yes")
    assert t.scenarios[0].expect.exact is True


SEEDS = "    seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n"

CASES |= {
    "law_bool_param_not_a_boolean": (
        "  type: nac ", "  type: current_impedance\n  hold_rotations: 3\n ", "3\n",
        "controller 'current_impedance' parameter 'hold_rotations' must be true or false, got 3"),
    "law_choice_param_unknown": (
        "  type: nac ", "  type: nac\n  friction_mode: torqe\n ", "torqe",
        "controller 'nac' parameter 'friction_mode' must be one of none, torque, velocity, blend, "
        "got 'torqe'; did you mean 'torque'?"),
    "variable_list_too_long": (
        "  depth: 9 mm ", "  depth: [" + ", ".join(["1"] * 1001) + "] ", "[1, 1",
        "variable 'depth': list longer than 1000 items"),
    "variable_nan_with_a_unit": (
        "  depth: 9 mm ", "  depth: nan mm ", "nan mm", "variable 'depth': expected a finite value, got 'nan mm'"),
    "variable_infinity_spelt_out": (   # a number, if not a finite one: not the string 'Infinity'
        "  depth: 9 mm ", "  depth: -Infinity mm ", "-Infinity mm",
        "variable 'depth': expected a finite value, got '-Infinity mm'"),
    "variable_yaml_nan_with_a_unit": (   # not a string: refused where written, not where used
        "  depth: 9 mm ", "  depth: .nan mm ", ".nan mm", "variable 'depth': expected a value such as '30 N', got '.nan mm'"),
    "variable_unknown_scene_parameter": (
        "  depth: 9 mm ", "  depth: {scene: hole_diam} ", "hole_diam}",
        "variable 'depth': no scene parameter 'hole_diam' (scene params: peg_diameter, hole_diameter, "
        "plate_thickness, position_uncertainty); did you mean 'hole_diameter'?"),
    "template_uses_a_template": (
        "initial: approach", "behaviours:\n  push: {use: other}\ninitial: approach", "use: other",
        "behaviour template 'push': templates cannot 'use' other templates"),
    "detector_named_as_a_variable": (
        "  too_long:      {after: 60 s}", "  too_long:      {after: 60 s}\n  depth: {after: 1 s}", "depth: {",
        "detector 'depth' has the name of a signal or variable"),
    "detector_not_a_mapping": (
        "  too_long:      {after: 60 s}", "  too_long: 3", "3\n", "detector 'too_long' must be a mapping (key: value), got 3"),
    "detector_kind_a_mapping": (
        "  contact:       {signal: fz,", "  contact:       {kind: {a: 1}, signal: fz,", "{a: 1}",
        "detector 'contact' kind must be a name, got a mapping"),
    "inject_not_a_list": (
        SEEDS, SEEDS + "    inject: {at: 1 s}\n", "{at: 1 s}", "scenario 'nominal': inject must be a list"),
    "inject_at_negative": (
        SEEDS, SEEDS + "    inject: [{at: -1 s, signal: fz, value: 0 N}]\n", "-1 s",
        "injection at must not be negative, got '-1 s'"),
    "trials_and_seeds": (
        SEEDS, "    seeds: [1, 2]\n    trials: 3\n", "seeds:", "give 'trials' (with 'seed', the first) or 'seeds', not both"),
    "trials_zero": (SEEDS, "    trials: 0\n", "0\n", "trials must be at least 1, got 0"),
    "seed_and_seeds": (SEEDS, "    seeds: [1, 2]\n    seed: 3\n", "seeds:", "give 'seed' or 'seeds', not both"),
    "scenario_unknown_scene_parameter": (
        SEEDS, SEEDS + "    params: {hole_diam: 50 mm}\n", "hole_diam: 50",
        "scenario 'nominal': unknown scene parameter 'hole_diam'; did you mean 'hole_diameter'?"),
    "scenario_twice": (
        SEEDS, SEEDS + "  - name: nominal\n", "nominal\n    expect", "scenario 'nominal' defined twice"),
    "scenarios_not_a_list": (
        "scenarios:\n  - name: nominal\n" + SEEDS, "scenarios:\n  nominal:\n" + SEEDS, "nominal:",
        "scenarios must be a list"),
    "exact_not_a_boolean": (
        "insert, accept]}", "insert, accept], exact: 3}", "3}", "exact must be true or false, got 3"),
    "exact_without_visited": (
        "             visited: [approach, search, insert, accept]}", "             exact: true}", "exact",
        "exact: true needs the visited list it makes exact"),
    # paths: seed -> the whole path that seed takes (the reference's seeds made [1, 2])
    "paths_not_a_mapping": (
        RATE, "    seeds: [1, 2]\n    expect: {paths: [approach], ", "[approach], ",
        "paths must be a mapping (key: value), got a list"),
    "paths_seed_not_the_scenarios": (
        RATE, "    seeds: [1, 2]\n    expect: {paths: {1: [approach], 3: [approach]}, ", "3: [",
        "paths: 3 is not one of the scenario's seeds [1, 2]"),
    "paths_a_seed_left_out": (
        RATE, "    seeds: [1, 2]\n    expect: {paths: {2: [approach, accept]}, ", "{2:",
        "paths: no path for seed 1 (every seed's whole path)"),
    "paths_unknown_state": (
        RATE, "    seeds: [1, 2]\n    expect: {paths: {1: [aproach], 2: [approach]}, ", "aproach",
        "expect paths of seed 1: unknown state 'aproach'; did you mean 'approach'?"),
    "paths_a_mapping_for_a_state": (
        RATE, "    seeds: [1, 2]\n    expect: {paths: {1: [approach, {initial: []}], 2: [approach]}, ", "{initial",
        "expect paths of seed 1: a state is named by a string, got a mapping"),
    "paths_empty_path": (
        RATE, "    seeds: [1, 2]\n    expect: {paths: {1: [], 2: [approach]}, ", "[], 2",
        "paths of seed 1: a path names at least one state"),
    "paths_unknown_robot": (
        RATE, "    seeds: [1, 2]\n    expect: {paths: {adeptone: {1: [approach], 2: [approach]}, puma: {}}, ",
        "puma", "paths: unknown robot 'puma' (known: adeptone, kinova, aliases: kinova_gen3_lite)"),
    "paths_per_robot_without_a_seed": (
        RATE, "    seeds: [1, 2]\n    expect: {paths: {adeptone: {1: [approach]}}, ", "{1: [approach]}},",
        "paths on adeptone: no path for seed 2 (every seed's whole path)"),
    "paths_and_exact": (
        RATE, "    seeds: [1]\n    expect: {exact: true, paths: {1: [approach, accept]}, ",
        "paths:", "paths: adeptone is held to exact already (give exact or paths, not both)"),
    "description_not_a_string": (
        "name: peg-in-hole", "name: peg-in-hole\ndescription: [a]", "[a]", "description must be a string (one line)"),
    "behaviour_torque_above_the_wrist": (  # a behaviour's force on rz is a torque: the wrist's bound
        "force: -20 N}}", "force: -20 N}, force: {rz: -150 N*m}}", "-150 N*m",
        "rz force -150 N·m: 150 N·m is above the 4.394 N·m the adeptone's wrist can exert"),
}


def test_one_trial_and_the_scene_seed_for_a_scenario_without_seeds(tmp_path):
    one = load_task(edited(tmp_path, SEEDS, "    trials: 1\n    seed: 5\n")).scenarios[0]
    assert (one.trials, one.seeds) == (1, [5])
    plain = load_task(edited(tmp_path, SEEDS, ""), {"scene.seed": "4"}).scenarios[0]
    assert plain.seeds == [4] and not plain.trials


def test_an_empty_task_file_and_one_nested_past_recursion(tmp_path, monkeypatch):
    path = tmp_path / "t.yaml"
    path.write_text("# only a comment\n")
    assert refusal(path) == "1:1: empty task file"
    from chamfer.automata import loader

    def deep(*a):
        raise RecursionError
    monkeypatch.setattr(loader, "parse_yaml", deep)
    assert refusal(edited(tmp_path, "", "")) == "1:1: task file nested too deeply"


def test_the_start_pose_is_in_axis_order_zero_where_not_given(tmp_path):
    t = load_task(edited(tmp_path, "start: {x: 0 mm, y: 0 mm, z: 25 mm, rz: 0 deg}", "start: {rz: 10 deg, x: 3 mm}"))
    assert t.start_pose() == pytest.approx([0.003, 0.0, 0.0, math.radians(10)])


SCENE_CASES |= {
    "part_not_a_mapping": (
        FILES.replace("  part: {mesh: parts/peg.stl, mass: 0.2 kg}\n", "  part: parts/peg.stl\n"), "parts/peg.stl",
        "scene part must be a mapping such as {mesh: parts/peg.stl, units: mm, mass: 0.2 kg}, got 'parts/peg.stl'"),
    "param_unknown_unit": (
        "scene:\n  fixture: peg_in_hole\n  params: {peg_diameter: 5 qq}", "5 qq",
        "scene parameter 'peg_diameter': unknown unit 'qq' in '5 qq'"),
    "mesh_not_a_name": (FILES.replace("mesh: parts/plate.STL", "mesh: 3"), "3, units",
                        "scene fixture mesh must be a file name, got 3"),
    "units_unknown": (FILES.replace("units: mm}", "units: mmm}"), "mmm",
                      "scene fixture units must be one of m, cm, mm, got 'mmm'; did you mean 'mm'?"),
    "mass_zero": (FILES.replace("mass: 0.2 kg}", "mass: 0 kg}"), "0 kg", "scene part mass must be positive"),
    "friction_above_5": (FILES.replace("units: mm}", "units: mm, friction: 6}"), "6}",
                         "scene fixture friction 6: expected 0-5"),
    "threshold_1": (FILES.replace("units: mm}", "units: mm, threshold: 1}"), "1}",
                    "scene fixture threshold (CoACD concavity, e.g. 0.02) must be below 1, got 1"),
    "uncertainty_negative": (FILES.replace("units: mm}", "units: mm, uncertainty: {x: -1 mm}}"), "-1 mm",
                             "scene fixture uncertainty x must not be negative"),
    "sectors_too_many": (FILES.replace("units: mm}", "units: mm, sectors: 721}"), "721",
                         "scene fixture sectors must be an integer 3-720, got 721"),
}


def test_a_missing_mesh_names_the_path_it_looked_for(tmp_path):
    path = scene(tmp_path, FILES.replace("parts/plate.STL", "parts/none.stl"))
    assert refusal(path, fixtures=FIXTURES) == (f"{place(path, 'parts/none')}: scene fixture mesh 'parts/none.stl': "
                                                f"no such file ({tmp_path / 'parts' / 'none.stl'})")


def test_sectors_at_their_bounds_are_read(tmp_path):
    for n in (3, 720):
        (tmp_path / str(n)).mkdir()
        assert scene_of(tmp_path / str(n), FILES.replace("units: mm}", f"units: mm, sectors: {n}}}")
                        ).fixture_file["sectors"] == n


def test_a_force_and_a_torque_at_exactly_their_limits_are_read(tmp_path):
    """The supervisor's 200 N and the AdeptOne wrist's 4.394 N·m are the largest allowed."""
    t = load_task(edited(tmp_path, "force: -20 N}}", "force: -20 N}, force: {rz: -4.394 N*m}}"))
    assert t.states["insert"].behaviour.force == {"rz": pytest.approx(-4.394)}
    t = load_task(edited(tmp_path, "force: -20 N}}", "force: -200 N}}"))
    assert t.states["insert"].behaviour.params["force"] == -200.0


def test_an_override_of_a_list_item_is_placed_at_the_override(tmp_path):
    with pytest.raises(TaskError) as info:
        load_task(edited(tmp_path, "", ""), {"task_frame.origin.2": "3 N"})
    e = info.value
    assert (e.file, e.line, e.col) == ("<override task_frame.origin.2>", 1, 1)
    assert e.message.startswith("task_frame origin[2]")


def test_one_visited_state_written_without_a_list(tmp_path):
    t = load_task(edited(tmp_path, "visited: [approach, search, insert, accept]}", "visited: insert}"))
    assert t.scenarios[0].expect.visited == ["insert"]


CASES |= {
    "controller_without_type": (
        "  type: nac                  # nac | implicit\n", "", "stiffness: {x: 2000", "controller needs 'type'"),
    "controller_params_not_a_mapping": (
        "  type: nac ", "  type: nac\n  params: 3\n ", "3\n", "controller params must be a mapping (key: value), got 3"),
    "behaviours_not_a_mapping": (
        "initial: approach", "behaviours: 3\ninitial: approach", "3\ninitial", "behaviours must be a mapping (key: value), got 3"),
    "start_not_a_mapping": (
        "start: {x: 0 mm, y: 0 mm, z: 25 mm, rz: 0 deg}", "start: 3", "3 ", "start must be a mapping (key: value), got 3"),
    "initial_not_a_name": ("initial: approach", "initial: 3", "3\nstates", "initial must be a name, got 3"),
}


def test_a_parameter_given_as_an_expression_of_another_quantity(tmp_path):
    path = edited(tmp_path, "force: -20 N}}", "force: depth}}")
    assert refusal(path) == f"{place(path, 'depth}}')}: press force expects force, got length"  # along z


def test_a_law_parameter_is_placed_at_its_key(tmp_path):
    path = edited(tmp_path, "  type: nac ", "  type: nac\n  params: {springs: robot, servo_bandwidth: 20 Hz}\n ")
    loc = load_task(path).controller.locs["servo_bandwidth"]
    assert f"{loc.line}:{loc.col}" == place(path, "servo_bandwidth")


CASES |= {
    "confidence_1": (
        RATE, "    trials: 4\n    expect: {success_rate: {at_least: 0.5, confidence: 1}, ", "1}",
        "success_rate confidence must be between 0 and 1 (exclusive), got 1"),
}
SCENE_CASES |= {
    "uncertainty_not_a_mapping": (FILES.replace("units: mm}", "units: mm, uncertainty: 3}"), "3}",
                                  "scene fixture uncertainty must be a mapping (key: value), got 3"),
}


def test_an_explicit_kind_and_a_statistical_bound_per_robot(tmp_path):
    t = load_task(edited(tmp_path, "  contact:       {signal: fz,", "  contact:       {kind: threshold, signal: fz,"))
    assert t.detectors["contact"].kind == "threshold"
    ex = load_task(edited(tmp_path, RATE, "    trials: 4\n    expect: {time_mean_below: {adeptone: 20 s, kinova: 40 s}, ")
                   ).scenarios[0].expect
    assert ex.time_mean_below == 20.0 and ex.per_robot["time_mean_below"] == {"adeptone": 20.0, "kinova": 40.0}


CASES |= {
    "injection_without_at": (
        SEEDS, SEEDS + "    inject: [{signal: fz, value: 0 N}]\n", "{signal: fz, value", "injection needs 'at'"),
}
SCENE_CASES |= {
    "scene_params_not_a_mapping": (
        "scene:\n  fixture: peg_in_hole\n  params: 3", "3\n", "scene params must be a mapping (key: value), got 3"),
}


def test_a_list_of_exactly_the_item_limit_is_read():
    """``MAX_ITEMS`` items is the longest list allowed (one more is refused, above)."""
    from chamfer.automata.expressions import MAX_ITEMS
    from chamfer.automata.loader import load_task_text
    text = REFERENCE.replace("  depth: 9 mm ", "  ones: [" + ", ".join(["1"] * MAX_ITEMS) + "]\n  depth: 9 mm ")
    assert load_task_text(text).variables["ones"] == (1.0,) * MAX_ITEMS


def test_a_guarded_self_loop_warns_while_its_guard_holds(tmp_path):
    path = edited(tmp_path, "      - {on: done, to: fault}",
                  "      - {on: done, to: fault}\n      - {on: force_dropped, if: z > 1 mm, to: search}")
    path.write_text(path.read_text().replace("below: 2 N, hold: 30 ms", "below: 2 N, hold: 0 s")
                    .replace("{on: force_dropped, do: [z0 = z], to: insert}", "{on: too_long, to: insert}"))
    loop = [w for w in validate(path) if "re-enters 'search'" in w]
    assert len(loop) == 1 and loop[0].endswith("it would fire every tick while its guard holds")


CASES |= {
    "injection_value_not_a_quantity": (
        SEEDS, SEEDS + "    inject: [{at: 1 s, signal: fz, value: zero}]\n", "zero}",
        "injection value: expected a value such as '30 N', got 'zero'"),
}


def test_a_task_without_detectors_and_a_boolean_law_parameter():
    """Events then come from the skill alone (``done``); a law's boolean is kept as given."""
    from chamfer.automata.loader import load_task_text
    from test_automata_loader import DATA
    text = (DATA / "minimal.yaml").read_text().replace("detectors:\n  contact: {signal: fz, above: 8 N}\n", "")
    text = text.replace("  wait:\n", "  wait:\n    behaviour: {skill: spiral, params: {clearance: 3.5 mm, "
                        "speed: 15 mm/s, max_radius: 23 mm}}\n").replace("on: contact", "on: done")
    assert load_task_text(text).detectors == {}
    law = REFERENCE.replace("  type: nac ", "  type: current_impedance\n  hold_rotations: true\n ")
    assert load_task_text(law).controller.params == {"hold_rotations": True}


CASES |= {
    "stiffness_not_a_mapping": (
        "  stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}", "  stiffness: 3", "3\n",
        "controller stiffness must be a mapping (key: value), got 3"),
    "stiffness_zero": (  # a zero spring holds nothing: the axis would drift under any force
        "{x: 2000 N/m, y: 2000 N/m, z: 2000 N/m", "{x: 0 N/m, y: 2000 N/m, z: 2000 N/m", "0 N/m",
        "x stiffness must be positive, got '0 N/m'"),
    "damping_negative": (
        "{x: 300 N*s/m,", "{x: -300 N*s/m,", "-300 N*s/m", "x damping must be positive, got '-300 N*s/m'"),
    "success_rate_without_at_least": (
        RATE, "    trials: 4\n    expect: {success_rate: {confidence: 0.9}, ", "{confidence",
        "success_rate needs 'at_least'"),
    "confidence_0": (
        RATE, "    trials: 4\n    expect: {success_rate: {at_least: 0.5, confidence: 0}, ", "0}",
        "success_rate confidence must be between 0 and 1 (exclusive), got 0"),
}
SCENE_CASES |= {
    "fixture_not_a_name": ("scene:\n  fixture: 3", "3\n", "scene fixture must be a name, got 3"),
}


def test_a_string_variable_with_a_digit_second_is_a_string(tmp_path):
    """Only a digit first (or a point then a digit) starts a quantity: ``x1`` and ``.x`` are strings."""
    t = load_task(edited(tmp_path, "  depth: 9 mm ", "  a: x1\n  b: .x\n  depth: 9 mm "))
    assert (t.variables["a"], t.variables["b"]) == ("x1", ".x")


CASES |= {
    "success_rate_unknown_key": (
        RATE, "    trials: 4\n    expect: {success_rate: {at_least: 0.5, confidense: 0.9}, ", "confidense",
        "unknown key 'confidense' in success_rate (allowed: at_least, confidence); did you mean 'confidence'?"),
}


TIMEOUT = "  too_long:      {after: 60 s}"
EXPECT = ("    expect: {outcome: accept, time_below: 30 s, peak_force_below: 80 N,\n"
          "             visited: [approach, search, insert, accept]}")

CASES |= {
    "detector_name_not_a_name": (
        TIMEOUT, TIMEOUT + "\n  2nd: {after: 1 s}", "2nd",
        "detector name '2nd' must be a name (letters, digits, '_', starting with a letter)"),
    "expect_not_a_mapping": (EXPECT, "    expect: 3", "3\n", "expect must be a mapping (key: value), got 3"),
    # a value is finite unless a key says otherwise (an injected fault): a timeout at
    # infinity would never fire
    "timeout_after_infinite": (
        "{after: 60 s}", "{after: inf s}", "inf s", "detector 'too_long' after: expected a finite value, got 'inf s'"),
}


def test_an_override_of_a_variable_in_a_task_without_variables(tmp_path):
    """The refusal says there are none (it does not fail listing them)."""
    from test_automata_loader import DATA
    path = tmp_path / "task.yaml"
    path.write_text((DATA / "minimal.yaml").read_text().replace("variables: {z0: 0 mm, depth: 9 mm}\n", ""))
    load_task(path)
    with pytest.raises(TaskError) as info:
        load_task(path, {"depth": "8 mm"})
    assert info.value.message == ("override 'depth': no variable 'depth' (variables: none); "
                                  "use a dotted path for other values")


def test_a_place_without_a_node_is_the_files_first_line():
    """A refusal about a value that carries no place of its own is still one located
    line: at the default given, or the file's line 1, column 1."""
    from chamfer.automata.context import Ctx
    from chamfer.automata.schema import Loc

    ctx = Ctx("t.yaml")
    assert ctx.val_loc(None, "x") == ctx.key_loc(3, "x") == Loc("t.yaml", 1, 1)
    assert ctx.loc_of(None, Loc("t.yaml", 4, 2)) == Loc("t.yaml", 4, 2)


def test_a_friction_of_exactly_5_is_read(tmp_path):
    """A scene part's friction is 0-5: 5 itself is allowed."""
    assert scene_of(tmp_path, FILES.replace("units: mm}", "units: mm, friction: 5}")).fixture_file["friction"] == 5


CASES |= {
    "task_frame_not_a_mapping": (
        "task_frame:                       # nominal hole centre on the plate top, world axes\n"
        "  origin: [0.55 m, 0.25 m, 0.40 m]\n", "task_frame: 3\n", "3\n",
        "task_frame must be a mapping (key: value), got 3"),
}
