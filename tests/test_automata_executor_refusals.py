"""Located refusals of the states and detectors sections (automata/states.py,
automata/detectors.py), in the form of tests/test_automata_refusals.py: a copy of the
reference task with one edit, and the exact ``line:col: message`` it must give."""

import pytest

from chamfer.automata.loader import load_task
from test_automata_refusals import edited, place, refusal

SUBSTATES = "    initial: [inner]\n    states: {inner: {}}\n"

# (old, new, the text the error points at, its message)
CASES = {
    "initial_choice_not_a_mapping": (
        "  approach:\n", "  approach:\n" + SUBSTATES, "inner]",
        "initial choice must be a mapping (key: value), got 'inner'"),
    "state_name_not_a_name": (
        "  fault: {final: true}", "  fault: {final: true}\n  2nd: {final: true}", "2nd",
        "state name '2nd' must be a name (letters, digits, '_', starting with a letter)"),
    "force_not_a_mapping": (
        "      force: {z: -10 N}", "      force: -10 N", "-10 N\n",
        "force of state 'search' must be a mapping (key: value), got '-10 N'"),
    "on_not_an_event_name": (
        "{on: too_long, to: fault}\n  search", "{on: 5, to: fault}\n  search", "5, to",
        "'on' must name an event, got 5"),
    "threshold_lowpass_a_time": (
        "above: 8 N, hold: 20 ms}", "above: 8 N, hold: 20 ms, lowpass: 5 ms}", "5 ms}",
        "detector 'contact' lowpass expects Hz, got ms"),
    "edge_to_of_another_kind": (  # falls_from and to are the signal's quantity, both
        "  too_long:      {after: 60 s}",
        "  too_long:      {after: 60 s}\n  drop: {edge: fz, falls_from: 8 N, to: 2 mm}", "2 mm}",
        "detector 'drop' to expects force, got length"),
}

APPROACH = "behaviour: {skill: press, params: {axis: z, force: -15 N}}"
COMPOSITE = "  approach:\n"
INNER = "    states: {inner: {}}\n"
DETECTOR = "  too_long:      {after: 60 s}"

CASES |= {
    "template_not_a_mapping": (
        "initial: approach\n", "behaviours:\n  pushing: 5\ninitial: approach\n", "5\n",
        "behaviour template 'pushing' must be a mapping (key: value), got 5"),
    "template_unknown_by_its_name_alone": (
        APPROACH, "behaviour: nosuch", "nosuch",
        "unknown behaviour template 'nosuch' in state 'approach' (templates: none)"),
    "skill_not_a_name": (
        APPROACH, "behaviour: {skill: 5}", "5}", "skill must be a name, got 5"),
    "params_without_a_skill": (
        APPROACH, "behaviour: {params: {axis: z, force: -15 N}}", "params: {axis: z, force: -15",
        "behaviour of state 'approach': params without a skill"),
    "skill_parameter_infinite": (
        APPROACH, "behaviour: {skill: press, params: {axis: z, force: inf N}}", "inf N",
        "press force: expected a finite value, got 'inf N'"),
    "initial_neither_a_name_nor_a_list": (
        COMPOSITE, COMPOSITE + "    initial: 5\n" + INNER, "5\n",
        "initial of 'approach' must name a substate or list choices [{if: ..., to: ...}, {to: ...}]"),
    "initial_choice_unknown_key": (
        COMPOSITE, COMPOSITE + "    initial: [{to: inner, when: 1}]\n" + INNER, "when: 1",
        "unknown key 'when' in initial choice (allowed: if, to)"),
    "initial_last_choice_guarded": (  # placed at the last choice, not the one before it
        COMPOSITE, COMPOSITE + "    initial: [{if: z > 0 mm, to: inner}, {if: z < 0 mm, to: inner}]\n" + INNER,
        "{if: z < 0", "the last initial choice of 'approach' needs no 'if': it is the default"),
    "change_by_and_beyond": (
        DETECTOR, DETECTOR + "\n  moved: {change: z, from: entry, by: 1 mm, beyond: 2 mm}", "{change",
        "detector 'moved': give exactly one of 'by' (signed) or 'beyond' (either way)"),
    "combination_of_itself": (
        DETECTOR, DETECTOR + "\n  loop: {all: [loop, contact]}", "loop, contact",
        "detector 'loop' cannot combine itself"),
}

LAST = "{on: too_long, to: fault}\n  search"
THRESHOLD = "above: 8 N, hold: 20 ms}"

