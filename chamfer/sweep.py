"""Randomised trials of one task under one or more controllers (`chamfer sweep`).

Trial i of a sweep with seed S runs the scene drawn from seed S + i, so a sweep is
deterministic for its seed and two controllers meet the same scenes. Trials run in
worker processes (the simulation is single-threaded); results come back as plain dicts.
"""

from __future__ import annotations

import csv
import json
import math
import multiprocessing as mp
import statistics
import sys
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

FIELDS = ("controller", "trial", "seed", "outcome", "sim_time", "wall_time", "peak_force", "fault",
          "last_event", "last_state")


@dataclass(frozen=True)
class Trial:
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

    task = load_task(trial.path, dict(trial.overrides))
    r = Run(task, seed=trial.seed, controller=trial.controller, robot=trial.robot,
            max_time=trial.max_time).execute()
    return {"controller": r.controller, "trial": trial.index, "seed": trial.seed,
            "outcome": r.outcome, "sim_time": r.sim_time, "wall_time": r.wall_time,
            "peak_force": r.peak_force, "fault": r.fault or "",
            "last_event": r.events[-1]["name"] if r.events else "",
            # the state it failed from (the last before fault, or where it timed out)
            "last_state": (r.visited[-2] if r.outcome == "fault" and len(r.visited) > 1
                           else r.visited[-1] if r.visited else "")}


def plan(path: str, controllers: list[str | None], trials: int, seed: int,
         overrides: dict[str, str] | None = None, max_time: float | None = None,
         robot: str | None = None) -> list[Trial]:
    ov = tuple(sorted((overrides or {}).items()))
    return [Trial(str(path), ov, c, i, seed + i, max_time, robot)
            for c in controllers for i in range(trials)]


def execute(trials: list[Trial], jobs: int = 2, progress=sys.stderr) -> list[dict]:
    """Run every trial; ``jobs`` > 1 uses that many worker processes. Results come back
    in plan order (workers finish in any order)."""
    finished: list[tuple[int, dict]] = []   # (place in the plan, result)
    t0 = time.perf_counter()

    def tick():
        if progress is None:
            return
        n, total = len(finished), len(trials)
        width = 30
        bar = int(width * n / total)
        ok = sum(r["outcome"] == "accept" for _, r in finished)
        eta = (time.perf_counter() - t0) / n * (total - n) if n else 0.0
        progress.write(f"\r[{'#' * bar}{'.' * (width - bar)}] {n}/{total}  accept {ok}  "
                       f"eta {eta:5.0f} s")
        progress.flush()

    tick()
    if jobs <= 1:
        for item in enumerate(trials):
            finished.append(_indexed(item))
            tick()
    else:
        ctx = mp.get_context("spawn")  # MuJoCo and pinocchio are not fork-safe
        with ctx.Pool(jobs) as pool:
            for item in pool.imap_unordered(_indexed, enumerate(trials)):
                finished.append(item)
                tick()
    if progress is not None:
        progress.write("\n")
    return [r for _, r in sorted(finished, key=lambda ir: ir[0])]


def _indexed(item: tuple[int, Trial]) -> tuple[int, dict]:
    """run_trial keeping the trial's place in the plan (results arrive in any order, and
    a law the robot chose is known only from the result)."""
    i, trial = item
    return i, run_trial(trial)


def _failure(r: dict) -> str:
    """A short, countable name for how a trial failed."""
    if r["fault"]:  # the safety supervisor: its reason without the numbers
        return "supervisor: " + r["fault"].split(" above")[0].split(" beyond")[0].split(":")[0]
    if r["outcome"] == "fault":  # the program's own way to fault
        return f"{r['last_event']} in {r['last_state']}"
    return f"{r['outcome']} in {r['last_state']}"


def summarise(results: list[dict]) -> list[dict]:
    """Per controller: successes, time and peak force statistics over the successes,
    the most common way of failing."""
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
        })
    return rows


def format_table(rows: list[dict]) -> str:
    w = max([12, *(len(r["controller"]) + 2 for r in rows)])  # current_impedance is long
    head = f"{'controller':<{w}}{'success':>10}{'time mean':>11}{'σ':>7}{'peak F':>9}{'max F':>8}  most common failure"
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['controller']:<{w}}{r['successes']:>5}/{r['trials']:<4}"
                     f"{r['time_mean']:>9.2f} s{r['time_std']:>7.2f}{r['peak_force_mean']:>7.1f} N"
                     f"{r['peak_force_max']:>6.1f} N  {r['common_failure']}")
    return "\n".join(lines)


def write(results: list[dict], rows: list[dict], out: Path) -> None:
    if out.suffix == ".csv":
        with open(out, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=FIELDS)
            w.writeheader()
            w.writerows(results)
    elif out.suffix == ".json":
        out.write_text(json.dumps({"summary": rows, "trials": results}, indent=1, default=float))
    else:
        raise ValueError(f"{out}: --out must end in .csv or .json")
