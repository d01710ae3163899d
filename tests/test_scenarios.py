"""Every scenario of every task file under tasks/, one test per seed, collected
automatically: a new task file brings its own tests."""

from pathlib import Path

import pytest

from chamfer.automata import load_task
from chamfer.scenarios import run_scenario
from chamfer.scenes import FIXTURES

TASKS = sorted((Path(__file__).parent.parent / "tasks").glob("*.yaml"))


def _cases():
    for path in TASKS:
        task = load_task(path)
        # A task whose fixture is not built yet is reported as skipped, not silently left out.
        missing = task.scene.fixture not in FIXTURES
        marks = [pytest.mark.skip(reason=f"fixture {task.scene.fixture!r} not built yet")] if missing else []
        for scenario in task.scenarios:
            for seed in scenario.seeds:
                yield pytest.param(path, scenario.name, seed, marks=marks,
                                   id=f"{path.stem}:{scenario.name}:seed{seed}")


@pytest.mark.parametrize("path,scenario_name,seed", list(_cases()))
def test_scenario(path, scenario_name, seed):
    task = load_task(path)
    scenario = next(s for s in task.scenarios if s.name == scenario_name)
    result, problems = run_scenario(task, scenario, seed)
    assert not problems, f"{path.name} {scenario_name} seed {seed}: " + "; ".join(problems)


def test_every_task_file_has_scenarios():
    assert TASKS, "no task files found"
    for path in TASKS:
        assert load_task(path).scenarios, f"{path.name} has no scenarios"
