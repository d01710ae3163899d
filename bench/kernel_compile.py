"""A first run's compile on an empty numba cache, kernel by kernel (run by hand).

    python bench/kernel_compile.py [TASK] [--robot NAME] [--seed N] [--max-time S] [--json]

Runs the task (default tasks/peg_in_hole.yaml) once, as a new user's first ``chamfer run``
does, with ``NUMBA_CACHE_DIR`` a fresh temporary folder, and reports the CPU time
(``time.process_time``) each kernel's compilation took (``Kernel.jitted``,
chamfer/jit.py), numba's import and first compilation (its own set-up, paid once per
process whatever it compiles, measured on a one-line function before the run), and the
whole process's CPU from start to end. A process that finds the cache warm loads each
kernel in about 10 ms (the first about half a second: numba's own set-up for loading).

What the figures showed when this was written (numba 0.68, the Kinova's kernels): a
kernel's compile CPU grows with the number of statements in its numba IR, about 2 ms
each (typing, lowering and LLVM together), whatever the options: ``error_model="numpy"``,
``boundscheck=False``, ``no_cfunc_wrapper``, C instead of any layout, ``NUMBA_OPT`` 0 to
2 each moved it by less than the machine's noise, and unrolling the three-element loops
made it larger (a loop costs about as much as three copies of a small body). Only less
code compiles faster.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

TASK = Path(__file__).resolve().parent.parent / "tasks" / "peg_in_hole.yaml"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("task", nargs="?", default=str(TASK))
    ap.add_argument("--robot")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--max-time", type=float, default=None, help="simulated seconds (default: the task's)")
    ap.add_argument("--json", action="store_true", help="one JSON object instead of the table")
    args = ap.parse_args()
    if "NUMBA_CACHE_DIR" in os.environ or "numba" in sys.modules:
        ap.error("needs a process without numba imported and without NUMBA_CACHE_DIR set")
    with tempfile.TemporaryDirectory(prefix="chamfer-numba-") as cache:
        os.environ["NUMBA_CACHE_DIR"] = cache
        out = measure(args)
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"numba import {out['numba_import']:.2f} s, its first compilation {out['numba_first']:.2f} s of CPU")
    for name, cpu in sorted(out["kernels"].items(), key=lambda kv: -kv[1]):
        print(f"  {name:48s} {cpu:6.2f} s")
    print(f"kernels {sum(out['kernels'].values()):.2f} s of the process's {out['process']:.2f} s of CPU")
    return 0


def measure(args) -> dict:
    t0 = time.process_time()
    import numba

    t1 = time.process_time()
    numba.njit("f8(f8)")(lambda x: x + 1.0)
    t2 = time.process_time()
    from chamfer import jit
    from chamfer.automata import load_task
    from chamfer.run import Run

    kernels: dict[str, float] = {}
    jitted = jit.Kernel.jitted

    def timed(self):
        a = time.process_time()
        try:
            return jitted(self)
        finally:
            name = f"{self.fn.__module__}.{self.fn.__qualname__}"
            kernels[name] = kernels.get(name, 0.0) + time.process_time() - a

    jit.Kernel.jitted = timed
    try:
        kw = {} if args.max_time is None else {"max_time": args.max_time}
        Run(load_task(args.task), seed=args.seed, robot=args.robot, **kw).execute()
    finally:
        jit.Kernel.jitted = jitted
    return {"numba_import": t1 - t0, "numba_first": t2 - t1, "process": time.process_time(),
            "kernels": {k: round(v, 3) for k, v in kernels.items()}}


if __name__ == "__main__":
    sys.exit(main())
