"""The servo link: motor torques out, encoder angles (and the wrist wrench) back, over UDP.

004's retrofit ran the controller on a PC that sent motor torques to the servo computer
and read encoder angles back every servo period. This is that link as a small binary
protocol (version 1, little-endian, one datagram per message, loopback or a private
network):

    COMMAND  controller -> servo   "<4sHHIIdB3x4d4d"  (96 bytes)
      magic b"CHMC", version u16, flags u16 (bit 0 HELLO: start/restart a session),
      seq u32 (increments by 1 per command), heartbeat u32 (the controller's tick count),
      t_send f64 (controller clock, s), enable u8 (bit k = motor k's amplifier),
      command f64[4] (motor torques, N m / N), limit f64[4] (|command| the controller
      allows itself: the servo clips to it and echoes it back, so a mismatch shows).
    STATE    servo -> controller   "<4sHHIIdd4d4d6d4d"  (232 bytes)
      magic b"CHMS", version u16, flags u16 (bit 0 STALE: no fresh command this period,
      the servo held position; bit 1 FAULT: the servo's watchdog latched), seq u32 (the
      servo's period count), ack u32 (seq of the command it applied), t_servo f64 (its
      clock = simulated time), t_echo f64 (that command's t_send), psi f64[4], dpsi f64[4],
      wrench f64[6] (environment on the tool, world axes, tool point), limit f64[4] (echo).

The servo steps every period whether or not a command came; a period without a fresh
command never reuses the old one: the servo holds position with its own brake loop and
flags STALE, and after 3 stale periods latches FAULT until a HELLO. The controller side
(``UdpServoClient``) drops states that are out of order (seq not above the last) or of
another version, counts lost ones (gaps in seq) and late ones (ack not our last
command), and after 3 periods without a usable state raises the link fault: ``read()``
then returns non-finite readings, which the safety supervisor turns into a fault.
"""

from __future__ import annotations

import math
import select
import socket
import struct
import time
from urllib.parse import urlparse

import numpy as np

from .robot import Robot, RobotState

VERSION = 1
CMD = struct.Struct("<4sHHIIdB3x4d4d")
STATE = struct.Struct("<4sHHIIdd4d4d6d4d")
CMD_MAGIC, STATE_MAGIC = b"CHMC", b"CHMS"
HELLO, STALE, FAULT = 1, 1, 2
MAX_MISSED = 3


def parse_link(link: str) -> tuple[str, int]:
    u = urlparse(link)
    if u.scheme != "udp" or u.hostname != "127.0.0.1" or not u.port:
        raise ValueError(f"link {link!r}: expected udp://127.0.0.1:PORT (loopback only)")
    return u.hostname, u.port


class LinkStats:
    def __init__(self):
        self.states = self.lost = self.late = self.out_of_order = self.missed = 0

    def as_dict(self):
        return dict(vars(self))


