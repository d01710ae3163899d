"""One sweep on a local Ray cluster and on worker processes: the same trials, the pools'
wall time (printed table, or ``--json``; run by hand at a quiet moment: other sessions'
load shows in every wall time).

    python bench/pool.py [--task tasks/peg_in_hole.yaml] [--trials 1000] [--seed 1] [--cpus 2]
                         [--keep DIR] [--json]

Starts a Ray head on 127.0.0.1 with ``--cpus`` CPUs and its own auth token
(``chamfer.pool.ray_head``), runs ``chamfer sweep TASK --trials N --seed S --ray HEAD``
on it, stops it, then runs the same sweep with ``--jobs CPUS``, each as its own
``chamfer`` process with ``--out`` JSON. The two result files must be equal trial by
trial in every field but ``wall_time`` (exit 1 and the first difference if not).

Columns: wall (the ``chamfer sweep`` process, start to exit: Ray's connection and the
workers' start-up included), trials' wall (each trial's own wall time, summed), busy
(trials' wall over CPUS × wall: how much of the time the workers ran trials) and
trials/s. The 1-minute load average is taken before each run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from chamfer.pool import ray_head

ROOT = Path(__file__).resolve().parent.parent


def sweep(task: str, trials: int, seed: int, out: Path, pool: list[str], env: dict | None) -> dict:
    """``chamfer sweep`` in its own process; its trials and the process's wall time."""
    load = os.getloadavg()[0]
    t0 = time.monotonic()
    done = subprocess.run([sys.executable, "-m", "chamfer.cli", "sweep", task, "--trials", str(trials),
                           "--seed", str(seed), *pool, "--out", str(out)],
                          env=env, capture_output=True, text=True)
    wall = time.monotonic() - t0
    if done.returncode != 0:
        sys.exit(f"bench/pool.py: chamfer sweep {' '.join(pool)} exited {done.returncode}: "
                 f"{done.stderr.strip()[-400:]}")
    return {"wall": wall, "load": load, "trials": json.loads(out.read_text())["trials"]}


def figures(name: str, run: dict, cpus: int) -> dict:
    trials = run["trials"]
    busy = sum(r["wall_time"] or 0.0 for r in trials)
    return {"pool": name, "trials": len(trials),
            "successes": sum(r["outcome"] == "accept" for r in trials),
            "wall_s": run["wall"], "trials_wall_s": busy, "busy": busy / (cpus * run["wall"]),
            "trials_per_s": len(trials) / run["wall"], "load_before": run["load"]}


def difference(a: list[dict], b: list[dict]) -> str:
    """The first trial whose fields (but wall_time) differ, or '' if none."""
    if len(a) != len(b):
        return f"{len(a)} trials against {len(b)}"
    for x, y in zip(a, b):
        x = {k: v for k, v in x.items() if k != "wall_time"}
        y = {k: v for k, v in y.items() if k != "wall_time"}
        if x != y:
            keys = [k for k in x.keys() | y.keys() if x.get(k) != y.get(k)]
            return f"trial {x.get('trial')} (seed {x.get('seed')}): " + \
                ", ".join(f"{k} {x.get(k)!r} / {y.get(k)!r}" for k in sorted(keys))
    return ""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default=str(ROOT / "tasks" / "peg_in_hole.yaml"))
    ap.add_argument("--trials", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--cpus", type=int, default=2, help="the Ray head's CPUs and --jobs")
    ap.add_argument("--keep", metavar="DIR", help="keep the two result files here (ray.json, jobs.json)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    task = str(Path(args.task).resolve())
    with tempfile.TemporaryDirectory() as tmp:
        where = Path(args.keep or tmp)
        where.mkdir(parents=True, exist_ok=True)
        with ray_head(args.cpus) as head:
            ray = sweep(task, args.trials, args.seed, where / "ray.json", ["--ray", head.address], head.env)
        jobs = sweep(task, args.trials, args.seed, where / "jobs.json", ["--jobs", str(args.cpus)], None)
    diff = difference(ray["trials"], jobs["trials"])
    rows = [figures(f"Ray, {args.cpus} CPUs", ray, args.cpus), figures(f"--jobs {args.cpus}", jobs, args.cpus)]
    if args.json:
        print(json.dumps({"task": Path(task).name, "trials": args.trials, "seed": args.seed,
                          "cpus": args.cpus, "equal": not diff, "difference": diff, "pools": rows}))
    else:
        print(f"{Path(task).name}: {args.trials} trials from seed {args.seed}, {args.cpus} CPUs\n")
        head = f"{'pool':<14}{'success':>10}{'wall':>10}{'trials wall':>13}{'busy':>7}{'trials/s':>10}{'load':>7}"
        print(head + "\n" + "-" * len(head))
        for r in rows:
            print(f"{r['pool']:<14}{r['successes']:>5}/{r['trials']:<4}{r['wall_s']:>8.1f} s"
                  f"{r['trials_wall_s']:>11.1f} s{r['busy']:>7.2f}{r['trials_per_s']:>10.3f}{r['load_before']:>7.1f}")
        print("\nthe two result files: " + (f"DIFFER at {diff}" if diff else
                                             "equal trial by trial in every field but wall_time"))
    return 1 if diff else 0


if __name__ == "__main__":
    sys.exit(main())
