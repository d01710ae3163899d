"""A state may name its own control law: the run switches laws as states change."""

from pathlib import Path

from chamfer.automata import load_task
from chamfer.controllers.switch import Switch
from chamfer.run import Run
from chamfer.telemetry import Telemetry

TASK = Path(__file__).parent.parent / "tasks" / "peg_in_hole.yaml"


def task_with_insert_under(tmp_path, law: str):
    text = TASK.read_text().replace("  insert:\n    behaviour:",
                                    f"  insert:\n    controller: {law}\n    behaviour:")
    assert f"controller: {law}" in text
    path = tmp_path / "laws.yaml"
    path.write_text(text)
    return load_task(path)


class Laws(Telemetry):
    def __init__(self):
        self.seen = []

    def tick(self, t, signals, behaviour, state):
        self.seen.append((state, self.run.controller.active_name))


def test_the_active_law_follows_the_state(tmp_path):
    laws = Laws()
    run = Run(task_with_insert_under(tmp_path, "implicit"), seed=2, telemetry=laws)
    laws.run = run
    assert isinstance(run.controller, Switch)
    r = run.execute()
    assert r.outcome == "accept"
    by_state = {}
    for state, law in laws.seen:
        by_state.setdefault(state, set()).add(law)
    assert by_state["approach"] == {"nac"} and by_state["search"] == {"nac"}
    # selected on the very tick the event entered insert; accept (no law of its own)
    # goes back to the task's
    assert by_state["insert"] == {"implicit"} and by_state["accept"] == {"nac"}


def test_one_law_for_everything_on_request(tmp_path):
    run = Run(task_with_insert_under(tmp_path, "implicit"), seed=2, controller="nac")
    assert not isinstance(run.controller, Switch)
