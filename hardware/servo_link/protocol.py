"""The servo link's wire format: version 2, little-endian, one UDP datagram per message.

004's retrofit ran the controller on a PC that sent motor torques to the servo computer
and read the encoders back every servo period. The servo computer owns the clock: it
steps every period ``dt``, sends its state, and applies a command only in the period it
was computed for. The controller paces its loop on the servo's state packets.

COMMAND, controller -> servo, 96 bytes, ``CMD`` = "<4sHHIIIdB3x4d4d":

    off size field      type    meaning
      0   4  magic      4s      b"CHMC"
      4   2  version    u16     VERSION; the servo ignores any other (and says so)
      6   2  flags      u16     HELLO 1: open a session (limits taken, servo answers)
                                HOLD 2: heartbeat only, no torque (idle, the servo
                                        answers with its state; armed, it brakes: holds
                                        the position where the HOLD came)
                                BYE 4: close the session (the servo brakes)
                                PING 8: a state is overdue, are you there? (no
                                        effect; a dead servo's host answers ICMP)
      8   4  seq        u32     +1 per command sent: gaps = commands lost on the way
     12   4  period     u32     the servo period the command is for = seq of the state
                                it was computed from; applied in that period or never
     16   4  heartbeat  u32     the controller's tick count (echoed back)
     20   8  t_send     f64     controller clock at sending, s (echoed back)
     28   1  enable     u8      bit k: motor k's amplifier on
     29   3  (pad)
     32  32  command    f64[4]  raw motor commands (N m; N for the nut)
     64  32  limit      f64[4]  |command| the controller allows itself

STATE, servo -> controller, 196 bytes, ``STATE`` = "<4sHHIIIdd4d4d6d4dIIII":

    off size field      type    meaning
      0   4  magic      4s      b"CHMS"
      4   2  version    u16     VERSION
      6   2  flags      u16     MISSED 1: the period just run had no fresh command: the
                                          servo applied its safe action (gravity hold
                                          and damping), never the previous command
                                FAULT 2:  watchdog latched (WATCHDOG consecutive missed
                                          periods): the servo brakes until a HELLO
                                IDLE 4:   session open, controller not commanding yet
                                          (plant frozen until the first command)
                                CLIPPED 8: a command exceeded the limit and was clipped
      8   4  seq        u32     the servo's period count: this state is after seq steps
     12   4  ack        u32     seq of the command applied in that period (0: none)
     16   4  heartbeat  u32     the last controller heartbeat received (echo)
     20   8  t_servo    f64     servo time, s (seq * dt)
     28   8  t_echo     f64     t_send of the applied command (controller clock): the
                                controller measures its round trip without a shared clock
     36  32  psi        f64[4]  motor positions (rad; m of quill travel for the nut)
     68  32  dpsi       f64[4]  motor velocities
    100  48  wrench     f64[6]  environment on the tool, world axes, at the tool point
    148  32  limit      f64[4]  limit in effect = min(requested, the servo's own): echo
    180   4  cmd_late   u32     commands that came after their period had begun
    184   4  cmd_lost   u32     gaps in command seq
    188   4  cmd_ooo    u32     commands older than one already seen
    192   4  missed     u32     armed periods run on the safe action

Version check: magic and version sit at the same offsets in every version, so either side
can tell "another version" from "garbage" and say which version the other speaks.
"""

from __future__ import annotations

import struct
from urllib.parse import parse_qs, urlparse

VERSION = 2
CMD = struct.Struct("<4sHHIIIdB3x4d4d")
STATE = struct.Struct("<4sHHIIIdd4d4d6d4dIIII")
HEADER = struct.Struct("<4sH")
CMD_MAGIC, STATE_MAGIC = b"CHMC", b"CHMS"
# command flags
HELLO, HOLD, BYE, PING = 1, 2, 4, 8
# state flags
MISSED, FAULT, IDLE, CLIPPED = 1, 2, 4, 8
N_MOTORS = 4

assert CMD.size == 96 and STATE.size == 196  # the tables above


class ProtocolError(ValueError):
    """A datagram that is not a message of this protocol version."""