CASES |= {  # each remaining refusal of states.py and detectors.py, placed and worded
    "to_not_a_state_name": (LAST, "{on: too_long, to: 5}\n  search", "5}", "'to' must name a state, got 5"),
    "history_into_nothing": (
        LAST, "{on: too_long, to: fault, history: deep}\n  search", "fault, history",
        "state 'fault' has neither substates nor a skill: nothing to resume"),
    "resume_not_a_boolean": ("resume: true}", "resume: 1}", "1}", "resume must be true or false, got 1"),
    "transitions_not_a_list": (
        "  fault: {final: true}", "  fault: {final: true}\n  spare: {transitions: 5}", "5}",
        "transitions of state 'spare' must be a list"),
    "after_negative": ("{after: 60 s}", "{after: -1 s}", "-1 s", "after must not be negative"),
    "lowpass_zero": (THRESHOLD, "above: 8 N, hold: 20 ms, lowpass: 0 Hz}", "0 Hz",
                     "lowpass must be a positive frequency"),
    "hysteresis_negative": (THRESHOLD, "above: 8 N, hold: 20 ms, hysteresis: -1 N}", "-1 N",
                            "hysteresis must not be negative"),
    "hysteresis_not_below_the_threshold": (  # re-arming would need a pull, not a release
        THRESHOLD, "above: 8 N, hold: 20 ms, hysteresis: 8 N}", "8 N}",
        "detector 'contact' hysteresis 8 N is not smaller than its threshold above 8 N: it re-arms "
        "only once fz falls below zero, reversed"),
    "hysteresis_below_a_negative_threshold": (
        DETECTOR, DETECTOR + "\n  lift: {signal: fz, below: -5 N, hysteresis: 6 N}", "6 N}",
        "detector 'lift' hysteresis 6 N is not smaller than its threshold below -5 N: it re-arms "
        "only once fz rises above zero, reversed"),
    "hysteresis_of_a_magnitude": (
        DETECTOR, DETECTOR + "\n  push: {signal: 'norm(fx, fy)', above: 5 N, hysteresis: 8 N}", "8 N}",
        "detector 'push' hysteresis 8 N is not smaller than its threshold above 5 N: it never "
        "re-arms: a magnitude is never below zero"),
    "combination_nested": (
        DETECTOR, DETECTOR + "\n  both: {all: [contact, too_long]}\n  nested: {any: [both, contact]}",
        "both, contact", "detector 'nested': combinations cannot nest ('both' is one)"),
    "combination_of_one": (
        DETECTOR, DETECTOR + "\n  single: {any: [contact]}", "[contact]",
        "detector 'single': 'any' needs two or more detectors"),
    # not a list: refused in its own words at the value, not read as a one-item list
    "combination_of_a_name": (
        DETECTOR, DETECTOR + "\n  single: {all: contact}", "contact}",
        "detector 'single': 'all' must be a list of two or more detectors ([a, b]), got 'contact'"),
    "combination_of_a_text_of_names": (
        DETECTOR, DETECTOR + "\n  either: {any: 'contact, too_long'}", "'contact, too_long'",
        "detector 'either': 'any' must be a list of two or more detectors ([a, b]), got 'contact, too_long'"),
    "combination_of_a_mapping": (
        DETECTOR, DETECTOR + "\n  either: {any: {contact: 1, too_long: 2}}", "{contact: 1",
        "detector 'either': 'any' must be a list of two or more detectors ([a, b]), got a mapping"),
    "combination_of_nothing": (
        DETECTOR, DETECTOR + "\n  both: {all: null}", "null}",
        "detector 'both': 'all' must be a list of two or more detectors ([a, b]), got None"),
    "combination_naming_one_twice": (
        DETECTOR, DETECTOR + "\n  both: {all: [contact, too_long, contact]}", "contact]",
        "detector 'both' names 'contact' twice in 'all'"),
    "stall_of_a_length": (
        DETECTOR, DETECTOR + "\n  stuck: {stall: z, below: 1 mm, force: fz, above: 5 N}", "z, below: 1 mm,",
        "detector 'stuck': stall needs a speed (such as norm(vx, vy, vz)), got length"),
    "stall_without_force": (
        DETECTOR, DETECTOR + "\n  stuck: {stall: vz, below: 1 mm/s, above: 5 N}", "{stall: vz",
        "stall detector 'stuck' needs 'force'"),
    "edge_falls_to_above": (
        DETECTOR, DETECTOR + "\n  drop: {edge: fz, falls_from: 2 N, to: 8 N}", "8 N}",
        "detector 'drop': 'to' must be below 'falls_from'"),
    "edge_rises_to_below": (
        DETECTOR, DETECTOR + "\n  rise: {edge: fz, rises_from: 8 N, to: 2 N}", "2 N}",
        "detector 'rise': 'to' must be above 'rises_from'"),
}

