"""Event logs and per-tick digests of every scenario of every task file, written or compared.

    python bench/event_trace.py record OUT [--source CHECKOUT] [--tasks a.yaml ...] [--jobs 2]
                                  [--robot NAME] [--scenario NAME ...]
    python bench/event_trace.py compare A B [--json]
    python bench/event_trace.py paths DIR --robot NAME

``record`` runs each seed of each scenario of ``tasks/*.yaml`` (or ``--tasks``) and writes
``OUT/<task>/<scenario>-seed<N>.jsonl``: the run's event log, then one ``digest`` line (a
hash of every tick's signal set and attractor, so the motion, not only the events, is
compared) and one ``result`` line (outcome, ticks, simulated time, peak force, final
pose). ``--robot`` runs them on another robot than the task's, ``--scenario`` only the
scenarios named. ``--source`` runs another checkout of the repository (e.g. a ``git worktree`` of
the commit a branch is rebased on) instead of the installed one: its folders are laid out
as the ``chamfer`` package (pyproject's package-dir) in a temporary directory.

``compare`` prints which traces differ, and for each the first differing line. Records a
later version adds on purpose (the log's ``end`` record, say) are listed with
``--ignore KIND`` so the rest can still be compared byte for byte.

A refactor that claims to change nothing shows ``identical`` for every file.

``paths`` prints, for each scenario recorded in DIR, every seed's whole path (the result
line's ``visited``) as a task file's ``paths: {NAME: {seed: [...]}}`` expectation.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import struct
import subprocess
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def lay_out(src: Path, dest: Path) -> None:
    """The checkout ``src`` as the installed ``chamfer`` package under ``dest``: each
    folder of pyproject.toml's package-dir linked where its package lives."""
    import tomllib

    dirs = tomllib.loads((src / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"]
    pkg = dest / "chamfer"
    pkg.mkdir()
    for f in (src / dirs.get("chamfer", "chamfer")).iterdir():
        (pkg / f.name).symlink_to(f)
    for name, folder in sorted(dirs.items(), key=lambda kv: kv[0].count(".")):
        parts = name.split(".")[1:]
        if not parts:
            continue
        target = dest.joinpath("chamfer", *parts)
        if target.exists() or any(p.is_symlink() for p in target.parents):
            continue  # inside a folder already linked (hardware/servo_link)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.symlink_to(src / folder)


class _Digest:
    """A telemetry sink hashing every tick's signals and attractor (sink API of any
    version: only ``tick``'s first three arguments are read)."""

    def __init__(self):
        self.h = hashlib.sha256()
        self.ticks = 0
        self._keys = None

    def __getattr__(self, name):  # every other hook of any telemetry version: ignored
        if name.startswith("_"):
            raise AttributeError(name)
        return lambda *a, **k: None

    def tick(self, t, signals, behaviour, *rest):
        if self._keys is None:
            self._keys = sorted(k for k, v in signals.items() if isinstance(v, float))
            self.h.update(" ".join(self._keys).encode())
        vals = [signals[k] for k in self._keys] + [float(v) for v in behaviour.attractor]
        self.h.update(struct.pack(f"{len(vals)}d", *vals))
        self.ticks += 1


def _plain(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def _one(job) -> str:
    path, scenario_name, seed, out, robot = job
    from chamfer.automata import load_task
    from chamfer.run import Run
    from chamfer.telemetry import EventLogSink, Fanout

    task = load_task(path)
    sc = next(s for s in task.scenarios if s.name == scenario_name)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    digest = _Digest()
    r = Run(task, seed=seed, inject=sc.inject, scene_params=sc.params, robot=robot,
            telemetry=Fanout(EventLogSink(out), digest)).execute()
    result = {"kind": "result", "outcome": r.outcome, "ticks": r.ticks, "sim_time": r.sim_time,
              "peak_force": r.peak_force, "final_pose": r.final_pose, "visited": r.visited}
    with open(out, "a", encoding="utf-8") as f:
        f.write(json.dumps({"kind": "digest", "ticks": digest.ticks, "sha256": digest.h.hexdigest()}) + "\n")
        f.write(json.dumps(_plain(result)) + "\n")
    return f"{out.parent.name}/{out.name}: {r.outcome} in {r.sim_time:.3f} s"


def _jobs(tasks, out: Path, robot: str | None = None, scenarios=None):
    from chamfer.automata import load_task

    for path in tasks:
        task = load_task(path)
        for sc in task.scenarios:
            if scenarios and sc.name not in scenarios:
                continue
            for seed in sc.seeds:
                name = "".join(c if c.isalnum() else "_" for c in sc.name)
                yield (str(path), sc.name, seed, str(out / Path(path).stem / f"{name}-seed{seed}.jsonl"),
                       robot)


def record(args) -> int:
    out = Path(args.out).resolve()
    if args.source:  # re-run this script against another checkout, laid out as the package
        src = Path(args.source).resolve()
        tmp = Path(tempfile.mkdtemp(prefix="chamfer-trace-"))
        lay_out(src, tmp)
        env = dict(os.environ, PYTHONPATH=str(tmp))
        tasks = args.tasks or sorted(str(p.relative_to(src)) for p in (src / "tasks").glob("*.yaml"))
        cmd = [sys.executable, __file__, "record", str(out), "--jobs", str(args.jobs), "--tasks", *tasks]
        cmd += ["--robot", args.robot] if args.robot else []
        cmd += ["--scenario", *args.scenario] if args.scenario else []
        return subprocess.call(cmd, env=env, cwd=src)
    import chamfer

    print(f"chamfer from {Path(chamfer.__file__).parent}", file=sys.stderr)
    # task files by their path from the checkout's root: the logs name them so, and the
    # logs of two checkouts compare
    os.chdir(ROOT if not args.tasks else os.getcwd())
    tasks = args.tasks or sorted(str(p.relative_to(ROOT)) for p in (ROOT / "tasks").glob("*.yaml"))
    jobs = list(_jobs(tasks, out, args.robot, args.scenario))
    with ProcessPoolExecutor(args.jobs) as pool:
        for line in pool.map(_one, jobs):
            print(line, file=sys.stderr)
    return 0


def compare(args) -> int:
    a, b = Path(args.a), Path(args.b)
    names = sorted({p.relative_to(a) for p in a.rglob("*.jsonl")} | {p.relative_to(b) for p in b.rglob("*.jsonl")})
    ignore = set(args.ignore)
    report, same = [], 0
    for n in names:
        pa, pb = a / n, b / n
        if not pa.exists() or not pb.exists():
            report.append({"file": str(n), "status": f"only in {b if not pa.exists() else a}"})
            continue
        la = [x for x in pa.read_text().splitlines() if json.loads(x).get("kind") not in ignore]
        lb = [x for x in pb.read_text().splitlines() if json.loads(x).get("kind") not in ignore]
        if la == lb:
            same += 1
            report.append({"file": str(n), "status": "identical"})
            continue
        k = next((i for i, (x, y) in enumerate(zip(la, lb)) if x != y), min(len(la), len(lb)))
        report.append({"file": str(n), "status": "differs", "line": k + 1,
                       "a": la[k] if k < len(la) else None, "b": lb[k] if k < len(lb) else None})
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        for r in report:
            print(f"{r['status']:<10} {r['file']}" + (f"  (line {r['line']})" if "line" in r else ""))
            if r["status"] == "differs":
                print(f"   a: {r['a']}\n   b: {r['b']}")
        print(f"\n{same}/{len(names)} identical" + (f" (ignoring {', '.join(sorted(ignore))})" if ignore else ""))
    return 0 if same == len(names) else 1


def paths(args) -> int:
    """Each traced scenario's seeds and the whole path each took, as a task file's
    ``paths`` expectation for ``--robot`` (docs/testing.md#expectations-that-bite)."""
    root = Path(args.dir)
    for task in sorted(p for p in root.iterdir() if p.is_dir()):
        by_scenario: dict[str, dict[int, list[str]]] = {}
        for f in task.glob("*-seed*.jsonl"):
            scenario, _, seed = f.stem.rpartition("-seed")
            result = json.loads(f.read_text().splitlines()[-1])
            by_scenario.setdefault(scenario, {})[int(seed)] = result["visited"]
        for scenario, seeds in sorted(by_scenario.items()):
            print(f"# {task.name}: {scenario.replace('_', ' ')}")
            rows = [f"  {seed}: [{', '.join(seeds[seed])}]" for seed in sorted(seeds)]
            print(f"paths: {{{args.robot}: {{\n" + ",\n".join(rows) + "}}")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("record")
    p.add_argument("out")
    p.add_argument("--source", help="a checkout of the repository to run instead of the installed one")
    p.add_argument("--tasks", nargs="+")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--robot", help="run every scenario on this robot instead of the task's")
    p.add_argument("--scenario", nargs="+", metavar="NAME", help="only these scenarios")
    p.set_defaults(func=record)
    p = sub.add_parser("compare")
    p.add_argument("a")
    p.add_argument("b")
    p.add_argument("--ignore", action="append", default=[], metavar="KIND",
                   help="leave out records of this kind (e.g. end), repeatable")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=compare)
    p = sub.add_parser("paths", help="print each scenario's seeds' whole paths as a `paths` expectation")
    p.add_argument("dir")
    p.add_argument("--robot", required=True, help="the robot the traces ran on (the mapping's key)")
    p.set_defaults(func=paths)
    args = ap.parse_args()
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