def check_header(data, magic: bytes, size: int) -> None:
    """Raise ProtocolError unless ``data`` is a ``magic`` message of our version."""
    if len(data) < HEADER.size:
        raise ProtocolError(f"{len(data)}-byte datagram")
    m, version = HEADER.unpack_from(data)
    if m != magic:
        raise ProtocolError(f"magic {m!r}, expected {magic!r}")
    if version != VERSION:
        raise ProtocolError(f"protocol version {version}, this side speaks {VERSION}")
    if len(data) != size:
        raise ProtocolError(f"{len(data)}-byte message, version {VERSION} has {size}")


def encode_command(buf, seq, period, heartbeat, t_send, enable, command, limit, flags=0):
    """Pack a COMMAND into the preallocated ``buf`` (bytearray of CMD.size)."""
    CMD.pack_into(buf, 0, CMD_MAGIC, VERSION, flags, seq, period, heartbeat, t_send,
                  enable, *command, *limit)
    return buf


def decode_command(data) -> dict:
    check_header(data, CMD_MAGIC, CMD.size)
    f = CMD.unpack_from(data)
    return dict(flags=f[2], seq=f[3], period=f[4], heartbeat=f[5], t_send=f[6], enable=f[7],
                command=f[8:12], limit=f[12:16])


def encode_state(buf, flags, seq, ack, heartbeat, t_servo, t_echo, psi, dpsi, wrench, limit,
                 counts=(0, 0, 0, 0)):
    """Pack a STATE into ``buf``; counts = (cmd_late, cmd_lost, cmd_ooo, missed)."""
    STATE.pack_into(buf, 0, STATE_MAGIC, VERSION, flags, seq, ack, heartbeat, t_servo, t_echo,
                    *psi, *dpsi, *wrench, *limit, *counts)
    return buf


def decode_state(data) -> dict:
    check_header(data, STATE_MAGIC, STATE.size)
    f = STATE.unpack_from(data)
    return dict(flags=f[2], seq=f[3], ack=f[4], heartbeat=f[5], t_servo=f[6], t_echo=f[7],
                psi=f[8:12], dpsi=f[12:16], wrench=f[16:22], limit=f[22:26],
                cmd_late=f[26], cmd_lost=f[27], cmd_ooo=f[28], missed=f[29])


def parse_link(link: str) -> tuple[tuple[str, int], dict]:
    """``udp://127.0.0.1:PORT[?drop=F&seed=S&rt=1&missed=N&timeout=S]`` -> ((host, port), options).

    drop: fraction of incoming states the controller discards (a lossy-link test, seeded
    by seed); rt: run the controller's loop at real-time priority if the OS allows it;
    missed: periods without a state before the link counts as lost (default 3); spin: s
    of busy-polling either side of a state's expected arrival (default 0: sleep); timeout:
    s to wait for the servo's first answer when the session opens (default 10: a servo
    process still loading its model answers late)."""
    u = urlparse(link)
    if u.scheme != "udp" or u.hostname != "127.0.0.1" or not u.port:
        raise ValueError(f"link {link!r}: expected udp://127.0.0.1:PORT (loopback only)")
    opts = {}
    for key, values in parse_qs(u.query, strict_parsing=bool(u.query)).items():
        conv = {"drop": float, "seed": int, "rt": lambda v: v not in ("0", "false"),
                "missed": int, "spin": float, "timeout": float}.get(key)
        if conv is None:
            raise ValueError(f"link {link!r}: unknown option {key!r} (drop, seed, rt, missed, spin, timeout)")
        try:
            opts[key] = conv(values[-1])
        except ValueError:
            raise ValueError(f"link {link!r}: bad value for {key}: {values[-1]!r}") from None
    if not 0.0 <= opts.get("drop", 0.0) < 1.0:
        raise ValueError(f"link {link!r}: drop must be in [0, 1)")
    if not 0.0 < opts.get("timeout", 1.0) < float("inf"):
        raise ValueError(f"link {link!r}: timeout must be a positive number of seconds")
    if opts.get("missed", 1) < 1:
        raise ValueError(f"link {link!r}: missed must be at least 1")
    if "missed" in opts:
        opts["max_missed"] = opts.pop("missed")
    return (u.hostname, u.port), opts
