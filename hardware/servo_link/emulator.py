"""The servo-side emulator: the MuJoCo AdeptOne plant behind a ``Servo`` on a UDP port,
in its own process, on a real-time clock.

    chamfer servo TASK --port P [--seed S] [--drop F] [--watchdog N] [--rt]

(the scene and the start pose come from the task file, as for ``chamfer run``).

Each period: apply the command for this period (or the safe action), step the plant,
send the state, then wait for the next period boundary: blocked in select() (packets
are taken as they come, so their arrival times are exact), the last ``spin`` s
busy-waited on the clock. A boundary hit more than half a period late (this process was
descheduled) is an *overrun*: the clock is re-anchored rather than raced, counted, and
reported apart from the link's own misses (a real servo computer's RTOS has none).
"""

from __future__ import annotations

import json
import math
import random
import select
import socket
import time

import numpy as np

from .protocol import N_MOTORS, STATE
from .realtime import RealtimeSection
from .servo import Servo


def percentiles_us(values) -> dict:
    if len(values) == 0:
        return {"p50": math.nan, "p99": math.nan, "max": math.nan}
    v = np.asarray(values) * 1e6
    return {"p50": float(np.percentile(v, 50)), "p99": float(np.percentile(v, 99)),
            "max": float(v.max())}


def serve(servo: Servo, port: int, *, max_seconds: float = 120.0, idle_timeout: float = 1.0,
          drop: float = 0.0, seed: int = 0, spin: float = 0.0002, rt: bool = False,
          lockstep: bool = False, ready=None, clock=time.monotonic) -> dict:
    """Serve one session on 127.0.0.1:``port``; returns counts and timing.

    Ends on BYE, after ``idle_timeout`` s without a datagram from the controller (10 s
    before its first command), or after ``max_seconds``. ``drop`` discards that fraction of the
    incoming datagrams (a lossy link, seeded). ``ready()`` is called once the port is
    bound (tests start the controller then).

    ``lockstep`` (simulation only): a period ends when its command is in, not on the
    clock, so no period can be missed. It checks the protocol, the servo's rules and
    the adapter over a real socket without depending on this machine's scheduling;
    whether the link keeps 1 kHz is the bench's question (bench/udp_link.py)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", port))
    sock.setblocking(False)
    rng = random.Random(seed)
    dt = servo.dt
    rx = bytearray(512)
    n_max = int(max_seconds / dt) + 16
    turnaround = np.zeros(n_max)      # state sent -> its command in (servo clock)
    lateness = np.zeros(n_max)        # boundary -> when this process got there
    n_turn = n_late = 0
    counts = {"overruns": 0, "dropped": 0, "rt": False}
    t_start = clock()
    last_rx = t_start
    boundary = None                   # the current period's start (clock), once armed
    sent_at = 0.0
    waiting_for = -1                  # seq of the state whose command we time
    if ready is not None:
        ready()

    def take(now) -> str | None:
        """Drain the socket; returns "bye" if the session ended."""
        nonlocal last_rx, n_turn, boundary, waiting_for
        end = None
        while True:
            try:
                nbytes, addr = sock.recvfrom_into(rx)
            except (BlockingIOError, InterruptedError):
                return end
            if drop and rng.random() < drop:
                counts["dropped"] += 1
                continue
            data = memoryview(rx)[:nbytes]
            what = servo.receive(data, addr)
            if addr == servo.client:
                last_rx = now
            if what == "reply":
                sock.sendto(servo.packet(), addr)
            elif what == "armed":
                boundary = -1.0       # the clock starts when the first state leaves
            elif what == "bye":
                end = "bye"
            if waiting_for == servo.seq and servo.command_in and n_turn < n_max:
                turnaround[n_turn] = now - sent_at
                n_turn += 1
                waiting_for = -1

    try:
        with RealtimeSection(rt) as section:
            counts["rt"] = section.granted
            while True:
                now = clock()
                if now - t_start > max_seconds:
                    counts["end"] = "max_seconds"
                    break
                # before its first command the controller may still be setting up
                # (compiling the task, building its law): give it 10 s, not 1
                quiet = idle_timeout if not servo.idle else max(idle_timeout, 10.0)
                if servo.client is not None and now - last_rx > quiet:
                    counts["end"] = "idle"
                    break
                if boundary is None or servo.idle:
                    # no session, or open but idle (a new HELLO too): the plant is frozen,
                    # the clock stopped; answer as asked
                    boundary = None if servo.idle else boundary
                    select.select([sock], [], [], 0.02)
                    if take(clock()) == "bye":
                        counts["end"] = "bye"
                        break
                    continue
                servo.step()
                sock.sendto(servo.packet(), servo.client)
                sent_at = clock()
                waiting_for = servo.seq
                if boundary < 0:
                    # the first step runs cold (first-call costs of the plant: ~0.5 ms
                    # here); counting the period from its end keeps that off the budget
                    boundary = sent_at
                if lockstep:
                    r = True
                    while r and not servo.command_in and not servo.closed:
                        r, _, _ = select.select([sock], [], [], idle_timeout)
                        if r and take(clock()) == "bye":
                            break
                    if servo.closed:
                        counts["end"] = "bye"
                        break
                    continue  # silent past idle_timeout: the loop's idle check ends it
                deadline = boundary + dt
                # wait for the command: sleep in select, take packets as they come
                while True:
                    rest = deadline - spin - clock()
                    if rest <= 0:
                        break
                    r, _, _ = select.select([sock], [], [], rest)
                    if r and take(clock()) == "bye":
                        break
                if servo.closed:
                    counts["end"] = "bye"
                    break
                while clock() < deadline:
                    pass
                now = clock()
                if take(now) == "bye":
                    counts["end"] = "bye"
                    break
                late = now - deadline
                if n_late < n_max:
                    lateness[n_late] = late
                    n_late += 1
                if late > 0.5 * dt:
                    counts["overruns"] += 1
                    boundary = now          # re-anchor: stretch this period, do not race
                else:
                    boundary = deadline
    finally:
        sock.close()
        servo.plant.close()
    counts.update(servo.counts)
    counts["missed_at"] = servo.missed_at
    counts["turnaround_us"] = percentiles_us(turnaround[:n_turn])
    counts["lateness_us"] = percentiles_us(lateness[:n_late])
    counts["seconds"] = servo.seq * dt
    return counts


def adeptone_servo(scene, q0, *, watchdog: int = 10, limit=None):
    """The AdeptOne's servo computer over the plant in ``scene``, started at joint
    position ``q0``. Its safe action is its own: gravity (from the identified model, the
    tool included) mapped to the motors, motor damping, and a position brake after a
    fault, all through the identified actuator characterisation; never the plant's truth."""
    import pinocchio as pin

    from ..actuators import ActuatorSet
    from ..adeptone import coupling, describe_adeptone, load_identified
    from ..adeptone_plant import MOTORS, AdeptOnePlant, ArmTruth

    ident = load_identified()
    desc = describe_adeptone(scene, ident)
    plant = AdeptOnePlant(scene, desc, q0, ArmTruth.draw(int(ident.get("arm", 0))))
    g = pin.computeGeneralizedGravity(desc.model, desc.model.createData(), np.asarray(q0, float))
    g_motor = coupling(float(ident["screw_lead"])).T @ g
    actuators = ActuatorSet.load(ident["path"].parent / ident["actuators_file"], MOTORS)
    lim = np.asarray(ident["motor_limit"], float)
    damping = np.array([300.0, 150.0, 3000.0, 1.5])      # motor space: N m s/rad, N s/m
    brake = np.array([3000.0, 3000.0, 2e5, 30.0])         # N m/rad, N/m

    def safe_action(psi, dpsi, brake_at):
        tau = g_motor - damping * dpsi
        if brake_at is not None:
            tau = tau + brake * (brake_at - psi)
        return actuators.command_for(np.clip(tau, -lim, lim))

    return Servo(plant, safe_action, watchdog=watchdog, limit=limit)


