"""`chamfer test PATH...`: every scenario of every task file, as a CI step.

    chamfer test tasks/ my_cell.yaml --jobs 2 --junit report.xml -k robust
    chamfer test tasks/peg_in_hole.yaml --robot kinova

``--robot`` runs the scenarios on another robot than the files name; an expectation
given per robot (``time_below: {adeptone: 19 s, kinova: 40 s}``, likewise ``outcome``,
``visited``, ``events``) is that robot's, and one the file gives no value for on that
robot is not checked (said on stderr).

Each seed of a scenario is one run; a statistical scenario (``trials: N``) is judged
over its trials together (chamfer/statistical.py). Runs go to worker processes; a
progress bar, then a table (task, scenario, seeds passed, time), then each failure named
by task, scenario, seed and the unmet expectation. Exit 0 when every expectation holds,
1 when any does not, 2 for bad input (a file that does not load, a run that cannot be
built, nothing selected).

The pytest plugin (chamfer/pytest_plugin.py) runs the same ``Case`` objects through the
same ``run_seed``: one meaning of "passes".
"""

from __future__ import annotations

import fnmatch
import sys
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from xml.etree import ElementTree as ET

from .examples import NotFound, resolve, task_files

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


class BadInput(Exception):
    """One line for the user, exit 2."""


@dataclass(frozen=True)
class Case:
    """One scenario of one task file: its seeds, run one by one or as trials."""

    path: str
    task: str          # the file's stem, as the table shows it
    scenario: str
    seeds: tuple[int, ...]
    statistical: bool
    line: int = 0
    overrides: tuple[tuple[str, str], ...] = ()   # --set-file / --set, applied to the file
    robot: str | None = None                      # --robot (None: the file's)

    @property
    def id(self) -> str:
        return f"{self.task}:{self.scenario}"


@dataclass
class SeedResult:
    """What one run of one seed did; plain data (it crosses process boundaries)."""

    path: str
    scenario: str
    seed: int
    outcome: str = ""
    fault: str | None = None
    sim_time: float = 0.0
    wall_time: float = 0.0
    visited: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)   # unmet per-run expectations
    error: str | None = None                            # the run could not be built


Overrides = tuple[tuple[str, str], ...]


@lru_cache(maxsize=64)
def _task(path: str, mtime: float, overrides: Overrides):
    from chamfer.automata import load_task

    return load_task(path, dict(overrides))


def load(path: str, overrides: Overrides = ()):
    """The task with ``overrides`` (``--set`` pairs) applied, cached per process: a
    worker runs many seeds of one file."""
    return _task(str(path), Path(path).stat().st_mtime, tuple(overrides))


def cases_of(path: Path, overrides: dict[str, str] | None = None, robot: str | None = None) -> list[Case]:
    """The scenarios of one task file, loaded with ``overrides`` as `chamfer run --set`
    applies them, to run on ``robot`` (None: the file's); BadInput (its located error)
    if it does not load."""
    from chamfer.automata import TaskError

    pairs = tuple((overrides or {}).items())
    try:
        task = load(str(path), pairs)
    except TaskError as e:
        # an override's error is located in the override, not the file: say which file
        raise BadInput(f"{path}: {e}" if pairs and str(e).startswith("<override") else str(e)) from None
    return [Case(str(path), path.stem, s.name, tuple(s.seeds), bool(s.trials),
                 s.loc.line if s.loc else 0, pairs, robot) for s in task.scenarios]


def collect(paths: list[str], pattern: str | None = None,
            overrides: dict[str, str] | None = None, robot: str | None = None) -> tuple[list[Case], list[str]]:
    """The cases under ``paths`` (files, directories, shipped examples by name) that
    ``pattern`` selects, each file loaded with ``overrides``, and the task files found
    without scenarios."""
    files: list[Path] = []
    for text in paths:
        p = Path(text)
        if p.is_dir():
            found = task_files(p)
            if not found:
                raise BadInput(f"{text}: no task files in this directory")
            files += found
        else:
            try:
                files.append(resolve(text))
            except NotFound as e:
                raise BadInput(str(e)) from None
    cases, empty = [], []
    for f in dict.fromkeys(files):  # a file given twice runs once
        mine = cases_of(f, overrides, robot)
        if not mine:
            empty.append(str(f))
        cases += [c for c in mine if selected(c, pattern)]
    return cases, empty


def selected(case: Case, pattern: str | None) -> bool:
    """``-k``: a glob or a case-insensitive substring of ``task:scenario``."""
    if not pattern:
        return True
    pat = pattern.lower()
    for name in (case.id.lower(), case.scenario.lower()):
        if fnmatch.fnmatchcase(name, pat) or pat in name:
            return True
    return False


