"""The servo link's wire format and the servo's rules, without sockets or clocks:
round trips, version checks, and what the servo does with on-time, late, out-of-order,
lost and missing commands (hardware/servo_link/)."""

import numpy as np
import pytest

from chamfer.hardware.robot import RobotState
from chamfer.hardware.servo_link import protocol as P
from chamfer.hardware.servo_link.servo import Servo


def test_command_round_trip():
    buf = bytearray(P.CMD.size)
    P.encode_command(buf, 7, 41, 9, 12.5, 0b1011, (1.0, -2.0, 150.0, 0.25), (38, 33, 200, 4.3),
                     P.HOLD)
    d = P.decode_command(bytes(buf))
    assert d == dict(flags=P.HOLD, seq=7, period=41, heartbeat=9, t_send=12.5, enable=0b1011,
                     command=(1.0, -2.0, 150.0, 0.25), limit=(38.0, 33.0, 200.0, 4.3))


def test_state_round_trip():
    buf = bytearray(P.STATE.size)
    psi, dpsi = (0.1, -0.2, 0.003, 1.5), (0.0, 1.0, -0.5, 2.0)
    w = (1.0, 2.0, -30.0, 0.1, 0.2, 0.3)
    P.encode_state(buf, P.MISSED | P.CLIPPED, 100, 99, 98, 0.1, 3.25, psi, dpsi, w,
                   (1, 2, 3, 4), (5, 6, 7, 8))
    d = P.decode_state(bytes(buf))
    assert (d["flags"], d["seq"], d["ack"], d["heartbeat"]) == (P.MISSED | P.CLIPPED, 100, 99, 98)
    assert (d["t_servo"], d["t_echo"], d["psi"], d["dpsi"], d["wrench"]) == (0.1, 3.25, psi, dpsi, w)
    assert d["limit"] == (1, 2, 3, 4)
    assert (d["cmd_late"], d["cmd_lost"], d["cmd_ooo"], d["missed"]) == (5, 6, 7, 8)


def test_another_version_or_garbage_is_refused_with_what_it_is():
    buf = bytearray(P.STATE.size)
    P.encode_state(buf, 0, 1, 0, 0, 0.0, 0.0, (0,) * 4, (0,) * 4, (0,) * 6, (0,) * 4)
    other = bytearray(buf)
    P.HEADER.pack_into(other, 0, P.STATE_MAGIC, P.VERSION + 1)
    with pytest.raises(P.ProtocolError, match=f"version {P.VERSION + 1}, this side speaks {P.VERSION}"):
        P.decode_state(bytes(other))
    with pytest.raises(P.ProtocolError, match="magic"):
        P.decode_command(bytes(buf))       # a state is not a command
    with pytest.raises(P.ProtocolError, match="195-byte"):
        P.decode_state(bytes(buf[:-1]))


def test_link_options_are_parsed_and_bad_ones_named():
    assert P.parse_link("udp://127.0.0.1:5000") == (("127.0.0.1", 5000), {})
    assert P.parse_link("udp://127.0.0.1:5000?drop=0.05&seed=3&rt=1")[1] == {
        "drop": 0.05, "seed": 3, "rt": True}
    assert P.parse_link("udp://127.0.0.1:5000?missed=5")[1] == {"max_missed": 5}
    assert P.parse_link("udp://127.0.0.1:5000?timeout=60")[1] == {"timeout": 60.0}
    for bad, why in [("tcp://127.0.0.1:1", "loopback only"), ("udp://127.0.0.1:1?speed=2", "unknown option"),
                     ("udp://127.0.0.1:1?drop=x", "bad value"), ("udp://127.0.0.1:1?drop=1.5", r"\[0, 1\)"),
                     ("udp://127.0.0.1:1?drop=1", r"\[0, 1\)"),   # every datagram dropped: no link
                     ("udp://127.0.0.1:1?missed=0", "at least 1"),
                     ("udp://127.0.0.1:1?timeout=0", "positive"), ("udp://127.0.0.1:1?timeout=nan", "positive"),
                     ("udp://127.0.0.1:1?timeout=inf", "positive")]:
        with pytest.raises(ValueError, match=why):
            P.parse_link(bad)


# -- the servo's rules, on a recording plant ------------------------------------------------

SAFE, BRAKE = -1.0, -2.0


class Plant:
    """Motor-space stand-in: records every command; q counts the steps."""

    n, dt = 4, 0.001

    def __init__(self):
        self.written, self.enabled, self.k = [], None, 0

    def read(self):
        return RobotState(self.k * self.dt, np.full(4, float(self.k)), np.zeros(4), np.zeros(6))

    def write(self, u):
        self.written.append(list(u))
        self.k += 1

    def set_enabled(self, mask):
        self.enabled = list(mask)


def safe_action(psi, dpsi, brake_at):
    return [SAFE if brake_at is None else BRAKE] * 4


class Controller:
    """Builds command datagrams the way the client does."""

    def __init__(self, limit=(10.0,) * 4):
        self.seq, self.limit, self.buf = 0, limit, bytearray(P.CMD.size)

    def __call__(self, period, value=1.0, flags=0, seq=None, enable=0b1111):
        self.seq = self.seq + 1 if seq is None else seq
        return bytes(P.encode_command(self.buf, self.seq, period, self.seq, 0.5 * self.seq, enable,
                                      (value,) * 4, self.limit, flags))


ADDR = ("127.0.0.1", 9)


def servo_in_session(watchdog=3, limit=None):
    plant, c = Plant(), Controller()
    s = Servo(plant, safe_action, watchdog=watchdog, limit=limit)
    assert s.receive(c(0, flags=P.HELLO), ADDR) == "reply"
    return s, plant, c


