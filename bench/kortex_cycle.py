"""What one 1 kHz cycle of the real-Kinova backend costs in Python, without the network.

    python bench/kortex_cycle.py [--cycles 5000]

Runs ``KortexArm`` against the kortex_api stand-in of the tests (``tests/kortex_standin.py``)
on a simulated clock, so pacing waits cost nothing, and times ``write()`` + ``read()``
per cycle on the wall clock, and the stand-in's own ``Refresh`` alone. The difference is
the backend's share of the 1 ms period; on the arm, the UDP round trip and protobuf
(de)serialisation of the real messages come on top. Timings on this shared machine are
noisy (about +-25 %).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from kortex_standin import FakeClock, StandInArm  # noqa: E402

from chamfer.hardware.kinova_kortex import KortexArm, load_kortex_api  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser()
    p.add_argument("--cycles", type=int, default=5000)
    args = p.parse_args(argv)

    clock = FakeClock()
    clock.__class__ = type("CoarseClock", (FakeClock,), {
        # each reading moves simulated time on by 50 us: the backend's spin-wait before a
        # deadline then takes a few iterations, not the 200 a 1 us clock would cost
        "__call__": lambda self: setattr(self, "t", self.t + 5e-5) or self.t})
    standin = StandInArm(clock=clock)
    for name, mod in standin.modules().items():
        sys.modules[name] = mod
    arm = KortexArm(api=load_kortex_api(), clock=standin.clock, sleep=standin.clock.sleep,
                    stall_thread=False, handle_sigterm=False, log=lambda *a: None)
    arm.start()
    hold = np.array(standin.hold_current)
    cycle, refresh = [], []
    try:
        for k in range(args.cycles):
            c = hold + 0.01 * np.sin(0.01 * k)
            t0 = time.perf_counter()
            fb = arm.read()
            arm.write(c)
            t1 = time.perf_counter()
            cycle.append(t1 - t0)
            assert np.isfinite(fb.q).all()
        # the stand-in alone, on the same frames
        for _ in range(args.cycles):
            t0 = time.perf_counter()
            standin.refresh(arm.command, 0, arm._send_options)
            refresh.append(time.perf_counter() - t0)
    finally:
        arm.stop()

    def row(name, xs):
        us = np.array(xs) * 1e6
        print(f"| {name:<28} | {statistics.median(us):8.1f} | {np.percentile(us, 99):8.1f} "
              f"| {us.max():8.1f} |")

    print(f"{args.cycles} cycles, 6 actuators (wall clock, µs; noisy machine)")
    print("| part                         |   median |      p99 |      max |")
    print("|---|---|---|---|")
    row("read + write (with stand-in)", cycle)
    row("stand-in Refresh alone", refresh)
    own = np.array(cycle) - statistics.median(refresh)
    row("backend's share", own)
    print(f"late cycles {arm.stats.late}, Refresh errors {arm.stats.refresh_errors}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
