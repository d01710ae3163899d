"""One sun-gear run with a decimated trace of what the controller saw (z, rz, fz, tz,
the attractor) and the fixture's hidden mesh angle beside it, for understanding a run:
    python bench/sun_gear_trace.py --seed 2 --controller implicit --every 100
The mesh angle is ground truth from the scene, printed for the reader only."""

import argparse
import math

from chamfer.automata import load_task
from chamfer.run import Run
from chamfer.telemetry import Telemetry


class Trace(Telemetry):
    def __init__(self, every):
        self.every, self.k = every, 0

    def tick(self, t, s, behaviour, state):
        self.k += 1
        if self.k % self.every == 0:
            print(f"{t:7.3f} {state:10s} z {s['z'] * 1e3:7.2f} az {s['az'] * 1e3:7.2f}  "
                  f"rz {math.degrees(s['rz']):7.2f} arz {math.degrees(s['arz']):7.2f}  "
                  f"fz {s['fz']:6.1f} tz {s['tz']:6.2f}  fxy {math.hypot(s['fx'], s['fy']):5.1f}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="tasks/sun_gear.yaml")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--controller", default="nac")
    ap.add_argument("--every", type=int, default=100)
    ap.add_argument("--set", action="append", default=[])
    a = ap.parse_args()
    task = load_task(a.task, dict(kv.split("=", 1) for kv in a.set))
    run = Run(task, seed=a.seed, controller=a.controller, telemetry=Trace(a.every))
    tr = run.scene.truth
    print(f"mesh rz {math.degrees(tr['mesh_rz']):.2f} deg (pitch {math.degrees(tr['pitch']):.1f}), "
          f"radial play {tr['radial'] * 1e3} mm, centre offset {tr['centre_offset'] * 1e3} mm")
    r = run.execute()
    print(r.outcome, f"{r.sim_time:.2f} s", r.visited, r.fault or "", f"RTF {r.real_time_factor:.1f}")


if __name__ == "__main__":
    main()