def run_emulator(scene, start_world, a) -> int:
    """Build the servo at ``start_world`` (x, y, z, rz) and serve one session; ``a``
    holds port, seconds, drop, watchdog, limit ("L1,L2,L3,L4" or None), rt, json."""
    from ..adeptone import ScaraKinematics
    from chamfer.scenes import preflight

    kin = ScaraKinematics.from_model(scene.mj_model, scene.tool_site)
    q0 = kin.inverse(start_world)
    limit = None if a.limit is None else [float(v) for v in a.limit.split(",")]
    if limit is not None and len(limit) != N_MOTORS:
        raise ValueError(f"--limit: {N_MOTORS} values, got {len(limit)}")
    servo = adeptone_servo(scene, q0, watchdog=a.watchdog, limit=limit)
    preflight.check_no_interpenetration(servo.plant.mj_model, servo.plant.mj_data, "base",
                                        scene.fixture_body)
    print(f"servo emulator on udp://127.0.0.1:{a.port} (protocol {STATE.size}-byte states, "
          f"{1 / servo.dt:.0f} Hz)", flush=True)
    counts = serve(servo, a.port, max_seconds=a.seconds, drop=a.drop, seed=0, rt=a.rt,
                   lockstep=getattr(a, "lockstep", False))
    print(json.dumps(counts) if a.json else format_counts(counts), flush=True)
    return 0


def format_counts(c: dict) -> str:
    t, w = c["turnaround_us"], c["lateness_us"]
    return (f"served {c['periods']} periods ({c['seconds']:.3f} s): applied {c['applied']}, "
            f"missed {c['missed']}, late {c['late']}, lost {c['lost']}, "
            f"out of order {c['out_of_order']}, dropped {c['dropped']}, overruns {c['overruns']}, "
            f"watchdog faults {c['watchdog_faults']}; turnaround p99 {t['p99']:.0f} µs "
            f"max {t['max']:.0f} µs; wake lateness p99 {w['p99']:.0f} µs max {w['max']:.0f} µs "
            f"({c.get('end', '?')}{', rt' if c['rt'] else ''})")