def run_seed(path: str, scenario_name: str, seed: int, overrides: Overrides = (),
             robot: str | None = None) -> SeedResult:
    """One seed of one scenario, in this process, on ``robot`` (None: the file's)."""
    from .run import Run
    from .scenarios import audit, audit_problems, unmet
    from .scenes.display import without_meshes

    task = load(path, overrides)
    scenario = next(s for s in task.scenarios if s.name == scenario_name)
    out = SeedResult(path, scenario_name, seed)
    try:
        # A seed is judged, never drawn: its world has no display meshes (visual-only,
        # massless; the same physics), which spares each worker trimesh's and scipy's
        # imports, about 0.5 s of CPU.
        with without_meshes():
            run = Run(task, seed=seed, inject=scenario.inject, scene_params=scenario.params, robot=robot)
    except (KeyError, ValueError, RuntimeError, OSError) as e:
        msg = e.args[0] if isinstance(e, KeyError) and e.args else e
        out.error = f"{path}:{scenario.loc.line if scenario.loc else 1}:1: scenario {scenario_name!r} " \
                    f"seed {seed}: cannot build the run: {msg}"
        return out
    r = run.execute()
    out.outcome, out.fault, out.sim_time, out.wall_time = r.outcome, r.fault, r.sim_time, r.wall_time
    out.visited = list(r.visited)
    # the expectations, then the truth's audit of the outcome (chamfer/scenarios.py)
    out.problems = unmet(scenario.expect.on(run.robot_name), r) + audit_problems(r.outcome, audit(run))
    return out


def judge_statistical(case: Case, results: list[SeedResult]):
    """A statistical case's RateReport from its trials' results."""
    from .statistical import judge

    scenario = next(s for s in load(case.path, case.overrides).scenarios if s.name == case.scenario)
    return judge(scenario.expect.on(robot_name(case)), [(r.seed, r, r.problems) for r in results])


def robot_name(case: Case) -> str:
    """The robot the case runs on: ``--robot``'s, else the file's."""
    from .robots import resolve

    return resolve(case.robot or load(case.path, case.overrides).robot).name


def unchecked(case: Case) -> list[str]:
    """The expectations the scenario gives per robot but not for the robot it runs on."""
    scenario = next(s for s in load(case.path, case.overrides).scenarios if s.name == case.scenario)
    robot = robot_name(case)
    return [k for k, per in scenario.expect.per_robot.items() if robot not in per]


def _work(unit: tuple[str, str, int, Overrides, str | None]) -> SeedResult:
    return run_seed(*unit)


def execute(cases: list[Case], jobs: int = 1, on_result=None) -> list[SeedResult]:
    """Every seed of every case; ``jobs`` > 1 uses that many worker processes
    (chamfer/pool.py: a worker that dies is its run's error, the rest go on). Results in
    plan order; ``on_result(result)`` as each one arrives."""
    from .pool import Failed, make_pool

    units = [(c.path, c.scenario, s, c.overrides, c.robot) for c in cases for s in c.seeds]
    done: dict[int, SeedResult] = {}
    pool = make_pool(min(jobs, len(units)) or 1)
    try:
        for i, r in pool.map(_work, units):
            if isinstance(r, Failed):
                path, scenario, seed, _, _ = units[i]
                r = SeedResult(path, scenario, seed, error=f"{path}: scenario {scenario!r} seed {seed}: {r.reason}")
            done[i] = r
            if on_result:
                on_result(r)
    finally:
        pool.close()
    return [done[i] for i in sorted(done)]


@dataclass
class Row:
    """A scenario's line of the summary table."""

    case: Case
    results: list[SeedResult]
    rate: object = None  # RateReport for a statistical case

    @property
    def errors(self) -> list[str]:
        return [r.error for r in self.results if r.error]

    @property
    def failures(self) -> list[tuple[int, str]]:
        """(seed, unmet expectations) for each failed seed, or (-1, why) for a
        statistical scenario's verdict."""
        if self.rate is not None:
            return [(-1, p) for p in self.rate.problems]
        return [(r.seed, "; ".join(r.problems)) for r in self.results if r.problems and not r.error]

    @property
    def passed(self) -> int:
        return sum(1 for r in self.results if not r.problems and not r.error)

    @property
    def ok(self) -> bool:
        return not self.errors and not self.failures

    @property
    def wall(self) -> float:
        return sum(r.wall_time for r in self.results)


def rows_of(cases: list[Case], results: list[SeedResult]) -> list[Row]:
    rows, k = [], 0
    for c in cases:
        mine = results[k:k + len(c.seeds)]
        k += len(c.seeds)
        row = Row(c, mine)
        if c.statistical and not row.errors:
            row.rate = judge_statistical(c, mine)
        rows.append(row)
    return rows