class UdpServoClient(Robot):
    """Controller side of the link: a motor-space ``Robot`` (the AdeptOne adapter sits on it)."""

    def __init__(self, host: str, port: int, n: int = 4, dt: float = 0.001,
                 limit=(38.0, 33.0, 200.0, 4.3)):
        self.addr = (host, port)
        self.n, self.dt = n, dt
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.limit = np.asarray(limit, float)
        self.enable = (1 << n) - 1
        self.seq = 0
        self.last_state_seq = -1
        self.stats = LinkStats()
        self.faulted = False
        self._missed_in_a_row = 0
        self._last: RobotState | None = None
        self._t = 0.0

    @classmethod
    def connect(cls, link: str, n: int = 4, timeout: float = 2.0) -> "UdpServoClient":
        host, port = parse_link(link)
        c = cls(host, port, n)
        deadline = time.monotonic() + timeout
        while c._last is None:
            if time.monotonic() > deadline:
                raise ConnectionError(f"no servo answers on {link}")
            c._send(np.zeros(n), HELLO)
            c._receive(0.05)
        return c

    def _send(self, command, flags=0) -> None:
        self.seq += 1
        self.sock.sendto(CMD.pack(CMD_MAGIC, VERSION, flags, self.seq, self.seq,
                                  time.monotonic(), self.enable, *command, *self.limit), self.addr)

    def _receive(self, timeout: float) -> bool:
        """Take the newest usable state arriving within ``timeout``; True if one came."""
        got = False
        end = time.monotonic() + timeout
        while True:
            wait = end - time.monotonic() if not got else 0.0
            r, _, _ = select.select([self.sock], [], [], max(wait, 0.0))
            if not r:
                return got
            try:
                data = self.sock.recv(512)
            except BlockingIOError:
                return got
            if len(data) != STATE.size:
                continue
            f = STATE.unpack(data)
            if f[0] != STATE_MAGIC or f[1] != VERSION:
                continue
            seq, ack = f[3], f[4]
            if seq <= self.last_state_seq:
                self.stats.out_of_order += 1
                continue
            if self.last_state_seq >= 0 and seq > self.last_state_seq + 1:
                self.stats.lost += seq - self.last_state_seq - 1
            if self._last is not None and ack != self.seq:
                self.stats.late += 1       # the servo applied an older command (or none)
            self.last_state_seq = seq
            self.stats.states += 1
            v = f[7:]
            self._t = f[5]
            self._last = RobotState(f[5], np.array(v[0:4]), np.array(v[4:8]), np.array(v[8:14]))
            self._flags = f[2]
            got = True

    def read(self) -> RobotState:
        if not self.faulted:
            if self._receive(1.5 * self.dt) and not (self._flags & FAULT):
                self._missed_in_a_row = 0
                return RobotState(self._last.t, self._last.q.copy(), self._last.dq.copy(),
                                  self._last.wrench.copy())
            self.stats.missed += 1
            self._missed_in_a_row += 1
            if self._missed_in_a_row >= MAX_MISSED or (self._flags & FAULT):
                self.faulted = True
        # No usable state: time goes on, readings are unusable (NaN): the safety
        # supervisor faults on them and the run ends by itself.
        self._t += self.dt
        nan = np.full(self.n, np.nan)
        return RobotState(self._t, nan, nan.copy(), np.full(6, np.nan))

    def write(self, command) -> None:
        c = np.asarray(command, float)
        if self.faulted or not np.all(np.isfinite(c)):
            c = np.zeros(self.n)     # never send garbage; the servo brakes on its own
        self._send(c)

    def set_enabled(self, mask) -> None:
        self.enable = sum(1 << k for k, on in enumerate(mask) if on)

    def close(self) -> None:
        if self.sock.fileno() >= 0:
            self.sock.close()


