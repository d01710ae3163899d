"""The language features one by one, on small task files built from tests/data/minimal.yaml
and driven tick by tick: hierarchy with entry/exit order, conditional initial substates,
deep and shallow history, reset, priorities, templates, include, overrides, typed
variables and run-time limits, and the schema and graph outputs."""

import json
from pathlib import Path

import numpy as np
import pytest

from chamfer.automata import Executor, TaskError, compile_task, load_task
from chamfer.automata.graph import render
from chamfer.automata.jsonschema import task_schema
from chamfer.automata.loader import load_task_text
from chamfer.signal_stage import SignalStage
from chamfer.cli import main
from chamfer.skills import REGISTRY as SKILLS

DATA = Path(__file__).parent / "data"
HEAD = (DATA / "minimal.yaml").read_text().split("variables:")[0]
AXES = ("x", "y", "z", "rz")


def task(body: str, overrides=None):
    return load_task_text(HEAD + body, "t.yaml", overrides)


class Run:
    def __init__(self, t):
        self.ex = Executor(compile_task(t), AXES)
        self.sb = SignalStage(AXES)
        self.t, self.fz, self.fx = 0.0, 0.0, 0.0
        self.pose = np.zeros(4)
        self.ex.start(self.sig(), self.pose)

    def sig(self):
        return self.sb.update(self.t, self.pose, np.zeros(4), [self.fx, 0, self.fz, 0, 0, 0])

    def run(self, seconds, **kw):
        for k, v in kw.items():
            setattr(self, k, v)
        for _ in range(int(round(seconds / 1e-3))):
            self.t = round(self.t + 1e-3, 9)
            self.b = self.ex.tick(self.sig(), self.pose)
        return self.ex.state


NESTED = """detectors:
  a: {signal: fz, above: 8 N}
  b: {signal: fx, above: 8 N}
  back: {signal: fz, below: -8 N}
variables: {log: '', n: 0}
initial: outer
states:
  outer:
    entry: ["log = log + 'E(outer)'"]
    exit: ["log = log + 'X(outer)'"]
    initial: one
    states:
      one:
        entry: ["log = log + 'E(one)'"]
        exit: ["log = log + 'X(one)'"]
        behaviour: {skill: spiral, params: {clearance: 3 mm, max_radius: 50 mm}}
        transitions:
          - {on: a, do: ["log = log + 'T'"], to: two}
      two:
        states:
          deep1:
            behaviour: {skill: spiral, params: {clearance: 3 mm, max_radius: 50 mm}}
            transitions: [{on: a, to: deep2}]
          deep2:
            behaviour: {skill: spiral, params: {clearance: 3 mm, max_radius: 50 mm}}
        initial: deep1
    transitions:
      - {on: b, to: away}
  away:
    transitions:
      - {on: back, if: n == 0, to: outer, HISTORY}
      - {on: back, if: n == 1, to: outer}
      - {on: a, to: accept}
  accept: {final: true}
  fault: {final: true}
""".replace("variables: {log: '', n: 0}\n", "")


def nested(history="resume: true"):
    return task(NESTED.replace("detectors:", "variables: {log: '', n: 0}\ndetectors:").replace("HISTORY", history))


def test_entry_exit_and_action_order():
    r = Run(nested())
    assert r.ex.state == "outer.one" and r.ex.variables["log"] == "E(outer)E(one)"
    r.run(0.001, fz=9)
    assert r.ex.state == "outer.two.deep1"
    assert r.ex.variables["log"] == "E(outer)E(one)X(one)T"   # exit, then do, then entry
    assert r.ex.visited == ["outer", "outer.one", "outer.two", "outer.two.deep1"]


def go_deep2_then_away(r):
    r.run(0.002, fz=9)          # one -> two.deep1
    r.run(0.002, fz=0)
    r.run(0.5, fz=9)            # deep1 -> deep2, then spiral for a while
    assert r.ex.state == "outer.two.deep2"
    sk = r.ex._skills["outer.two.deep2"]
    r.run(0.002, fz=0, fx=9)    # b: leave outer
    assert r.ex.state == "away"
    return sk, sk.elapsed


def test_deep_history_resumes_leaf_and_its_skill():
    r = Run(nested("resume: true"))
    sk, elapsed = go_deep2_then_away(r)
    r.run(0.002, fx=0, fz=-9)
    assert r.ex.state == "outer.two.deep2"
    assert r.ex._skills["outer.two.deep2"] is sk and sk.elapsed == pytest.approx(elapsed + 0.001)


