"""The servo link at 1 kHz on loopback: misses, late and out-of-order packets, latency
(printed table; run by hand, ideally at a quiet moment: other sessions' load shows).

    python bench/udp_link.py [--rt] [--seconds 60] [--cases accept,steady,drop_cmd,drop_state,kill]
                             [--watchdog N] [--missed N] [--client-spin S] [--wait-load L]

Each case starts the emulator (``chamfer servo``) in its own process and runs the
controller side here, through the AdeptOne adapter, as ``chamfer run --link`` does:

    accept      tasks/peg_in_hole.yaml to its end, beside the in-process run
    steady      the same task held in contact for --seconds (the contact threshold out
                of reach: the peg pressed on the plate, max_time = --seconds): the long run
    drop_cmd    accept, the servo discarding 5 % of the commands it receives
    drop_state  accept, the controller discarding 5 % of the states it receives
    kill        steady loop, then SIGKILL to the emulator: cycles until the controller
                faults, and its reason

Columns: periods (servo), missed (periods run on the servo's safe action), cmd late /
lost (servo's counts), st lost / late / ooo (states, the controller's counts), dropped
(injected), overruns (the emulator itself woke > 0.5 period late: this machine, not the
link), rtt (controller: command sent -> state showing it applied), turn (servo: state
sent -> its command in). The 1-minute load average of the machine is printed per row.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from chamfer.automata import load_task
from chamfer.run import Run

ROOT = Path(__file__).resolve().parent.parent
TASK = ROOT / "tasks" / "peg_in_hole.yaml"


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


LINK_OPTS = ""       # link options (&missed=N, &spin=S; main sets them)


def emulator(rt: bool, seconds: float, *extra):
    port = free_port()
    cmd = [sys.executable, "-m", "chamfer.cli", "servo", str(TASK), "--port", str(port),
           "--seconds", str(seconds + 60), "--json", *(["--rt"] if rt else []), *extra]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    return p, f"udp://127.0.0.1:{port}?rt={int(rt)}{LINK_OPTS}"


def servo_counts(p) -> dict:
    try:
        out, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
    lines = [ln for ln in out.splitlines() if ln.startswith("{")]
    return json.loads(lines[-1]) if lines else {"error": err.strip()[-200:]}


def load1() -> float:
    return os.getloadavg()[0]


def run_case(task, rt, max_time, servo_extra=(), link_extra=""):
    load = load1()
    p, link = emulator(rt, max_time, *servo_extra)
    run = Run(task, robot="adeptone", link=link + link_extra, max_time=max_time)
    r = run.execute()
    return load, r, run.robot.link_stats, servo_counts(p)


def kill_case(task, rt):
    """Hold the start pose for 0.3 s over the link (a new session if a stall faulted it,
    up to 5), then kill the emulator: cycles until the controller faults, and why."""
    from chamfer.hardware.servo_link.client import UdpServoClient

    load = load1()
    p, link = emulator(rt, 10)
    c, before = None, []
    for _ in range(5):
        old, c = c, UdpServoClient.connect(link, timeout=20)
        if old is not None:
            old.close()                  # after the new HELLO: the servo ignores it
        for _ in range(300):
            c.read()
            c.write(np.zeros(4))
            if c.fault:
                before.append(c.fault)
                break
        if c.fault is None:
            break
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    seq, cycles, t0 = c._last_seq, 0, time.monotonic()
    while c.fault is None and cycles < 50:
        c.read()
        c.write(np.zeros(4))
        cycles += 1
    ms = (time.monotonic() - t0) * 1e3
    stats = c.link_stats
    c.close()
    p.communicate()
    return load, before, c.fault, cycles + (c._last_seq - seq), ms, stats


def row(name, load, outcome, sim, stats, servo) -> str:
    t, rtt = servo.get("turnaround_us", {}), stats.get("rtt_us", {})
    return (f"{name:<11}{load:5.1f}  {outcome:<28.28}{sim:7.2f}{servo.get('periods', 0):8d}"
            f"{servo.get('missed', 0):7d}{servo.get('late', 0):5d}{servo.get('lost', 0):5d}"
            f"{stats['lost']:5d}{stats['late']:5d}{stats['out_of_order']:5d}"
            f"{stats['dropped'] + servo.get('dropped', 0):6d}{servo.get('overruns', 0):5d}"
            f"{rtt.get('p99', np.nan):7.0f}{rtt.get('max', np.nan):7.0f}"
            f"{t.get('p99', np.nan):6.0f}{t.get('max', np.nan):7.0f}")


HEADER = (f"{'case':<11}{'load':>5}  {'outcome':<28}{'sim s':>7}{'periods':>8}{'missed':>7}"
          f"{'late':>5}{'lost':>5}{'lost':>5}{'late':>5}{'ooo':>5}{'drop':>6}{'ovr':>5}"
          f"{'rtt99':>7}{'max':>7}{'trn99':>6}{'max':>7}\n"
          f"{'':<11}{'':>5}  {'':<28}{'':>7}{'(servo)':>8}{'':>7}{'cmd':>5}{'cmd':>5}"
          f"{'st':>5}{'st':>5}{'st':>5}{'':>6}{'':>5}{'µs':>7}{'µs':>7}{'µs':>6}{'µs':>7}")


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rt", action="store_true", help="SCHED_FIFO on both sides")
    ap.add_argument("--seconds", type=float, default=60.0, help="length of the steady case")
    ap.add_argument("--cases", default="accept,steady,drop_cmd,drop_state,kill")
    ap.add_argument("--watchdog", type=int, default=10)
    ap.add_argument("--missed", type=int, default=3,
                    help="periods without a state before the controller calls the link lost")
    ap.add_argument("--client-spin", type=float, default=0.0,
                    help="s the controller busy-polls either side of a state's expected arrival")
    ap.add_argument("--wait-load", type=float, default=0.0, metavar="L",
                    help="before each case wait (up to 10 min) for the 1-min load to fall below L")
    a = ap.parse_args()
    global LINK_OPTS
    LINK_OPTS = f"&missed={a.missed}&spin={a.client_spin}"
    task = load_task(TASK)
    wd = ("--watchdog", str(a.watchdog))
    print(f"servo link bench, rt={a.rt}, servo watchdog {a.watchdog} periods, link lost after "
          f"{a.missed} silent periods, controller polls ±{a.client_spin * 1e3:g} ms, 2-core shared machine "
          f"(figures ±25 %; load = 1-min average at the start of the row)\n")
    print(HEADER)
    for case in a.cases.split(","):
        end = time.monotonic() + 600
        while a.wait_load and load1() >= a.wait_load and time.monotonic() < end:
            time.sleep(10)
        if case == "accept":
            ref = Run(task, robot="adeptone").execute()
            load, r, st, sv = run_case(task, a.rt, task.max_time, wd)
            out = r.outcome if r.outcome != "fault" else f"fault: {r.fault}"
            print(row(case, load, out, r.sim_time, st, sv))
            print(f"{'':<11}       in process: {ref.outcome} at {ref.sim_time:.3f} s; over the link "
                  f"{r.outcome} at {r.sim_time:.3f} s, {r.wall_time:.2f} s wall")
        elif case == "steady":
            # contact never 'detected': the approach presses the peg on the plate (15 N)
            # for the whole run, which ends by max_time
            steady = load_task(TASK, {"detectors.contact.above": "1000 N",
                                      "detectors.too_long.after": f"{a.seconds + 10} s"})
            load, r, st, sv = run_case(steady, a.rt, a.seconds, wd)
            out = r.outcome if r.outcome != "fault" else f"fault: {r.fault}"
            print(row(case, load, out, r.sim_time, st, sv))
            if sv.get("missed_at"):
                print(f"{'':<11}       missed periods at {sv['missed_at'][:10]}")
        elif case in ("drop_cmd", "drop_state"):
            extra = ("--drop", "0.05") if case == "drop_cmd" else ()
            link = "&drop=0.05&seed=1" if case == "drop_state" else ""
            load, r, st, sv = run_case(task, a.rt, task.max_time, wd + extra, link)
            out = r.outcome if r.outcome != "fault" else f"fault: {r.fault}"
            print(row(case, load, out, r.sim_time, st, sv))
        elif case == "kill":
            load, before, fault, cycles, ms, st = kill_case(task, a.rt)
            print(f"{'kill':<11}{load:5.1f}  {fault} after {cycles} cycles "
                  f"({ms:.1f} ms){f'; {len(before)} sessions faulted before it' if before else ''}")
        else:
            raise SystemExit(f"unknown case {case!r}")
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