def state_of(s):
    return P.decode_state(bytes(s.packet()))


def test_frozen_until_the_first_command_which_runs_in_its_own_period():
    s, plant, c = servo_in_session()
    assert state_of(s)["flags"] & P.IDLE
    assert s.receive(c(0, flags=P.HOLD), ADDR) == "reply"     # heartbeat while idle: answered
    assert plant.written == []                                 # and nothing stepped
    assert s.receive(c(0, value=2.0), ADDR) == "armed"
    s.step()
    st = state_of(s)
    assert plant.written == [[2.0] * 4]
    assert (st["seq"], st["ack"], st["flags"]) == (1, c.seq, 0)
    assert st["t_echo"] == 0.5 * c.seq                         # the controller's clock, echoed


def test_a_late_command_is_never_applied_the_period_runs_the_safe_action():
    s, plant, c = servo_in_session()
    s.receive(c(0), ADDR)
    s.step()                     # period 0 ran; the servo now waits for the command for 1
    s.step()                     # ... which did not come in time: safe action, MISSED
    assert plant.written[-1] == [SAFE] * 4
    st = state_of(s)
    assert st["flags"] & P.MISSED and st["ack"] == 0 and st["missed"] == 1
    assert s.receive(c(1, value=5.0), ADDR) is None            # the one for period 1, now
    s.step()
    assert plant.written[-1] == [SAFE] * 4                     # still not applied
    assert s.counts["late"] == 1 and state_of(s)["cmd_late"] == 1
    s.receive(c(3, value=6.0), ADDR)                           # on time again
    s.step()
    assert plant.written[-1] == [6.0] * 4


def test_out_of_order_and_lost_commands_are_counted():
    s, plant, c = servo_in_session()
    s.receive(c(0), ADDR)
    s.step()
    s.receive(c(1, seq=c.seq + 3), ADDR)       # two commands lost on the way
    stale_seq = c.seq - 1
    assert s.counts["lost"] == 2
    s.receive(c(1, value=9.0, seq=stale_seq), ADDR)           # an older one, arriving now
    assert s.counts["out_of_order"] == 1
    s.step()
    assert plant.written[-1] == [1.0] * 4                      # the newer one ran, not the old
    assert state_of(s)["cmd_ooo"] == 1 and state_of(s)["cmd_lost"] == 2


def test_watchdog_latches_and_brakes_until_hello():
    s, plant, c = servo_in_session(watchdog=3)
    s.receive(c(0), ADDR)
    s.step()
    for _ in range(2):
        s.step()
        assert not state_of(s)["flags"] & P.FAULT
    s.step()                                                   # third missed period in a row
    assert state_of(s)["flags"] & P.FAULT and s.counts["watchdog_faults"] == 1
    s.receive(c(s.seq, value=3.0), ADDR)                       # a fresh command does not unlatch
    s.step()
    assert plant.written[-1] == [BRAKE] * 4
    s.receive(c(0, flags=P.HELLO), ADDR)
    assert not state_of(s)["flags"] & P.FAULT


def test_limits_clip_and_are_echoed_as_the_smaller_of_both():
    s, plant, c = servo_in_session(limit=(10.0, 10.0, 5.0, 10.0))
    assert state_of(s)["limit"] == (10.0, 10.0, 5.0, 10.0)     # asked 10, the servo allows 5 on m3
    s.receive(c(0, value=8.0), ADDR)
    s.step()
    assert plant.written[-1] == [8.0, 8.0, 5.0, 8.0]
    assert state_of(s)["flags"] & P.CLIPPED


def test_other_version_gets_an_answer_strangers_and_garbage_do_not():
    s, plant, c = servo_in_session()
    msg = bytearray(c(0))
    P.HEADER.pack_into(msg, 0, P.CMD_MAGIC, P.VERSION - 1)
    assert s.receive(bytes(msg), ADDR) == "reply" and s.counts["other_version"] == 1
    assert s.receive(c(0), ("127.0.0.1", 10)) is None          # not the session's controller
    assert s.receive(b"xx", ADDR) is None and s.counts["bad"] == 2
    assert plant.written == []


def test_enable_mask_reaches_the_amplifiers_and_bye_brakes():
    s, plant, c = servo_in_session()
    s.receive(c(0, enable=0b0101), ADDR)
    assert plant.enabled == [1, 0, 1, 0]
    s.step()
    assert s.receive(c(1, flags=P.BYE), ADDR) == "bye"
    s.step()
    assert plant.written[-1] == [BRAKE] * 4


def test_a_hold_request_brakes_where_the_arm_was_when_the_hold_began():
    """The controller's HOLD (it faulted, or has nothing to send) brakes the arm at the
    position of the hold's first period, kept through the periods that follow; gravity
    hold with damping alone (brake_at None) would let it drift. Each period is counted
    once: the counts are what the link reports after a run."""
    plant, c, seen = Plant(), Controller(), []

    def recording(psi, dpsi, brake_at):
        seen.append(None if brake_at is None else brake_at.tolist())
        return safe_action(psi, dpsi, brake_at)
    s = Servo(plant, recording, watchdog=3)
    s.receive(c(0, flags=P.HELLO), ADDR)
    s.receive(c(0), ADDR)
    s.step()                                     # the command ran: the arm is at q = 1
    for _ in range(2):
        assert s.receive(c(s.seq, flags=P.HOLD), ADDR) is None
        s.step()
    assert plant.written[1:] == [[BRAKE] * 4] * 2
    assert seen == [[1.0] * 4, [1.0] * 4]        # where the first hold found it, both times
    assert s.counts["holds"] == 2 and s.counts["periods"] == 3 and s.counts["applied"] == 1
