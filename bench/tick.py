"""Where a tick's time goes, for the default task (printed table; run by hand).

    python bench/tick.py [TASK] [--seeds 1 2 3] [--controller nac]

Phases: physics (robot.read + robot.write: MuJoCo step1/step2 and the F/T conversion),
kinematics (pinocchio pose and Jacobian), signals (the flat signal set), safety,
automaton (detectors, events, skill, behaviour), controller (the control law, incl. the
NAC model's own kinematics and dynamics). "glue" is the rest of the loop.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from chamfer.automata import load_task
from chamfer.run import PHASES, Run


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("task", nargs="?", default=str(Path(__file__).parent.parent / "tasks" / "peg_in_hole.yaml"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--controller")
    args = ap.parse_args()
    task = load_task(args.task)

    splits, sim, wall, ticks = [], 0.0, 0.0, 0
    for seed in args.seeds:
        run = Run(task, seed=seed, controller=args.controller, profile=True)
        r = run.execute()
        splits.extend(run.profile)
        sim += r.sim_time
        wall += r.wall_time
        ticks += r.ticks
        print(f"seed {seed}: {r.outcome} in {r.sim_time:.2f} s simulated, "
              f"{r.real_time_factor:.1f}x real time", file=sys.stderr)

    us = np.array(splits, dtype=float) / 1e3
    loop_us = wall / ticks * 1e6
    print(f"\n{Path(args.task).name}, controller {run.controller_name}, seeds {args.seeds}, {ticks} ticks\n")
    print(f"{'phase':<22}{'median µs':>10}{'mean µs':>10}{'p99 µs':>10}")
    for i, name in enumerate(PHASES):
        col = us[:, i]
        print(f"{name:<22}{np.median(col):>10.1f}{col.mean():>10.1f}{np.percentile(col, 99):>10.1f}")
    ca = us[:, PHASES.index("controller")] + us[:, PHASES.index("automaton")]
    print(f"{'controller+automaton':<22}{np.median(ca):>10.1f}{ca.mean():>10.1f}{np.percentile(ca, 99):>10.1f}")
    glue = loop_us - us.sum(axis=1).mean()
    print(f"{'glue (rest of loop)':<22}{'':>10}{glue:>10.1f}")
    print(f"{'whole tick':<22}{'':>10}{loop_us:>10.1f}")
    print(f"\nreal-time factor {sim / wall:.1f}x  ({sim:.2f} s simulated in {wall:.2f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
