"""Peg-in-hole scenarios on the AdeptOne, NAC vs implicit force control (004 ch. 4).

    python bench/adeptone_scenarios.py [--seeds 1-10] [--controllers nac,implicit]
                                       [--link udp://127.0.0.1:PORT]

Per run: outcome, simulated time, peak contact force, and the contact-force error in
`search` (mean |fz - setpoint| over the state, fz setpoint from the task, 10 N): how well
each controller holds the commanded force against the plant's friction and actuator
faults. Not a test: it takes a minute.
"""

from __future__ import annotations

import argparse
import statistics
import sys

from chamfer.automata import load_task
from chamfer.run import Run
from chamfer.telemetry import Telemetry


class ForceError(Telemetry):
    def __init__(self, state="search", setpoint=10.0):
        self.state, self.setpoint, self.err = state, setpoint, []

    def tick(self, t, signals, behaviour, state):
        if state.endswith(self.state):
            self.err.append(abs(signals["fz"] - self.setpoint))


def seeds(text):
    a, _, b = text.partition("-")
    return list(range(int(a), int(b or a) + 1))


def main(argv=None):
    p = argparse.ArgumentParser()
    p.add_argument("--task", default="tasks/peg_in_hole.yaml")
    p.add_argument("--seeds", type=seeds, default=seeds("1-10"))
    p.add_argument("--controllers", default="nac,implicit")
    p.add_argument("--link", default=None)
    a = p.parse_args(argv)
    task = load_task(a.task)
    rc = 0
    for c in a.controllers.split(","):
        rows = []
        for s in a.seeds:
            tel = ForceError()
            kw = {"link": a.link} if a.link else {}
            r = Run(task, seed=s, controller=c, telemetry=tel, **kw).execute()
            e = statistics.fmean(tel.err) if tel.err else float("nan")
            rows.append((s, r.outcome, r.sim_time, r.peak_force, e))
            print(f"{c:9s} seed {s:2d}  {r.outcome:8s} t {r.sim_time:6.2f} s  peak {r.peak_force:6.1f} N"
                  f"  |fz-10N| in search {e:5.2f} N", flush=True)
        ok = sum(r[1] == "accept" for r in rows)
        print(f"{c:9s} accept {ok}/{len(rows)}  mean t {statistics.fmean(r[2] for r in rows):.2f} s"
              f"  max peak {max(r[3] for r in rows):.1f} N"
              f"  mean |fz-10N| {statistics.fmean(r[4] for r in rows):.2f} N", flush=True)
        rc |= ok != len(rows)
    return rc


if __name__ == "__main__":
    sys.exit(main())
