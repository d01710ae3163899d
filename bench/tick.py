"""Where a tick's time goes, against MuJoCo's own step in the same run (run by hand).

    python bench/tick.py [TASK] [--seeds 1 2 3] [--robot kinova] [--controller nac]
                         [--save run.rrd [--view-rate HZ]] [--json]

The figure that travels between machines is the **ratio**: the whole tick over the time
spent inside MuJoCo's own ``mj_step1``/``mj_step2`` calls, both measured in this run. The
machines differ by 2x and are shared; a ratio within one run does not.

How it is measured: ``mujoco.mj_step1``/``mj_step2`` are wrapped, for this process only,
by timers (about 0.1 µs each, included in the tick, not in the step). The whole tick is
the interval between consecutive ``mj_step2`` calls, so it holds everything the loop
does, telemetry included. Phases (from the run's own profile): physics (robot.read +
robot.write: MuJoCo, the adapter, actuators, the F/T conversion), kinematics, signals,
safety, automaton (detectors, events, skill, behaviour), controller. With ``--save`` each
seed is recorded to Rerun (``run-seed<N>.rrd``), so the tick shows what recording costs.
On a loaded machine the wall clock says little: ``cpu_real_time_factor`` is simulated
time per CPU second of the whole process (Rerun's encoder and writer threads included),
``loop_cpu_real_time_factor`` per CPU second of the loop's thread.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from chamfer.automata import load_task
from chamfer.run import PHASES, Run


class StepClock:
    """Times MuJoCo's step calls made through the ``mujoco`` module, in this process."""

    def __init__(self):
        self.step_ns: list[int] = []    # mj_step2 + the following mj_step1, per tick
        self.tick_start: list[int] = []  # when each mj_step2 began
        self._step1, self._step2 = mujoco.mj_step1, mujoco.mj_step2
        self._pending = 0

    def __enter__(self):
        clock, step1, step2 = time.perf_counter_ns, self._step1, self._step2

        def timed_step2(m, d):
            t0 = clock()
            step2(m, d)
            self._pending = clock() - t0
            self.tick_start.append(t0)

        def timed_step1(m, d):
            t0 = clock()
            step1(m, d)
            self.step_ns.append(self._pending + clock() - t0)
            self._pending = 0

        mujoco.mj_step1, mujoco.mj_step2 = timed_step1, timed_step2
        return self

    def __exit__(self, *exc):
        mujoco.mj_step1, mujoco.mj_step2 = self._step1, self._step2

    def cut(self) -> tuple[np.ndarray, np.ndarray]:
        """(tick ns, step ns) of the ticks since the last cut; ticks are the intervals
        between consecutive step2 starts (the first step of a run has none)."""
        ticks = np.diff(np.array(self.tick_start, dtype=float))
        steps = np.array(self.step_ns[1:], dtype=float)
        n = min(len(ticks), len(steps))
        self.step_ns, self.tick_start = [], []
        return ticks[:n], steps[:n]


def stats(us: np.ndarray) -> dict:
    return {"median": float(np.median(us)), "mean": float(us.mean()), "p99": float(np.percentile(us, 99))}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("task", nargs="?", default=str(Path(__file__).parent.parent / "tasks" / "peg_in_hole.yaml"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--controller")
    ap.add_argument("--robot")
    ap.add_argument("--save", metavar="PATH", help="record each seed to PATH-seed<N>.rrd (Rerun)")
    ap.add_argument("--view-rate", type=float, default=100.0, metavar="HZ")
    ap.add_argument("--json", action="store_true", help="one JSON object instead of the table")
    args = ap.parse_args()
    task = load_task(args.task)

    splits, ticks_ns, steps_ns, sim, wall, outcomes = [], [], [], 0.0, 0.0, []
    cpu = thread_cpu = 0.0  # s: the whole process (Rerun's own threads too), the loop's thread
    clock = StepClock()
    with clock:
        for seed in args.seeds:
            telemetry = None
            if args.save:
                from chamfer.rerun_sink import RerunSink

                p = Path(args.save)
                telemetry = RerunSink(save=p.with_name(f"{p.stem}-seed{seed}{p.suffix or '.rrd'}"),
                                      rate=args.view_rate)
            run = Run(task, seed=seed, controller=args.controller, robot=args.robot,
                      profile=True, telemetry=telemetry)
            clock.cut()  # the scene's own set-up steps are not ticks
            cpu0, thread0 = time.process_time(), time.thread_time()
            r = run.execute()
            cpu += time.process_time() - cpu0
            thread_cpu += time.thread_time() - thread0
            t, s = clock.cut()
            ticks_ns.append(t)
            steps_ns.append(s)
            splits.extend(run.profile)
            sim += r.sim_time
            wall += r.wall_time
            outcomes.append({"seed": seed, "outcome": r.outcome, "sim_time": r.sim_time,
                             "real_time_factor": r.real_time_factor})
            if not args.json:
                print(f"seed {seed}: {r.outcome} in {r.sim_time:.2f} s simulated, "
                      f"{r.real_time_factor:.1f}x real time", file=sys.stderr)

    tick_us = np.concatenate(ticks_ns) / 1e3
    step_us = np.concatenate(steps_ns) / 1e3
    phase_us = np.array(splits, dtype=float) / 1e3
    phases = {name: stats(phase_us[:, i]) for i, name in enumerate(PHASES)}
    tick, step = stats(tick_us), stats(step_us)
    report = {
        "task": Path(args.task).name, "robot": args.robot or task.robot,
        "controller": run.controller_name, "seeds": args.seeds, "ticks": int(len(tick_us)),
        "recording": bool(args.save), "real_time_factor": sim / wall,
        # simulated time per CPU second: what the factor would be on an idle machine (the
        # process's CPU counts Rerun's encoder and writer threads; the thread's, the loop)
        "cpu_real_time_factor": sim / cpu, "loop_cpu_real_time_factor": sim / thread_cpu,
        "tick_us_median": tick["median"], "tick_us_mean": tick["mean"], "tick_us_p99": tick["p99"],
        "mujoco_step_us_median": step["median"], "mujoco_step_us_mean": step["mean"],
        "ratio": tick["median"] / step["median"],
        "phase_us_median": {k: v["median"] for k, v in phases.items()},
        "runs": outcomes,
    }
    if args.json:
        print(json.dumps(report, indent=1))
        return 0
    rec = f", recording to Rerun at {args.view_rate:g} Hz" if args.save else ""
    print(f"\n{report['task']} on {report['robot']}, controller {report['controller']}, "
          f"seeds {args.seeds}, {report['ticks']} ticks{rec}\n")
    print(f"{'phase':<22}{'median µs':>10}{'mean µs':>10}{'p99 µs':>10}")
    for name, s in phases.items():
        print(f"{name:<22}{s['median']:>10.1f}{s['mean']:>10.1f}{s['p99']:>10.1f}")
        if name == "physics":  # MuJoCo's own step is part of the physics phase
            print(f"{'  of it MuJoCo step':<22}{step['median']:>10.1f}{step['mean']:>10.1f}{step['p99']:>10.1f}")
    print(f"{'whole tick':<22}{tick['median']:>10.1f}{tick['mean']:>10.1f}{tick['p99']:>10.1f}")
    print(f"\nratio (tick / MuJoCo step, medians) {report['ratio']:.2f}")
    print(f"real-time factor {report['real_time_factor']:.1f}x  ({sim:.2f} s simulated in {wall:.2f} s)")
    print(f"per CPU second {report['cpu_real_time_factor']:.1f}x (the process), "
          f"{report['loop_cpu_real_time_factor']:.1f}x (the loop's thread)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
