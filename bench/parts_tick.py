"""Physics per tick of a decomposed mesh fixture against the primitive-box plate (run by hand).

    python bench/parts_tick.py [--seeds 1 2 3] [--sectors N] [--json]

Runs examples/round_peg_bushing.yaml (a peg and a bushing from STL files, the bushing as
convex wedges: as few as keep its clearance, 27; "sectors" in the output) and
tasks/peg_in_hole.yaml (a primitive cylinder and a plate of boxes) in this one process,
alternating seed by seed so both see the same machine, and times MuJoCo's own
mj_step1 + mj_step2 per tick (bench/tick.py's StepClock). The figure
is the ratio of the medians, bushing over plate (goal: at most 1.5); the 90th
percentile is reported too (the ticks in contact, where collision costs most).
``--sectors N`` cuts the bushing into N wedges instead (docs/parts.md).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tick import StepClock  # noqa: E402  (bench/ is a folder of scripts)

from chamfer.automata import load_task  # noqa: E402
from chamfer.run import Run  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
TASKS = {"bushing (convex meshes)": ROOT / "examples" / "round_peg_bushing.yaml",
         "plate (primitive boxes)": ROOT / "tasks" / "peg_in_hole.yaml"}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--sectors", type=int, help="wedges of the bushing (default: the task file's)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    over = {"scene.fixture.sectors": str(args.sectors)} if args.sectors else None
    tasks = {name: load_task(path, over if "bushing" in name else None) for name, path in TASKS.items()}
    steps = {name: [] for name in tasks}
    runs = {name: [] for name in tasks}
    geoms = {}
    clock = StepClock()
    pieces = None
    with clock:
        for seed in args.seeds:
            for name, task in tasks.items():
                run = Run(task, seed=seed)
                m = run.scene.mj_model
                geoms[name] = int(m.ngeom)
                pieces = run.scene.truth.get("pieces", {}).get("fixture", pieces)
                clock.cut()
                r = run.execute()
                _, s = clock.cut()
                steps[name].append(s / 1e3)
                runs[name].append({"seed": seed, "outcome": r.outcome, "ticks": r.ticks})
                if not args.json:
                    print(f"{name}, seed {seed}: {r.outcome}, {r.ticks} ticks, "
                          f"step median {np.median(s) / 1e3:.1f} µs", file=sys.stderr)
    out = {"seeds": args.seeds, "sectors": pieces, "tasks": {}}
    for name in tasks:
        us = np.concatenate(steps[name])
        out["tasks"][name] = {"file": str(TASKS[name].relative_to(ROOT)), "geoms": geoms[name],
                              "ticks": int(len(us)), "step_us_median": float(np.median(us)),
                              "step_us_p90": float(np.percentile(us, 90)), "runs": runs[name]}
    a, b = (out["tasks"][n] for n in tasks)
    out["ratio_median"] = a["step_us_median"] / b["step_us_median"]
    out["ratio_p90"] = a["step_us_p90"] / b["step_us_p90"]
    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print(f"\n{'fixture':<30}{'geoms':>7}{'ticks':>8}{'step µs median':>16}{'p90':>8}")
    for name, t in out["tasks"].items():
        print(f"{name:<30}{t['geoms']:>7}{t['ticks']:>8}{t['step_us_median']:>16.1f}{t['step_us_p90']:>8.1f}")
    print(f"\nbushing / plate, MuJoCo step per tick: median {out['ratio_median']:.2f}x, "
          f"p90 {out['ratio_p90']:.2f}x (goal <= 1.5x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
