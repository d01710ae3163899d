"""The pytest plugin: a repository's task files become tests, no conftest needed.

    # pyproject.toml                      # or pytest.ini: [pytest] chamfer_tasks = tasks
    [tool.pytest.ini_options]
    chamfer_tasks = ["tasks"]

``pytest`` then collects one test per seed of every scenario of every task file under
those directories (``--chamfer-tasks DIR`` adds more; a task file named on the command
line is collected too), and one test per statistical scenario (``trials: N``; skipped
with ``chamfer_statistical = false``, for suites that leave them to ``chamfer test``).
Test ids are ``path/to/task.yaml::scenario[seedN]``, the same in every process, so
pytest-xdist can share them out. Registered through the ``pytest11`` entry point.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from . import testing
from .examples import SUFFIXES, is_task_file


def pytest_addoption(parser):
    group = parser.getgroup("chamfer", "Chamfer task-file scenarios")
    group.addoption("--chamfer-tasks", action="append", default=[], metavar="DIR",
                    help="also collect the scenarios of the task files under DIR")
    parser.addini("chamfer_tasks", type="paths", default=[],
                  help="directories whose task files' scenarios are collected as tests")
    parser.addini("chamfer_statistical", type="bool", default=True,
                  help="run statistical scenarios (trials: N) as tests (default true)")


def _task_dirs(config) -> list[Path]:
    dirs = [Path(p) for p in config.getini("chamfer_tasks")]
    dirs += [Path(config.invocation_params.dir, d) for d in config.getoption("chamfer_tasks")]
    return [d.resolve() for d in dirs]


def pytest_configure(config):
    config.addinivalue_line("markers", "chamfer_statistical: a statistical scenario (trials: N)")
    from .extensions import load

    load()  # installed packages' skills, detector kinds, laws (docs/extending.md)
    # A plain `pytest` collects its testpaths; add the task directories not already
    # under one of them (explicit paths on the command line are left as given).
    from _pytest.config import Config

    if config.args_source == Config.ArgsSource.ARGS and not config.getoption("chamfer_tasks"):
        return
    args = [Path(config.invocation_params.dir, a.split("::")[0]).resolve() for a in config.args]
    for d in _task_dirs(config):
        if d.is_dir() and not any(d == a or a in d.parents for a in args):
            config.args.append(str(d))


def pytest_collect_file(file_path: Path, parent):
    if file_path.suffix not in SUFFIXES:
        return None
    path = file_path.resolve()
    config = parent.config
    named = any(Path(config.invocation_params.dir, a.split("::")[0]).resolve() == path for a in config.args)
    under = any(d in path.parents for d in _task_dirs(config))
    if (named or under) and is_task_file(path):
        return TaskFile.from_parent(parent, path=file_path)
    return None


class TaskFile(pytest.File):
    def collect(self):
        try:
            cases = testing.cases_of(self.path)
        except testing.BadInput as e:
            raise self.CollectError(str(e)) from None
        statistical = self.config.getini("chamfer_statistical")
        for case in cases:
            if case.statistical:
                item = StatisticalScenario.from_parent(self, name=case.scenario, case=case)
                item.add_marker(pytest.mark.chamfer_statistical)
                if not statistical:
                    item.add_marker(pytest.mark.skip(
                        reason="statistical scenario (chamfer_statistical = false): run `chamfer test`"))
                yield item
            else:
                for seed in case.seeds:
                    yield ScenarioSeed.from_parent(self, name=f"{case.scenario}[seed{seed}]", case=case, seed=seed)


class ScenarioFailed(Exception):
    pass


class _ScenarioItem(pytest.Item):
    def __init__(self, *, case: testing.Case, **kw):
        super().__init__(**kw)
        self.case = case

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, ScenarioFailed):
            return str(excinfo.value)
        return super().repr_failure(excinfo, style)

    def reportinfo(self):
        return self.path, max(self.case.line - 1, 0), f"{self.case.id}"


class ScenarioSeed(_ScenarioItem):
    """One seed of one scenario: its expectations hold."""

    def __init__(self, *, seed: int, **kw):
        super().__init__(**kw)
        self.seed = seed

    def runtest(self):
        r = testing.run_seed(self.case.path, self.case.scenario, self.seed)
        if r.error:
            raise ScenarioFailed(r.error)
        if r.problems:
            raise ScenarioFailed(f"{self.path.name}:{self.case.line}: scenario {self.case.scenario!r} "
                                 f"seed {self.seed}: " + "; ".join(r.problems))


class StatisticalScenario(_ScenarioItem):
    """All trials of a statistical scenario: the rate's bound and the times."""

    def runtest(self):
        results = [testing.run_seed(self.case.path, self.case.scenario, s) for s in self.case.seeds]
        errors = [r.error for r in results if r.error]
        if errors:
            raise ScenarioFailed(errors[0])
        rep = testing.judge_statistical(self.case, results)
        self.user_properties.append(("rate", rep.as_dict()))
        if rep.problems:
            raise ScenarioFailed(f"{self.path.name}:{self.case.line}: scenario {self.case.scenario!r}: "
                                 + "; ".join(rep.problems) + f"\n{rep.summary()}"
                                 + "".join(f"\n  seed {s}: {why}" for s, why in rep.failures))
