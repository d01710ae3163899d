"""The audit of accepts against the truth (chamfer/scenarios.py), without physics.

The audit is the harness's judge of the program's own judge: an ``accept`` the fixture's
ground truth calls not assembled is a false accept, a ``fault`` it calls assembled a
hidden success. These tests give it stand-in runs whose truth is known.
"""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from chamfer import scenarios
from chamfer.scenarios import audit, audit_counts, audit_fields, audit_problems


def _run(assembled=None, on_robot=False):
    """A finished run whose scene's truth says ``assembled`` (None: no truth declared);
    ``on_robot``: the scene is the robot's own (an arm that rebuilds it, the Kinova)."""
    robot = SimpleNamespace(mj_model="model", mj_data="data")
    seen = []

    def check(model, data):
        seen.append((model, data))
        return assembled, "why it is so"

    scene = SimpleNamespace(assembled=check) if assembled is not None else SimpleNamespace()
    if on_robot:
        robot.scene = scene
        run = SimpleNamespace(robot=robot, scene=SimpleNamespace())  # the task's: no truth
    else:
        run = SimpleNamespace(robot=robot, scene=scene)
    return run, seen


@pytest.mark.parametrize("truth", [True, False])
def test_audit_reads_the_truth_in_the_robots_final_state(truth):
    run, seen = _run(truth)
    assert audit(run) == (truth, "why it is so")
    assert seen == [("model", "data")]


def test_audit_reads_the_robots_own_scene_before_the_tasks():
    run, _ = _run(True, on_robot=True)
    assert audit(run) == (True, "why it is so")


def test_audit_is_none_where_the_fixture_declares_no_truth():
    run, _ = _run(None)
    assert audit(run) is None
    assert audit_fields(run, "accept") == {"assembled": None, "audit": ""}


def test_audit_makes_the_verdict_a_plain_bool():
    run, _ = _run(True)
    run.scene.assembled = lambda m, d: (1, "one")
    assert audit(run) == (True, "one") and type(audit(run)[0]) is bool


@pytest.mark.parametrize("outcome, assembled, problem", [
    ("accept", True, None), ("accept", False, "false accept"),
    ("fault", False, None), ("fault", True, "hidden success"),
    ("timeout", True, None), ("timeout", False, None),
])
def test_audit_problems_name_false_accepts_and_hidden_successes(outcome, assembled, problem):
    got = audit_problems(outcome, (assembled, "the tip 3.0 mm above the plate"))
    if problem is None:
        assert got == []
    else:
        assert len(got) == 1 and got[0].startswith(problem) and "3.0 mm above" in got[0]
    assert audit_problems(outcome, None) == []


def test_audit_fields_carry_the_verdict_and_the_problem():
    run, _ = _run(False)
    assert audit_fields(run, "accept") == {
        "assembled": False, "audit": "false accept: the truth says not assembled (why it is so)"}
    assert audit_fields(run, "fault") == {"assembled": False, "audit": ""}
    run, _ = _run(True)
    assert audit_fields(run, "fault")["audit"].startswith("hidden success")
    assert audit_fields(run, "accept") == {"assembled": True, "audit": ""}


def test_audit_counts_count_each_kind_only_where_the_truth_is_known():
    trials = [
        {"outcome": "accept", "assembled": False},   # false accept
        {"outcome": "accept", "assembled": False},   # false accept
        {"outcome": "accept", "assembled": True},
        {"outcome": "accept", "assembled": None},    # no truth: neither
        {"outcome": "accept"},                       # an errored trial: no field
        {"outcome": "fault", "assembled": True},     # hidden success
        {"outcome": "fault", "assembled": True},     # hidden success
        {"outcome": "fault", "assembled": True},     # hidden success (three: no other count of
                                                     # the list's fault or True entries is three)
        {"outcome": "fault", "assembled": False},
        {"outcome": "fault", "assembled": None},
        {"outcome": "timeout", "assembled": True},   # not a fault: not hidden
        {"outcome": "error"},
    ]
    assert audit_counts(trials) == {"false_accepts": 2, "hidden_successes": 3}
    assert audit_counts([]) == {"false_accepts": 0, "hidden_successes": 0}


def test_run_scenario_runs_the_seed_and_joins_the_unmet_expectations_and_the_audit(monkeypatch):
    """The seed, injections, scene parameters and robot reach the run; the bounds judged
    are the run's robot's (a per-robot bound), and the audit's verdict is joined to them."""
    from chamfer.automata.schema import Expect

    made = {}

    class FakeRun:
        def __init__(self, task, seed, inject, scene_params, robot=None):
            made.update(task=task, seed=seed, inject=inject, params=scene_params, robot=robot)
            self.robot_name = robot
            self.robot = SimpleNamespace(mj_model=None, mj_data=None)
            self.scene = SimpleNamespace(assembled=lambda m, d: (False, "tip outside"))

        def execute(self):
            return SimpleNamespace(outcome="accept", fault=None, sim_time=3.0, peak_force=10.0,
                                   visited=["approach", "accept"], events=[])

    monkeypatch.setattr(scenarios, "Run", FakeRun)
    expect = Expect(outcome="accept", time_below=2.0,
                    per_robot={"time_below": {"adeptone": 2.0, "kinova": 4.0}})
    scenario = SimpleNamespace(inject=["x"], params={"p": 1}, expect=expect)
    result, problems = scenarios.run_scenario("task", scenario, 7)
    assert made == {"task": "task", "seed": 7, "inject": ["x"], "params": {"p": 1}, "robot": None}
    assert result.outcome == "accept"
    assert problems == ["took 3.00 s, expected below 2 s",
                        "false accept: the truth says not assembled (tip outside)"]
    # on the Kinova its own bound holds (3 s < 4 s); the audit still speaks
    _, problems = scenarios.run_scenario("task", scenario, 7, robot="kinova")
    assert made["robot"] == "kinova"
    assert problems == ["false accept: the truth says not assembled (tip outside)"]


def test_an_unexpected_outcome_says_why_the_run_ended():
    """A failed scenario is read by a person: it names the fault's reason, or says there
    was none (a timeout, an accept where a fault was expected)."""
    from chamfer.automata.schema import Expect
    from chamfer.scenarios import unmet

    def result(outcome, fault):
        return SimpleNamespace(outcome=outcome, fault=fault, sim_time=1.0, peak_force=1.0,
                               visited=[], events=[])
    faulted = unmet(Expect(outcome="accept"), result("fault", "contact force 250.0 N"))
    assert faulted == ["outcome fault (contact force 250.0 N), expected accept"]
    assert unmet(Expect(outcome="accept"), result("timeout", None)) == [
        "outcome timeout (no fault), expected accept"]
