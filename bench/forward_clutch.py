"""Forward clutch: real-time factor, and what a MuJoCo step costs as the hub goes deeper.

    python bench/forward_clutch.py [--seeds 1,2,3] [--controller nac]

Table 1: each seed's run (simulated and wall time, real-time factor, mean µs per tick of
the physics phase and of the rest). Table 2: snapshots of the simulation taken when the
hub's pilot enters ring k (k - 1 rings already on the hub), each stepped 300 times on
its own (the last command held): µs per mj_step, contacts, and the split into collision
(broad + narrow phase) and constraint solving. Timings on a shared machine are noisy.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import mujoco

from chamfer.automata import load_task
from chamfer.run import Run
from chamfer.telemetry import Telemetry

TASK = Path(__file__).resolve().parent.parent / "tasks" / "forward_clutch.yaml"
T = mujoco.mjtTimer


class Snapshots(Telemetry):
    """Copies of the simulation at every 'centred' event (the pilot in ring k's bore)."""

    def __init__(self):
        self.taken: list[tuple[int, mujoco.MjData]] = []

    def open(self, info, sim=None):
        self.sim = sim

    def event(self, ev):
        if ev.name == "centred":
            m, d = self.sim.mj_model, self.sim.mj_data
            snap = mujoco.MjData(m)
            mujoco.mj_copyData(snap, m, d)
            self.taken.append((len(self.taken) + 1, snap))


def step_cost(m: mujoco.MjModel, d: mujoco.MjData, n: int = 300) -> dict:
    for i in range(len(d.timer)):
        d.timer[i].duration, d.timer[i].number = 0.0, 0
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(m, d)
    wall = (time.perf_counter() - t0) / n * 1e6

    def us(tm):
        return d.timer[tm].duration / max(d.timer[tm].number, 1) * 1e6

    return {"step": wall, "ncon": d.ncon, "collision": us(T.mjTIMER_POS_COLLISION),
            "narrow": us(T.mjTIMER_COL_NARROW), "solver": us(T.mjTIMER_CONSTRAINT)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--controller", default="nac")
    args = ap.parse_args()
    task = load_task(TASK)
    rows, stages = [], {}
    for seed in (int(s) for s in args.seeds.split(",")):
        snaps = Snapshots()
        run = Run(task, seed=seed, controller=args.controller, telemetry=snaps)
        r = run.execute()
        other = sum(v for k, v in r.timing_us.items() if k != "physics")
        rows.append((seed, r.outcome, r.sim_time, r.wall_time, r.real_time_factor,
                     r.timing_us["physics"], other))
        m = run.scene.mj_model
        for k, snap in snaps.taken:
            stages.setdefault(k, []).append(step_cost(m, snap))

    print(f"{'seed':>5} {'outcome':>8} {'sim s':>7} {'wall s':>7} {'RTF':>6} {'physics µs':>11} {'rest µs':>8}")
    for seed, outcome, sim, wall, rtf, phys, other in rows:
        print(f"{seed:>5} {outcome:>8} {sim:7.2f} {wall:7.2f} {rtf:6.1f} {phys:11.1f} {other:8.1f}")
    total_sim, total_wall = sum(r[2] for r in rows), sum(r[3] for r in rows)
    print(f"overall real-time factor {total_sim / total_wall:.1f}x "
          f"({total_sim:.1f} s simulated in {total_wall:.1f} s)\n")

    print(f"{'pilot in ring':>13} {'mj_step µs':>11} {'contacts':>9} {'collision µs':>13} "
          f"{'narrow µs':>10} {'solver µs':>10}")
    for k in sorted(stages):
        s = stages[k]
        med = {key: statistics.median(x[key] for x in s) for key in s[0]}
        print(f"{k:>13} {med['step']:11.1f} {med['ncon']:9.0f} {med['collision']:13.1f} "
              f"{med['narrow']:10.1f} {med['solver']:10.1f}")


if __name__ == "__main__":
    main()