def test_shallow_history_restores_the_child_only():
    r = Run(nested("history: shallow"))
    sk, _ = go_deep2_then_away(r)
    r.run(0.002, fx=0, fz=-9)
    assert r.ex.state == "outer.two.deep1"    # two restored; below it, its initial afresh


def test_no_history_starts_afresh_and_reset_forgets():
    r = Run(nested())
    r.ex.env["n"] = 1.0                      # the transition back without history
    go_deep2_then_away(r)
    r.run(0.002, fx=0, fz=-9)
    assert r.ex.state == "outer.one"
    text = NESTED.replace("detectors:", "variables: {log: '', n: 0}\ndetectors:").replace(
        "HISTORY", "resume: true").replace("- {on: b, to: away}", "- {on: b, do: [reset(two)], to: away}")
    r2 = Run(task(text))
    sk, _ = go_deep2_then_away(r2)
    r2.run(0.002, fx=0, fz=-9)
    # deep history brings outer back, but two was reset: it starts again at its initial
    assert r2.ex.state == "outer.two.deep1"
    assert "outer.two.deep2" not in r2.ex._skills or r2.ex._skills["outer.two.deep2"] is not sk


def test_conditional_initial_choice_sees_the_transitions_actions():
    t = task("""variables: {layer: 1, located: false}
detectors:
  a: {signal: fz, above: 8 N}
initial: wait
states:
  wait:
    transitions: [{on: a, do: [layer += 1], to: search}]
  search:
    initial: [{if: layer > 1 and not located, to: boundary}, {to: init}]
    states:
      boundary: {}
      init: {}
    transitions: [{on: a, to: accept}]
  accept: {final: true}
  fault: {final: true}
""")
    r = Run(t)
    r.run(0.001, fz=9)
    assert r.ex.state == "search.boundary"


def test_priority_orders_overlapping_transitions():
    body = """detectors:
  a: {signal: fz, above: 8 N}
initial: wait
states:
  wait:
    transitions:
      - {on: a, to: fault, PRIO1}
      - {on: a, to: accept, PRIO2}
  accept: {final: true}
  fault: {final: true}
"""
    with pytest.raises(TaskError, match="can fire together"):
        task(body.replace(", PRIO1", "").replace(", PRIO2", ""))
    r = Run(task(body.replace("PRIO1", "priority: 1").replace("PRIO2", "priority: 2")))
    r.run(0.002, fz=9)
    assert r.ex.state == "accept"


def test_exclusive_guards_need_no_priority():
    task("""variables: {layer: 1, kind: ring}
detectors:
  a: {signal: fz, above: 8 N}
initial: wait
states:
  wait:
    transitions:
      - {on: a, if: layer >= 7, to: accept}
      - {on: a, if: layer < 7 and kind == 'ring', to: fault}
      - {on: a, if: layer < 7 and kind == 'gear', to: fault}
      - {on: a, if: not (layer < 7) and False, to: fault}
  accept: {final: true}
  fault: {final: true}
""")


def test_templates_merge_params_and_axes():
    t = task("""detectors:
  a: {signal: fz, above: 8 N}
behaviours:
  down: {skill: press, params: {axis: z, force: -15 N}, damping: {z: 900 N*s/m}}
initial: s1
states:
  s1:
    behaviour: {use: down, params: {force: -30 N}, stiffness: {x: 500 N/m}}
    transitions: [{on: a, to: accept}]
  accept: {final: true}
  fault: {final: true}
""")
    b = t.states["s1"].behaviour
    assert b.skill == "press" and b.params == {"axis": "z", "force": -30.0}
    assert b.damping == {"z": 900.0} and b.stiffness == {"x": 500.0}


def test_include_and_overrides():
    t = load_task(DATA / "include" / "uses_common.yaml")
    assert t.variables == {"thickness": 0.011, "layer": 2.0} and set(t.detectors) == {"contact", "too_long"}
    t = load_task(DATA / "include" / "uses_common.yaml", {"layer": "5", "thickness": "12 mm"})
    assert t.variables["layer"] == 5.0 and t.variables["thickness"] == pytest.approx(0.012)
    with pytest.raises(TaskError, match="forms a cycle"):
        load_task(DATA / "include" / "loop_a.yaml")
    with pytest.raises(TaskError, match="thickness expects|cannot|variable 'thickness'"):
        load_task(DATA / "include" / "uses_common.yaml", {"thickness": "12 mmm"})


