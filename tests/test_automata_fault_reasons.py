"""Every run-time fault's reason names the state it arose in (automata/executor.py
``_reason``): the entry, exit and transition actions, a guard, an initial choice, a skill
or a modifier refusing its parameters. A load and two ticks each, no physics (ms)."""

from pathlib import Path

import numpy as np
import pytest

from chamfer.automata.compiler import compile_task
from chamfer.automata.executor import Executor
from chamfer.automata.loader import load_task_text
from chamfer.signal_stage import SignalStage

AXES = ("x", "y", "z", "rz")
MINIMAL = (Path(__file__).parent / "data" / "minimal.yaml").read_text()
WAIT = "  wait:\n    transitions:\n      - {on: contact, to: accept}\n"
DIV = "z0 / (z0 - z0) * 1 mm"  # z0 = 0 mm: a division by zero at run time

# the states section's edit -> the fault's exact reason (contact at the first and third ticks)
CASES = {
    "entry action of a substate": (
        "  wait:\n    transitions:\n      - {on: contact, to: inner}\n"
        f"  work:\n    initial: inner\n    states:\n      inner: {{entry: [depth = {DIV}]}}\n",
        "expression error in state 'work.inner': float division by zero"),
    "exit action": (
        f"  wait:\n    exit: [depth = {DIV}]\n    transitions:\n      - {{on: contact, to: accept}}\n",
        "expression error in state 'wait': float division by zero"),
    "guard declared by the parent": (
        "  wait:\n    transitions:\n      - {on: contact, to: child}\n"
        "  work:\n    initial: child\n    transitions:\n"
        f"      - {{on: contact, if: {DIV} > 0 mm, to: accept}}\n"
        "    states:\n      child: {}\n",
        "expression error in state 'work': float division by zero"),
    "transition action": (
        f"  wait:\n    transitions:\n      - {{on: contact, do: [depth = {DIV}], to: accept}}\n",
        "expression error in state 'wait': float division by zero"),
    "initial choice": (
        "  wait:\n    transitions:\n      - {on: contact, to: work}\n"
        f"  work:\n    initial: [{{if: {DIV} > 0 mm, to: a}}, {{to: b}}]\n"
        "    states: {a: {}, b: {}}\n",
        "expression error in state 'work': float division by zero"),
    "skill refusing a parameter": (
        "  wait:\n    transitions:\n      - {on: contact, to: search}\n"
        "  search:\n    behaviour: {skill: raster, params: {width: 4 mm, height: 4 mm, step: z0}}\n",
        "skill 'raster' in state 'search': parameter 'step' must be positive, got 0.0"),
    "modifier refusing a parameter": (
        "  wait:\n    transitions:\n      - {on: contact, to: shake}\n"
        "  shake:\n    behaviour: {skill: hold, wiggle: {axis: x, amplitude: z0 - 1 mm, frequency: 5 Hz}}\n",
        "wiggle in state 'shake': amplitude must be finite and not negative, got -0.001"),
    "modifier parameter overflowing to inf": (
        "  wait:\n    transitions:\n      - {on: contact, to: shake}\n"
        "  shake:\n    behaviour: {skill: hold, wiggle: {axis: x, amplitude: '(z0 - 1 mm) * 1e300 * 1e300',"
        " frequency: 5 Hz}}\n",
        "wiggle in state 'shake': parameter amplitude = -inf, not a finite value"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_run_time_fault_names_the_state_it_arose_in(case):
    states, reason = CASES[case]
    text = MINIMAL.replace(WAIT, states)
    ex = Executor(compile_task(load_task_text(text, "t.yaml")), AXES)
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    stage = SignalStage(AXES)
    ex.start(stage.update(0.0, pose, np.zeros(4), [0.0] * 6), pose)
    assert ex.state != "fault"
    for i, fz in enumerate((9.0, 0.0, 9.0)):  # contact, then (re-armed) contact again
        ex.tick(stage.update(0.001 * (i + 1), pose, np.zeros(4), [0.0, 0.0, fz, 0.0, 0.0, 0.0]), pose)
    assert ex.state == "fault" and ex.events[-1].reason == reason


@pytest.mark.parametrize("sect,value", [("stiffness", "z0 / depth * 2000 N/m"),
                                        ("damping", "z0 / depth * 600 N*s/m"),
                                        ("max_spring_force", "z0 / depth * 20 N")])
def test_a_gain_expression_of_exactly_zero_on_entry_faults_and_holds_on_positive_gains(sect, value):
    """``z0 / depth * 2000 N/m`` is 0 N/m when ``search`` is entered (z0 = 0 mm): a spring of
    zero holds no position, a cap of zero pulls with none (docs/robots.md: a gain not
    finite and positive faults the run). The run faults with the state, axis and value in its reason, and the behaviour
    the motors get next is the fault state's hold on the controller's positive gains,
    never the zero."""
    states = ("  wait:\n    transitions:\n      - {on: contact, to: search}\n"
              f"  search:\n    behaviour: {{skill: hold, {sect}: {{z: '{value}'}}}}\n")
    text = MINIMAL.replace(WAIT, states)
    ex = Executor(compile_task(load_task_text(text, "t.yaml")), AXES)
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    stage = SignalStage(AXES)
    ex.start(stage.update(0.0, pose, np.zeros(4), [0.0] * 6), pose)
    b = ex.tick(stage.update(0.001, pose, np.zeros(4), [0.0, 0.0, 9.0, 0.0, 0.0, 0.0]), pose)
    line = next(n for n, s in enumerate(text.splitlines(), 1) if value in s)   # where it is written
    col = text.splitlines()[line - 1].index(f"'{value}'") + 1
    assert ex.state == "fault" and ex.events[-1].reason == \
        f"t.yaml:{line}:{col}: state 'search': z {sect} = 0.0, not a finite positive value"
    assert b.stiffness.tolist() == [2000, 2000, 2000, 20] and b.damping.tolist() == [300, 300, 600, 2]


@pytest.mark.parametrize("value, shown", [("k * 1 N/m", "0.0"), ("(k + 1e308) * 10 N/m", "inf")])
def test_a_fault_states_gain_unusable_on_entry_is_cited_where_it_is_written(value, shown):
    """The fault state's stiffness is 0 (or infinite) once its entry has run: it stands in
    on the controller's, and the reason says where in the task file the gain is written."""
    text = MINIMAL.replace("{z0: 0 mm, depth: 9 mm}", "{z0: 0 mm, depth: 9 mm, k: 500}").replace(
        "  fault: {final: true}", f"  fault: {{final: true, entry: [k = 0], behaviour: {{stiffness: {{x: '{value}'}}}}}}")
    ex = Executor(compile_task(load_task_text(text, "t.yaml")), AXES)
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(SignalStage(AXES).update(0.0, pose, np.zeros(4), [0.0] * 6), pose)
    ex.fault("force limit", 0.5)
    line = len(text.splitlines())
    col = text.splitlines()[-1].index(f"'{value}'") + 1
    assert ex.state == "fault" and ex.events[-1].reason == (
        f"force limit; and entering 'fault' failed: t.yaml:{line}:{col}: "
        f"state 'fault': x stiffness = {shown}, not a finite positive value")