def serve(plant, port: int, *, max_seconds: float = 120.0, idle_timeout: float = 1.0,
          drop: float = 0.0, seed: int = 0, log=print) -> dict:
    """The servo-side emulator: run ``plant`` (a motor-space Robot) at its own period in
    real time, apply the freshest command each period, send the state back.

    Bounded: stops after ``max_seconds`` of wall time, or ``idle_timeout`` s without a
    command once a session started. ``drop`` discards that fraction of outgoing states
    and incoming commands (a lossy-network test). Returns counts."""
    rng = np.random.default_rng(seed)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", port))
    sock.setblocking(False)
    dt = plant.dt
    client = None
    applied_seq, last_t_send = 0, 0.0
    stale = 0
    fault = armed = False
    limit = np.full(plant.n, np.inf)
    hold = plant.read().q.copy()
    kp = np.array([3000.0, 3000.0, 2e5, 30.0])
    kd = np.array([300.0, 150.0, 3000.0, 1.5])
    counts = {"periods": 0, "stale": 0, "overruns": 0}
    t0 = time.monotonic()
    last_cmd_wall = t0
    k = 0
    try:
        while True:
            now = time.monotonic()
            if now - t0 > max_seconds or (client and now - last_cmd_wall > idle_timeout):
                break
            if client is None:
                # no session yet: the servo waits (and does not step) for a HELLO
                select.select([sock], [], [], 0.05)
                t0 = time.monotonic() - k * dt
            fresh = None
            while True:
                try:
                    data, addr = sock.recvfrom(512)
                except BlockingIOError:
                    break
                if len(data) != CMD.size or drop and rng.random() < drop:
                    continue
                f = CMD.unpack(data)
                if f[0] != CMD_MAGIC or f[1] != VERSION:
                    continue
                if f[2] & HELLO:
                    client, applied_seq, fault, stale, armed = addr, 0, False, 0, False
                elif addr == client:
                    armed = True      # the controller's loop runs: the watchdog is live
                if addr == client and f[3] > applied_seq:
                    fresh = f
                    applied_seq = f[3]
            if client is None:
                continue
            if fresh is not None:
                last_cmd_wall = now
                last_t_send = fresh[5]
                enable = fresh[6]
                limit = np.array(fresh[11:15])
                u = np.clip(np.array(fresh[7:11]), -limit, limit)
                plant.set_enabled([(enable >> j) & 1 for j in range(plant.n)])
                stale = 0
            else:
                stale += 1
            s = plant.read()
            if fresh is None or fault:
                # no fresh command: never reuse the old one; brake (hold position)
                u = kp * (hold - s.q) - kd * s.dq
                counts["stale"] += client is not None
                if stale >= MAX_MISSED and armed:
                    fault = True
            else:
                hold = s.q.copy()
            plant.write(u)
            s = plant.read()
            k += 1
            counts["periods"] += 1
            if not (drop and rng.random() < drop):
                flags = (STALE if fresh is None else 0) | (FAULT if fault else 0)
                sock.sendto(STATE.pack(STATE_MAGIC, VERSION, flags, k, applied_seq, s.t,
                                       last_t_send, *s.q, *s.dq, *s.wrench, *limit), client)
            # pace to the wall clock: sleep most of the period, spin the rest
            target = t0 + k * dt
            rest = target - time.monotonic()
            if rest < 0:
                counts["overruns"] += 1
                if rest < -0.05:              # far behind (a stall): re-anchor, do not race
                    t0 = time.monotonic() - k * dt
            elif rest > 0.0006:
                time.sleep(rest - 0.0005)
            while time.monotonic() < target:
                pass
    finally:
        sock.close()
        plant.close()
    return counts


def main(argv=None) -> int:
    """python -m chamfer.hardware.udp_link --port P --fixture peg_in_hole --seed S
    --origin X,Y,Z --start X,Y,Z,RZ [--params JSON] [--seconds N] [--drop F]"""
    import argparse
    import json

    from chamfer.scenes import build_scene

    from .adeptone import ScaraKinematics, describe_adeptone
    from .adeptone_plant import AdeptOnePlant

    p = argparse.ArgumentParser(prog="servo-emulator")
    p.add_argument("--port", type=int, required=True)
    p.add_argument("--fixture", default="peg_in_hole")
    p.add_argument("--params", default="{}")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--origin", default="0.55,0.25,0.40")
    p.add_argument("--start", required=True)
    p.add_argument("--seconds", type=float, default=120.0)
    p.add_argument("--drop", type=float, default=0.0)
    a = p.parse_args(argv)
    origin = tuple(float(v) for v in a.origin.split(","))
    scene = build_scene(a.fixture, json.loads(a.params), a.seed, origin)
    kin = ScaraKinematics.from_model(scene.mj_model, scene.tool_site)
    q0 = kin.inverse(tuple(float(v) for v in a.start.split(",")))
    plant = AdeptOnePlant(scene, describe_adeptone(scene), q0)
    counts = serve(plant, a.port, max_seconds=a.seconds, drop=a.drop, seed=a.seed)
    print(json.dumps(counts), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