def test_lists_strings_and_runtime_limits_fault():
    t = task("""variables: {seen: [], name: peg}
detectors:
  a: {signal: fz, above: 8 N}
initial: wait
states:
  wait:
    transitions:
      - {on: a, if: len(seen) < 2000 and name == 'peg', do: ["seen = seen + seen + [len(seen)]"], to: wait}
  accept: {final: true}
  fault: {final: true}
""")
    r = Run(t)
    for _ in range(12):
        r.run(0.001, fz=9)
        r.run(0.001, fz=0)
    assert r.ex.state == "fault"
    assert "list longer than 1000" in r.ex.events[-1].reason
    assert len(r.ex.variables["seen"]) == 511


def test_runtime_division_by_zero_faults():
    r = Run(task("""variables: {k: 0}
detectors:
  a: {signal: fz / k, above: 8 N}
initial: wait
states:
  wait:
    transitions: [{on: a, to: accept}]
  accept: {final: true}
  fault: {final: true}
"""))
    r.run(0.002)
    assert r.ex.state == "fault" and "division" in r.ex.events[-1].reason


def test_skill_params_are_expressions_evaluated_on_entry():
    t = task("""variables: {gx: 0 mm}
detectors:
  a: {signal: fz, above: 8 N}
initial: wait
states:
  wait:
    transitions: [{on: a, do: [gx = 20 mm], to: go}]
  go:
    behaviour: {skill: goto, params: {x: gx * 2, y: 0 mm, speed: 10 mm/s}}
    transitions: [{on: done, to: accept}]
  accept: {final: true}
  fault: {final: true}
""")
    r = Run(t)
    r.run(0.002, fz=9)
    assert r.ex.state == "go"
    r.run(3.9, fz=0)
    assert r.ex.state == "go" and r.b.attractor[0] == pytest.approx(0.039, abs=1e-4)
    r.run(0.2)
    assert r.ex.state == "accept"


def test_schema_names_every_skill_detector_and_key():
    s = task_schema()
    json.dumps(s)
    assert s["$schema"].endswith("2020-12/schema")
    assert set(s["$defs"]["behaviour"]["properties"]["skill"]["enum"]) == set(SKILLS)
    assert "rect_search" in json.dumps(s["$defs"]["behaviour"]["allOf"])
    assert set(s["$defs"]["detector"]["properties"]["kind"]["enum"]) >= {"edge", "stall", "all"}
    assert s["additionalProperties"] is False and "include" in s["properties"]


def test_schema_and_graph_commands(capsys):
    assert main(["schema"]) == 0
    assert json.loads(capsys.readouterr().out)["title"] == "Chamfer task file"
    task_file = str(Path(__file__).parent.parent / "tasks" / "multi_tier.yaml")
    assert main(["graph", task_file]) == 0
    out = capsys.readouterr().out
    assert out.startswith("stateDiagram-v2\n")
    for line in ("    state search {", "        state search_initial <<choice>>",
                 "        search_initial --> boundary_location : [layer > 1 and not located]",
                 "    move --> search : contacted_layer [z0 - z <= 6 mm] / layer -= 1 (H*)",
                 "    move --> move : holes_aligned / z0 = z0 - thickness, layer += 1"):
        assert line in out.splitlines(), line
    assert main(["graph", task_file, "--format", "dot"]) == 0
    dot = capsys.readouterr().out
    assert dot.startswith('digraph "multi-tier" {') and "subgraph cluster_boundary_location {" in dot
    assert dot.count("{") == dot.count("}")


def test_graph_of_every_task_file():
    for path in (Path(__file__).parent.parent / "tasks").glob("*.yaml"):
        t = load_task(path)
        m = render(t, "mermaid")
        for s in t.all_states():
            assert s in m


def test_a_diagrams_transition_label_names_its_history():
    """``history: shallow`` is drawn ``(H)``, ``deep`` (and ``resume: true``) ``(H*)``,
    after the event, guard and actions, before the priority."""
    from types import SimpleNamespace

    from chamfer.automata.graph import label

    tr = SimpleNamespace(on="lost", guard=None, actions=[], history="shallow", priority=2)
    assert label(tr) == "lost (H) #2"
    assert label(SimpleNamespace(**(vars(tr) | {"history": "deep", "priority": 0}))) == "lost (H*)"
