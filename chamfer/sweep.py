"""Randomised trials of one task under one or more controllers (`chamfer sweep`).

Trial i of a sweep with seed S runs the scene drawn from seed S + i, so a sweep is
deterministic for its seed and two controllers meet the same scenes, wherever the trials
run (chamfer.pool: worker processes or a Ray cluster; the simulation is single-threaded).
Results come back as plain dicts.
"""

from __future__ import annotations

import csv
import json
import math
import statistics
import sys
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from .files import write_whole

FIELDS = ("controller", "trial", "seed", "outcome", "sim_time", "wall_time", "peak_force", "fault",
          "fault_by", "last_event", "last_state", "assembled", "audit")


@dataclass(frozen=True)
class Trial:
    """One run of a sweep: the task file, its ``--set`` overrides, the law (None: the
    task's), its index and seed, ``max_time`` (s) and the robot (None: the task's)."""

    path: str
    overrides: tuple[tuple[str, str], ...]
    controller: str | None   # None: the task's law (as the robot runs it)
    index: int
    seed: int
    max_time: float | None
    robot: str | None = None  # None: the task's robot


def run_trial(trial: Trial) -> dict:
    # Imported here: a worker process pays for the import once, the parent need not.
    from chamfer.automata import load_task
    from chamfer.run import Run
    from chamfer.scenarios import audit_fields
    from chamfer.scenes.display import without_meshes

    task = load_task(trial.path, dict(trial.overrides))
    # A trial is never drawn: its world has no display meshes (visual-only, massless;
    # the physics is the same), which spares each worker trimesh's import and the
    # meshes' making, about 0.7 s of CPU.
    with without_meshes():
        run = Run(task, seed=trial.seed, controller=trial.controller, robot=trial.robot,
                  max_time=trial.max_time)
        r = run.execute()
    return {**audit_fields(run, r.outcome), "controller": r.controller, "trial": trial.index, "seed": trial.seed,
            "outcome": r.outcome, "sim_time": r.sim_time, "wall_time": r.wall_time,
            "peak_force": r.peak_force, "fault": r.fault or "", "fault_by": r.fault_by or "",
            "last_event": r.events[-1]["name"] if r.events else "",
            # the state it failed from (the last before fault, or where it timed out)
            "last_state": (r.visited[-2] if r.outcome == "fault" and len(r.visited) > 1
                           else r.visited[-1] if r.visited else "")}


def plan(path: str, controllers: list[str | None], trials: int, seed: int,
         overrides: dict[str, str] | None = None, max_time: float | None = None,
         robot: str | None = None) -> list[Trial]:
    """The trials of a sweep, as ``chamfer sweep`` makes them: ``trials`` per law in
    ``controllers`` (None: the task's own), seeds ``seed``, ``seed + 1``, …; ``overrides``
    as ``load_task``'s; ``max_time`` in s. ``execute`` runs them in spawned worker
    processes, so a script calls it under ``if __name__ == "__main__":``.

    Example::

        from chamfer import sweep

        if __name__ == "__main__":
            trials = sweep.plan("tasks/peg_in_hole.yaml", ["nac", "implicit"], 10, seed=100)
            results = sweep.execute(trials, jobs=2)    # one dict per trial, plan order
            print(sweep.format_table(sweep.summarise(results)))
    """
    ov = tuple(sorted((overrides or {}).items()))
    path = Path(path).resolve()   # workers (a Ray node's) need not share our directory
    return [Trial(str(path), ov, c, i, seed + i, max_time, robot)
            for c in controllers for i in range(trials)]


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep; ``results`` are the trials finished before it (plan order)."""

    def __init__(self, results: list[dict]):
        super().__init__()
        self.results = results


def execute(trials: list[Trial], jobs: int = 2, progress=sys.stderr, pool=None,
            on_result=None) -> list[dict]:
    """Run every trial on ``pool`` (chamfer.pool; default: ``jobs`` worker processes) and
    return the results in plan order (workers finish in any order). ``on_result(r)`` sees
    each as it finishes. A trial whose worker died is an ``error`` with the reason; on
    Ctrl-C the pool stops and ``Interrupted`` carries the finished trials."""
    from .pool import Failed, make_pool
    from .progress import Progress

    finished: dict[int, dict] = {}
    own = pool is None
    if own:
        pool = make_pool(jobs)
    try:
        with Progress(len(trials), "trials", progress) as bar:
            for i, r in pool.map(run_trial, trials):
                if isinstance(r, Failed):
                    r = failed(trials[i], r.reason)
                elif r["outcome"] == "interrupted":   # Ctrl-C inside an in-process run
                    raise KeyboardInterrupt
                finished[i] = r
                bar.advance(success=r["outcome"] == "accept")
                if on_result is not None:
                    on_result(r)
    except KeyboardInterrupt:
        _named(trials, finished)
        raise Interrupted([finished[i] for i in sorted(finished)]) from None
    finally:
        if own:
            pool.close()
    _named(trials, finished)
    return [finished[i] for i in sorted(finished)]


def _named(trials: list[Trial], finished: dict[int, dict]) -> None:
    """A trial that returned nothing under the task's own law (controller None) takes the
    law its siblings reported, so the summary counts it in their row."""
    law = {trials[i].controller: r["controller"] for i, r in finished.items() if r["outcome"] != "error"}
    for i, r in finished.items():
        if r["outcome"] == "error" and not r["controller"]:
            r["controller"] = law.get(trials[i].controller, "")


def failed(trial: Trial, reason: str) -> dict:
    """The row of a trial that returned no result (its worker died, or it raised)."""
    return {"controller": trial.controller or "", "trial": trial.index, "seed": trial.seed,
            "outcome": "error", "sim_time": math.nan, "wall_time": math.nan,
            "peak_force": math.nan, "fault": reason, "last_event": "", "last_state": "",
            "assembled": None, "audit": ""}


def _failure(r: dict) -> str:
    """A short, countable name for how a trial failed."""
    if r["outcome"] == "error":   # no result: the worker's fate, not the task's
        return "error: " + r["fault"].split(":")[0]
    if r["fault"] and r.get("fault_by") != "program":  # the supervisor: its reason without the numbers
        return "supervisor: " + r["fault"].split(" above")[0].split(" beyond")[0].split(":")[0]
    if r["outcome"] == "fault":  # the program's own way to fault
        return f"{r['last_event']} in {r['last_state']}"
    return f"{r['outcome']} in {r['last_state']}"


def summarise(results: list[dict]) -> list[dict]:
    """Per controller: successes, time and peak force statistics over the successes,
    the most common way of failing, and the audit's counts."""
    from .scenarios import audit_counts

    rows = []
    for c in dict.fromkeys(r["controller"] for r in results):
        mine = [r for r in results if r["controller"] == c]
        ok = [r for r in mine if r["outcome"] == "accept"]
        times = [r["sim_time"] for r in ok]
        peaks = [r["peak_force"] for r in ok]
        fails = Counter(_failure(r) for r in mine if r["outcome"] != "accept")
        rows.append({
            "controller": c, "trials": len(mine), "successes": len(ok),
            "time_mean": statistics.fmean(times) if times else math.nan,
            "time_std": statistics.stdev(times) if len(times) > 1 else math.nan,
            "peak_force_mean": statistics.fmean(peaks) if peaks else math.nan,
            "peak_force_max": max(peaks) if peaks else math.nan,
            "common_failure": f"{fails.most_common(1)[0][0]} ({fails.most_common(1)[0][1]})" if fails else "",
            **audit_counts(mine),   # the truth's verdict on the outcomes (test harness only)
        })
    return rows