# a skill parameter whose kind follows the skill's axis, the axis written or its default
CASES |= {
    "press_force_a_torque_along_the_default_z": (
        APPROACH, "behaviour: {skill: press, params: {force: -1.5 N*m}}", "-1.5 N*m",
        "press force expects N, got N*m"),
    "press_force_a_force_about_rz": (
        APPROACH, "behaviour: {skill: press, params: {axis: rz, force: -15 N}}", "-15 N}",
        "press force expects N*m, got N"),
    "press_force_expression_a_force_about_rz": (
        APPROACH, "behaviour: {skill: press, params: {axis: rz, force: '-15 N * depth / depth'}}", "'-15 N",
        "press force expects torque, got force"),
    "wiggle_amplitude_a_length_about_the_default_rz": (
        APPROACH, APPROACH[:-1] + ", wiggle: {amplitude: 2 mm, frequency: 5 Hz}}", "2 mm",
        "wiggle amplitude expects rad, got mm"),
    "wiggle_amplitude_an_angle_along_x": (
        APPROACH, APPROACH[:-1] + ", wiggle: {axis: x, amplitude: 2 deg, frequency: 5 Hz}}", "2 deg",
        "wiggle amplitude expects m, got deg"),
}

KEYS = "(allowed: use, skill, params, force, stiffness, damping, max_spring_force, wiggle)"

CASES |= {
    "template_unknown_key": (
        "initial: approach\n", "behaviours:\n  pushing: {skill: hold, colour: red}\ninitial: approach\n",
        "colour", f"unknown key 'colour' in behaviour template {KEYS}"),
    "behaviour_unknown_key": (
        APPROACH, "behaviour: {skill: hold, colour: red}", "colour",
        f"unknown key 'colour' in behaviour of state 'approach' {KEYS}"),
    "transition_not_a_mapping": (
        "      - {on: too_long, to: fault}\n  search", "      - 5\n  search", "5\n  search",
        "transition of state 'approach' must be a mapping (key: value), got 5"),
    "change_from_of_another_kind": (
        DETECTOR, DETECTOR + "\n  moved: {change: z, from: 5 N, by: 1 mm}", "5 N",
        "detector 'moved' from expects length, got force"),
}


CASES |= {
    "transition_do_one_item_unknown_variable": (  # one item stands for a one-item list
        "{on: contact, do: [z0 = z], to: search}", "{on: contact, do: 'q = z', to: search}", "q = z",
        "cannot assign to 'q': not a declared variable (variables: depth, z0)"),
    "initial_choice_to_not_a_name": (
        COMPOSITE, COMPOSITE + "    initial: [{to: 5}]\n" + INNER, "5}",
        "initial choice 'to' must be a name, got 5"),
    "initial_choice_to_unknown": (  # placed at the choice's 'to', not at the file's start
        COMPOSITE, COMPOSITE + "    initial: [{if: z > 0 mm, to: inner}, {to: outer}]\n" + INNER, "outer}",
        "initial 'outer' is not a substate of 'approach' (inner)"),
    "state_controller_not_a_name": (
        "  accept: {final: true}", "  accept: {final: true, controller: 3}", "3}",
        "controller of state 'accept' must be a name, got 3"),
    "skill_force_expression_above_the_limit": (  # a constant expression is checked as a value
        APPROACH, "behaviour: {skill: press, params: {axis: z, force: '-150 N * 2'}}", "'-150",
        "press force -300 N: 300 N is above the safety limit of 200 N"),
    "skill_parameter_expression_not_positive": (
        APPROACH, "behaviour: {skill: spiral, params: {clearance: '1 mm - 2 mm', max_radius: 5 mm}}", "'1 mm",
        "spiral clearance must be positive, got '1 mm - 2 mm'"),
    "skill_without_parameters_given_one": (
        APPROACH, "behaviour: {skill: hold, params: {speed: 1 mm/s}}", "speed: 1",
        "skill 'hold' has no parameter 'speed' (parameters: none)"),
    "entry_resets_an_unknown_state": (
        COMPOSITE, "  approach:\n    entry: [reset(nosuch)]\n", "reset(nosuch)",
        "reset of unknown state 'nosuch' (states: approach, search, insert, accept, fault)"),
    "exit_resets_an_unknown_state": (
        COMPOSITE, "  approach:\n    exit: [reset(serch)]\n", "reset(serch)",
        "reset of unknown state 'serch' (states: approach, search, insert, accept, fault); did you mean 'search'?"),
    "change_hold_in_another_unit": (
        DETECTOR, DETECTOR + "\n  moved: {change: z, from: entry, by: 1 mm, hold: 2 mm}", "2 mm}",
        "detector 'moved' hold expects s, got mm"),
    "detector_signal_a_list": (
        DETECTOR, DETECTOR + "\n  many: {signal: '[fz, fx]', above: 1 N}", "'[fz",
        "detector 'many' signal must be a quantity, got a list"),
}