def junit(rows: list[Row], out: Path) -> None:
    """JUnit XML: a test suite per task file, a test case per seed (per statistical
    scenario), the unmet expectations as the failure message."""
    suites = ET.Element("testsuites")
    by_file: dict[str, list[Row]] = {}
    for row in rows:
        by_file.setdefault(row.case.path, []).append(row)
    for path, mine in by_file.items():
        suite = ET.SubElement(suites, "testsuite", name=Path(path).stem, file=path)
        n = fails = errs = 0
        for row in mine:
            if row.rate is not None:
                n += 1
                tc = ET.SubElement(suite, "testcase", classname=row.case.task, name=row.case.scenario,
                                   time=f"{row.wall:.3f}", file=path, line=str(row.case.line))
                ET.SubElement(tc, "system-out").text = row.rate.summary()
                if row.rate.problems:
                    fails += 1
                    ET.SubElement(tc, "failure", message="; ".join(row.rate.problems)).text = \
                        "\n".join(f"seed {s}: {why}" for s, why in row.rate.failures)
                continue
            for r in row.results:
                n += 1
                tc = ET.SubElement(suite, "testcase", classname=row.case.task,
                                   name=f"{row.case.scenario}[seed{r.seed}]", time=f"{r.wall_time:.3f}",
                                   file=path, line=str(row.case.line))
                if r.error:
                    errs += 1
                    ET.SubElement(tc, "error", message=r.error)
                elif r.problems:
                    fails += 1
                    ET.SubElement(tc, "failure", message="; ".join(r.problems))
        suite.set("tests", str(n))
        suite.set("failures", str(fails))
        suite.set("errors", str(errs))
        suite.set("time", f"{sum(r.wall for r in mine):.3f}")
    ET.indent(suites)
    out.parent.mkdir(parents=True, exist_ok=True)
    ET.ElementTree(suites).write(out, encoding="utf-8", xml_declaration=True)


def table(rows: list[Row]):
    from rich.table import Table

    t = Table(title=None, show_edge=False, header_style="bold")
    for name, just in (("task", "left"), ("scenario", "left"), ("seeds passed", "right"),
                       ("sim time", "right"), ("wall time", "right"), ("", "left")):
        t.add_column(name, justify=just)
    for row in rows:
        sims = [r.sim_time for r in row.results if not r.error]
        mean = f"{sum(sims) / len(sims):.1f} s" if sims else "-"
        if row.rate is not None:
            passed = (f"{row.rate.successes}/{row.rate.trials} "
                      f"(bound {row.rate.bound:.3f}" + (f" vs {row.rate.at_least:g})" if row.rate.at_least is not None else ")"))
        else:
            passed = f"{row.passed}/{len(row.results)}"
        verdict = "[red]ERROR[/]" if row.errors else "[green]ok[/]" if row.ok else "[red]FAIL[/]"
        t.add_row(row.case.task, row.case.scenario, passed, mean, f"{row.wall:.1f} s", verdict)
    return t


def main(args, overrides: dict[str, str] | None = None) -> int:
    """`chamfer test PATH... [--jobs N] [--junit FILE] [-k PATTERN] [--robot NAME]`,
    every file loaded with ``overrides`` (``--set-file``, ``--set``)."""
    from rich.console import Console

    from .progress import Progress

    if args.jobs < 1:
        raise BadInput(f"chamfer test: --jobs must be at least 1, got {args.jobs}")
    robot = getattr(args, "robot", None)
    if robot is not None:
        from .robots import UnknownRobot, resolve

        try:
            robot = resolve(robot).name
        except UnknownRobot as e:
            raise BadInput(f"chamfer test: --robot: {e}") from None
    cases, empty = collect(args.paths, args.k, overrides, robot)
    for path in empty:
        print(f"{path}: no scenarios", file=sys.stderr)
    if not cases:
        raise BadInput("chamfer test: no scenarios" + (f" match -k {args.k!r}" if args.k else ""))
    for c in cases:
        for key in unchecked(c):
            print(f"{c.path}:{c.line}: scenario {c.scenario!r}: no {key} for {robot_name(c)}; "
                  "not checked", file=sys.stderr)
    total = sum(len(c.seeds) for c in cases)
    t0 = time.perf_counter()
    with Progress(total, "runs") as bar:
        results = execute(cases, args.jobs, lambda r: bar.advance(success=not (r.problems or r.error)))
    rows = rows_of(cases, results)
    out = Console(soft_wrap=True)
    if not out.is_terminal:  # a CI log: the table on one line per scenario
        out = Console(soft_wrap=True, width=160)
    out.print(table(rows))
    for row in rows:
        if row.rate is not None:
            out.print(f"{row.case.id}: {row.rate.summary()}", highlight=False)
    bad = [(row, s, why) for row in rows for s, why in row.failures]
    errors = [e for row in rows for e in row.errors]
    for row, seed, why in bad:
        where = f"scenario {row.case.scenario!r}" + (f" seed {seed}" if seed >= 0 else "")
        out.print(f"FAIL {row.case.path}:{row.case.line}: {where}: {why}", highlight=False, markup=False)
    for e in errors:
        print(e, file=sys.stderr)
    n_ok = sum(row.ok for row in rows)
    out.print(f"{n_ok}/{len(rows)} scenarios as expected, {total} runs in {time.perf_counter() - t0:.1f} s",
              highlight=False)
    if args.junit:
        junit(rows, Path(args.junit))
        out.print(f"JUnit report {args.junit}", highlight=False)
    return EXIT_USAGE if errors else EXIT_FAILED if bad else EXIT_OK