def format_table(rows: list[dict]) -> str:
    w = max([12, *(len(r["controller"]) + 2 for r in rows)])  # current_impedance is long
    head = f"{'controller':<{w}}{'success':>10}{'time mean':>11}{'σ':>7}{'peak F':>9}{'max F':>8}  most common failure"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['controller']:<{w}}{r['successes']:>5}/{r['trials']:<4}"
                     f"{_num(r['time_mean'], 9, 2, ' s')}{_num(r['time_std'], 7, 2)}"
                     f"{_num(r['peak_force_mean'], 7, 1, ' N')}{_num(r['peak_force_max'], 6, 1, ' N')}"
                     f"  {r['common_failure']}")
    if rows and "false_accepts" in rows[0]:
        lines.append("audit: " + ", ".join(
            f"{r['controller']} {r['false_accepts']} false accepts, {r['hidden_successes']} hidden successes"
            for r in rows))
    return "\n".join(lines)


def _num(v: float, width: int, digits: int, unit: str = "") -> str:
    """A table cell; a statistic over no successes is a dash, not nan."""
    if not math.isfinite(v):
        return f"{'-':>{width}}{' ' * len(unit)}"
    return f"{v:>{width}.{digits}f}{unit}"


class Writer:
    """``--out``: opened (so checked writable) before any trial runs, filled as trials
    finish (a CSV row each; the JSON file rewritten whole, at most once a second), and
    finished in plan order with the summary. JSON is strict: a value that is not finite
    (a mean over no successes) is null."""

    def __init__(self, out: Path):
        self.out = Path(out)
        if self.out.suffix not in (".csv", ".json"):
            raise ValueError(f"{out}: --out must end in .csv or .json")
        self._results: list[dict] = []
        self._written = 0.0
        try:
            if self.out.suffix == ".csv":
                self._file = open(self.out, "w", newline="")
            else:  # written whole through a rename: never seen empty, not even now
                self._dump([], [])
        except OSError as e:
            raise ValueError(f"{out}: cannot write: {e.strerror or e}") from None
        if self.out.suffix == ".csv":
            self._csv = csv.DictWriter(self._file, fieldnames=FIELDS, extrasaction="ignore")
            self._csv.writeheader()
            self._file.flush()

    def add(self, result: dict) -> None:
        self._results.append(result)
        if self.out.suffix == ".csv":
            self._csv.writerow(_csv_row(result))
            self._file.flush()
        elif time.monotonic() - self._written > 1.0:
            self._dump([], self._results)

    def finish(self, results: list[dict], rows: list[dict]) -> None:
        if self.out.suffix == ".csv":
            self._file.seek(0)
            self._file.truncate()
            self._csv.writeheader()
            self._csv.writerows(_csv_row(r) for r in results)
            self._file.close()
        else:
            self._dump(rows, results)

    def _dump(self, rows: list[dict], results: list[dict]) -> None:
        text = json.dumps({"summary": strict(rows), "trials": strict(results)}, indent=1,
                          allow_nan=False)
        write_whole(self.out, text)   # a reader never sees half a file
        self._written = time.monotonic()


def strict(value):
    """A JSON-ready copy in which non-finite numbers are None (JSON has no NaN)."""
    if isinstance(value, dict):
        return {k: strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _csv_row(r: dict) -> dict:
    return {k: "" if isinstance(v, float) and not math.isfinite(v) else v for k, v in r.items()}


def write(results: list[dict], rows: list[dict], out: Path) -> None:
    """All of a finished sweep at once (see Writer)."""
    Writer(out).finish(results, rows)
