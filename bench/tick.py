"""Where a tick's time goes, for the default task (printed table; run by hand).

    python bench/tick.py [TASK] [--seeds 1 2 3] [--controller nac] [--save run.rrd [--view-rate HZ]]

Phases: physics (robot.read + robot.write: MuJoCo step1/step2 and the F/T conversion),
kinematics (pinocchio pose and Jacobian), signals (the flat signal set), safety,
automaton (detectors, events, skill, behaviour), controller (the control law, incl. the
NAC model's own kinematics and dynamics). "glue" is the rest of the loop, telemetry
included: with ``--save`` each seed is recorded to Rerun (``run-seed<N>.rrd``), so the
glue line and the real-time factor show what recording costs.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from chamfer.automata import load_task
from chamfer.run import PHASES, Run
from chamfer.telemetry import Telemetry


class Timed(Telemetry):
    """Times a sink's tick() calls: the cost a viewer adds to the tick it runs in."""

    def __init__(self, sink, out: list):
        self.sink, self.out = sink, out

    def start(self, run):
        self.sink.start(run)

    def tick(self, t, signals, behaviour, state):
        t0 = time.perf_counter_ns()
        self.sink.tick(t, signals, behaviour, state)
        self.out.append(time.perf_counter_ns() - t0)

    def event(self, ev):
        self.sink.event(ev)

    def close(self):
        self.sink.close()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("task", nargs="?", default=str(Path(__file__).parent.parent / "tasks" / "peg_in_hole.yaml"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--controller")
    ap.add_argument("--save", metavar="PATH", help="record each seed to PATH-seed<N>.rrd (Rerun)")
    ap.add_argument("--view-rate", type=float, default=100.0, metavar="HZ")
    args = ap.parse_args()
    task = load_task(args.task)

    splits, sim, wall, ticks, tel_ns = [], 0.0, 0.0, 0, []
    for seed in args.seeds:
        telemetry = None
        if args.save:
            from chamfer.rerun_sink import RerunSink

            p = Path(args.save)
            telemetry = Timed(RerunSink(save=p.with_name(f"{p.stem}-seed{seed}{p.suffix or '.rrd'}"),
                                        rate=args.view_rate), tel_ns)
        run = Run(task, seed=seed, controller=args.controller, profile=True, telemetry=telemetry)
        r = run.execute()
        splits.extend(run.profile)
        sim += r.sim_time
        wall += r.wall_time
        ticks += r.ticks
        print(f"seed {seed}: {r.outcome} in {r.sim_time:.2f} s simulated, "
              f"{r.real_time_factor:.1f}x real time", file=sys.stderr)

    us = np.array(splits, dtype=float) / 1e3
    loop_us = wall / ticks * 1e6
    rec = f", recording to Rerun at {args.view_rate:g} Hz" if args.save else ""
    print(f"\n{Path(args.task).name}, controller {run.controller_name}, seeds {args.seeds}, {ticks} ticks{rec}\n")
    print(f"{'phase':<22}{'median µs':>10}{'mean µs':>10}{'p99 µs':>10}")
    for i, name in enumerate(PHASES):
        col = us[:, i]
        print(f"{name:<22}{np.median(col):>10.1f}{col.mean():>10.1f}{np.percentile(col, 99):>10.1f}")
    ca = us[:, PHASES.index("controller")] + us[:, PHASES.index("automaton")]
    print(f"{'controller+automaton':<22}{np.median(ca):>10.1f}{ca.mean():>10.1f}{np.percentile(ca, 99):>10.1f}")
    if tel_ns:
        tel = np.array(tel_ns, dtype=float) / 1e3
        print(f"{'telemetry (Rerun)':<22}{np.median(tel):>10.1f}{tel.mean():>10.1f}{np.percentile(tel, 99):>10.1f}"
              f"   max {tel.max():.0f} µs")
    glue = loop_us - us.sum(axis=1).mean()
    print(f"{'glue (rest of loop)':<22}{'':>10}{glue:>10.1f}")
    print(f"{'whole tick':<22}{'':>10}{loop_us:>10.1f}")
    print(f"\nreal-time factor {sim / wall:.1f}x  ({sim:.2f} s simulated in {wall:.2f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
