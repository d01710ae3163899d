"""Whole runs' simulated seconds per CPU second, task by task (run by hand).

    python bench/cpu_factor.py [TASK ...] [--seeds 1] [--robot NAME] [--json]

Each seed of each task (default: every file in tasks/) is run headless, as ``chamfer run``
runs it, and timed by the CPU time of the loop's thread (``time.thread_time`` around
``Run.execute``: the scene's set-up is not in it), so a loaded shared machine inflates
the figure less than the wall clock would. It uses nothing but ``load_task`` and ``Run``,
so the same script measures an older checkout (its interpreter, or ``PYTHONPATH`` at it)
for a before/after table: run the two one after another, interleaved.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from chamfer.automata import load_task
from chamfer.run import Run

TASKS = Path(__file__).resolve().parent.parent / "tasks"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("tasks", nargs="*", default=sorted(str(p) for p in TASKS.glob("*.yaml")))
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--robot")
    ap.add_argument("--json", action="store_true", help="one JSON object instead of the table")
    args = ap.parse_args()
    rows = []
    for path in args.tasks:
        task = load_task(path)
        for seed in args.seeds:
            run = Run(task, seed=seed, robot=args.robot)
            cpu0 = time.thread_time()
            r = run.execute()
            cpu = time.thread_time() - cpu0
            rows.append({"task": Path(path).stem, "seed": seed, "outcome": r.outcome, "ticks": r.ticks,
                         "sim_time": r.sim_time, "cpu_time": cpu, "cpu_real_time_factor": r.sim_time / cpu,
                         "real_time_factor": r.real_time_factor})
    if args.json:
        print(json.dumps({"robot": args.robot, "runs": rows}, indent=1))
        return 0
    print(f"{'task':<16}{'seed':>5}  {'outcome':<8}{'simulated s':>12}{'CPU s':>8}{'sim s / CPU s':>15}")
    for r in rows:
        print(f"{r['task']:<16}{r['seed']:>5}  {r['outcome']:<8}{r['sim_time']:>12.2f}{r['cpu_time']:>8.2f}"
              f"{r['cpu_real_time_factor']:>15.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
