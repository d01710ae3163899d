"""What recording to Rerun costs a run (run by hand).

    python bench/recording.py [TASK] [--pairs 4] [--seed 1] [--robot kinova] [--live] [--json]

Each pair is one headless run and one run recorded to an ``.rrd`` file (``chamfer run
TASK --save FILE``: the event log plus the Rerun sink), the two in alternating order so
that a change of load hits both. The figure is **simulated seconds per CPU second** of
the whole process (``time.process_time``: the loop's thread and Rerun's encoder and
writer threads), counted from the run's start (the sinks opened: the recording's file, layout and
scene, before the loop) to the sink's close (the last batch sent, the file flushed);
``set-up`` is the CPU of the opening alone. On a shared machine the wall clock
says little; CPU time does not depend on what else runs. ``ratio`` = recorded / headless
(1.0: recording is free). The median over the pairs is the figure. Beside it, the
real-time factor each run reports (``chamfer run --json``: simulated time over the loop's
wall clock, the recording's set-up before the loop not counted; on a shared machine
noisier than CPU) and its ratio, ``rtf_ratio``. ``--live`` sends
the batches a live viewer gets (``--viewer``, ``--connect``, ``--serve``: 50 samples and a
tenth of a second at least) to the file instead of a file's own (1000 samples): the
viewer's cost but for the network.
"""

from __future__ import annotations

import argparse
import gc
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

from chamfer.automata import load_task
from chamfer.run import Run
from chamfer.telemetry import EventLogSink, Fanout


class SetUpTimed(Fanout):
    """The sinks, with the CPU of their set-up (``open``, before the loop) kept apart."""

    def open(self, info, sim=None):
        cpu = time.process_time()
        super().open(info, sim)
        self.open_cpu_s = time.process_time() - cpu


def one(task, seed: int, robot: str | None, out: Path, record: bool, live: bool = False) -> dict:
    log = out / "run.events.jsonl"
    sinks = [EventLogSink(log)]
    if record:
        from chamfer.rerun_sink import RerunSink

        sinks.append(RerunSink(save=out / "run.rrd", event_log=log, live=live))
    telemetry = SetUpTimed(*sinks)
    run = Run(task, seed=seed, robot=robot, telemetry=telemetry)
    gc.freeze()   # as `chamfer run` does before the loop
    cpu, wall = time.process_time(), time.perf_counter()
    result = run.execute()
    telemetry.close()
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    size = (out / "run.rrd").stat().st_size if record else 0
    return {"outcome": result.outcome, "sim_time": result.sim_time, "cpu_s": cpu, "wall_s": wall,
            "sim_per_cpu_s": result.sim_time / cpu, "set_up_cpu_s": telemetry.open_cpu_s,
            "real_time_factor": result.real_time_factor,
            "rrd_bytes": size}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("task", nargs="?", default="tasks/peg_in_hole.yaml")
    p.add_argument("--pairs", type=int, default=4)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--robot", default=None)
    p.add_argument("--live", action="store_true", help="a live viewer's batches, to the file")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    task = load_task(a.task)
    rows = []
    with tempfile.TemporaryDirectory(prefix="chamfer-rec-") as tmp:
        one(task, a.seed, a.robot, Path(tmp), True, a.live)  # warm: imports, the display meshes
        for i in range(a.pairs):
            order = (False, True) if i % 2 == 0 else (True, False)
            pair = {rec: one(task, a.seed, a.robot, Path(tmp), rec, a.live) for rec in order}
            rows.append({"headless": pair[False], "recorded": pair[True],
                         "ratio": pair[True]["sim_per_cpu_s"] / pair[False]["sim_per_cpu_s"],
                         "rtf_ratio": pair[True]["real_time_factor"] / pair[False]["real_time_factor"]})
    ratios = [r["ratio"] for r in rows]
    summary = {"task": a.task, "seed": a.seed, "robot": a.robot or task.robot, "live": a.live, "pairs": rows,
               "ratio_median": statistics.median(ratios), "ratio_min": min(ratios),
               "ratio_max": max(ratios), "rtf_ratio_median": statistics.median(r["rtf_ratio"] for r in rows)}
    if a.json:
        print(json.dumps(summary))
        return 0
    print(f"{a.task} seed {a.seed} robot {summary['robot']}{' (live batches)' if a.live else ''}: "
          f"simulated s per CPU s (process, run start to sink close)")
    print(f"{'pair':>4} {'headless':>9} {'recorded':>9} {'ratio':>6} {'cpu +s':>7} {'set-up':>7} {'rrd MB':>7} "
          f"{'RTF h':>7} {'RTF r':>7} {'ratio':>6}")
    for i, r in enumerate(rows):
        h, s = r["headless"], r["recorded"]
        print(f"{i + 1:>4} {h['sim_per_cpu_s']:9.2f} {s['sim_per_cpu_s']:9.2f} {r['ratio']:6.3f} "
              f"{s['cpu_s'] - h['cpu_s']:7.3f} {s['set_up_cpu_s']:7.3f} {s['rrd_bytes'] / 1e6:7.2f} "
              f"{h['real_time_factor']:7.2f} {s['real_time_factor']:7.2f} {r['rtf_ratio']:6.3f}")
    print(f"ratio median {summary['ratio_median']:.3f} (min {summary['ratio_min']:.3f}, "
          f"max {summary['ratio_max']:.3f}), real-time factor's {summary['rtf_ratio_median']:.3f}; "
          f"outcome {rows[0]['headless']['outcome']}, {rows[0]['headless']['sim_time']:.3f} s simulated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