GAINS = "behaviour: {skill: press, params: {axis: z, force: -15 N}, stiffness: "

CASES |= {  # a behaviour's stiffness as a constant expression, and a plain one past float range
    "behaviour_stiffness_expression_not_positive": (
        APPROACH, GAINS + "{x: '2000 N/m - 3000 N/m'}}", "'2000 N/m -",
        "x stiffness must be positive, got '2000 N/m - 3000 N/m'"),
    "behaviour_stiffness_not_finite": (
        APPROACH, GAINS + "{x: 1e400 N/m}}", "1e400 N/m}",
        "x stiffness: expected a finite value, got '1e400 N/m'"),
    "edge_falls_from_of_another_kind": (
        DETECTOR, DETECTOR + "\n  drop: {edge: fz, falls_from: 8 mm, to: 2 N}", "8 mm,",
        "detector 'drop' falls_from expects force, got length"),
}


CASES |= {
    "initial_choice_without_to": (  # placed at the choice, not at the composite
        COMPOSITE, COMPOSITE + "    initial: [{if: z > 0 mm, to: inner}, {}]\n" + INNER, "{}]",
        "initial choice needs 'to'"),
    "change_lowpass_a_time": (
        DETECTOR, DETECTOR + "\n  moved: {change: z, from: entry, by: 1 mm, lowpass: 5 ms}", "5 ms}",
        "detector 'moved' lowpass expects Hz, got ms"),
}


def test_a_constant_stiffness_expression_is_read_and_the_next_axis_too(tmp_path):
    """A constant expression is folded to its SI value where it is written, and the axes
    after it are read as well (each axis its own value)."""
    path = edited(tmp_path, APPROACH, GAINS + "{x: '2 * 1000 N/m', y: 3000 N/m}}")
    assert load_task(path).states["approach"].behaviour.stiffness == {"x": 2000.0, "y": 3000.0}


def test_a_skill_parameters_place_is_its_value(tmp_path):
    """Each skill parameter's place, kept for the feasibility findings about it
    (chamfer/feasibility.py), is where its value is written."""
    path = edited(tmp_path, "", "")
    locs = load_task(path).states["search"].behaviour.locs
    for key, needle in (("params.speed", "15 mm/s"), ("params.max_radius", "23 mm}"), ("force.z", "-10 N}")):
        assert f"{locs[key].line}:{locs[key].col}" == place(path, needle)


@pytest.mark.parametrize("template,state_writes,needle", [
    ("-15 N", "{use: pushing, params: {force: 5 mm}}", "5 mm}"),        # the state's override
    ("-15 mm", "{use: pushing, params: {axis: z}}", "-15 mm}")])         # the template's own
def test_a_parameter_merged_from_a_template_is_refused_where_it_is_written(tmp_path, template, state_writes, needle):
    """A template's parameters merged with the state's (``use:``): a wrong unit is refused
    at its own value, the state's override or the template's."""
    path = edited(tmp_path, "initial: approach\n",
                  f"behaviours:\n  pushing: {{skill: press, params: {{axis: z, force: {template}}}}}\ninitial: approach\n")
    path.write_text(path.read_text().replace("behaviour: {skill: press, params: {axis: z, force: -20 N}}",
                                             f"behaviour: {state_writes}"))
    assert refusal(path) == f"{place(path, needle)}: press force expects N, got mm"


def test_a_behaviour_from_a_template_is_placed_where_the_state_writes_it(tmp_path):
    """A behaviour expanded from a template, by its name alone or by ``use:``, is placed
    at the state's own behaviour (where feasibility findings about it point), not at the
    template nor nowhere."""
    path = edited(tmp_path, "initial: approach\n",
                  "behaviours:\n  pushing: {skill: press, params: {axis: z, force: -15 N}}\ninitial: approach\n")
    text = path.read_text().replace(APPROACH, "behaviour: pushing").replace(
        "behaviour: {skill: press, params: {axis: z, force: -20 N}}", "behaviour: {use: pushing, params: {force: -20 N}}")
    path.write_text(text)
    states = load_task(path).states
    for state, needle in (("approach", "pushing\n"), ("insert", "{use: pushing")):
        loc = states[state].behaviour.loc
        assert f"{loc.line}:{loc.col}" == place(path, needle)


@pytest.mark.parametrize("case", CASES)
def test_refusal_is_located(tmp_path, case):
    old, new, needle, message = CASES[case]
    path = edited(tmp_path, old, new)
    assert refusal(path) == f"{place(path, needle)}: {message}"
