"""The controller's side of the servo link (UdpServoClient) against a scripted servo
socket, then against the real emulator in its own process: detection and counting of
lost, late and out-of-order states, link loss within 3 periods with its reason, and a
short real loopback run of the peg-in-hole over the link."""

import os
import select
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from chamfer.hardware.servo_link import protocol as P
from chamfer.hardware.servo_link.client import LinkError, UdpServoClient

ROOT = Path(__file__).parent.parent
TASK = ROOT / "tasks" / "peg_in_hole.yaml"


class ScriptedServo:
    """A bare socket playing the servo: the test says which states go out, in what order."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(10.0)   # a guard against a hang: a loaded machine stalls for seconds
        self.addr = self.sock.getsockname()
        self.peer = None
        self.buf = bytearray(P.STATE.size)

    def expect(self):
        """The next command (the BYEs of a closed client before it are passed over)."""
        while True:
            data, self.peer = self.sock.recvfrom(512)
            cmd = P.decode_command(data)
            if cmd["flags"] != P.BYE:
                return cmd

    def send(self, seq, flags=0, limit=(1.0,) * 4, version=P.VERSION, ack=0):
        P.encode_state(self.buf, flags, seq, ack, 0, seq * 0.001, 0.0, (seq * 1.0,) * 4, (0,) * 4,
                       (0,) * 6, limit)
        if version != P.VERSION:
            P.HEADER.pack_into(self.buf, 0, P.STATE_MAGIC, version)
        self.sock.sendto(self.buf, self.peer)

    def close(self):
        self.sock.close()


@pytest.fixture
def servo():
    s = ScriptedServo()
    yield s
    s.close()


def client_in_loop(servo):
    """A client whose loop runs: one idle read answered with state 1, one command sent."""
    c = UdpServoClient(servo.addr, limit=(1.0,) * 4)
    c._send(c._zero, P.HELLO)
    assert servo.expect()["flags"] == P.HELLO
    servo.send(1)
    c._wait_state(c.clock() + 1.0, idle=True)
    c.write(np.zeros(4))
    cmd = servo.expect()
    assert cmd["period"] == 1 and cmd["flags"] == 0
    return c


def test_lost_late_and_out_of_order_states_are_detected_and_counted(servo):
    c = client_in_loop(servo)
    try:
        servo.send(2)
        assert c.read().t == pytest.approx(0.002) and c.stats.lost == 0
        servo.send(4)                                  # 3 lost
        assert c.read().q[0] == 4.0 and c.stats.lost == 1
        servo.send(3)                                  # 3 arrives after 4: dropped
        servo.send(5)
        time.sleep(0.002)
        assert c.read().q[0] == 5.0 and c.stats.out_of_order == 1
        servo.send(6)
        servo.send(7)                                  # two waiting: 6 was overtaken
        time.sleep(0.002)
        assert c.read().q[0] == 7.0 and c.stats.late == 1
        c.write(np.zeros(4))
        assert servo.expect()["period"] == 7           # the command is for the state used
        assert c.fault is None and c.stats.states == 5   # 2, 4, 5, 6, 7
    finally:
        c.close()


def arrived(c) -> None:
    """Until a datagram the test sent waits at the client (on a loaded machine loopback
    delivery can lag the send): a precondition, not a timing."""
    assert select.select([c.sock], [], [], 10.0)[0], "the state never arrived"


def test_silence_is_link_lost_after_3_periods_and_no_torque_goes_out_after(servo):
    c = client_in_loop(servo)
    try:
        servo.send(2)
        arrived(c)
        assert c.read().q[0] == 2.0 and c.fault is None
        last = c._last_at                              # when state 2 came
        s = c.read()                                   # the servo says nothing more
        assert c.fault == "link lost: no state from the servo for 3 periods"
        assert time.monotonic() - last >= 0.0035       # it gave the 3 periods (+ half) first
        assert s.q[0] == 2.0                           # the last state, not invented data
        assert c.read().t == pytest.approx(s.t + 0.001)  # time goes on so the run can end
        assert servo.expect()["flags"] == P.PING      # it asked once, half a period late
        c.write(np.full(4, 0.5))
        cmd = servo.expect()
        assert cmd["flags"] == P.HOLD and cmd["command"] == (0.0,) * 4
    finally:
        c.close()


def test_a_stall_past_the_probe_still_pings_before_the_link_is_lost(servo):
    """This process sleeps through the PING's time and the deadline both (a loaded
    machine): the servo is still asked once before the link is declared lost."""
    c = client_in_loop(servo)
    real, late = c.clock, iter([0.0])
    c.clock = lambda: real() + next(late, 1.0)      # wakes from its wait a second late
    try:
        s = c.read()
        assert c.fault == "link lost: no state from the servo for 3 periods"
        assert s.q[0] == 1.0
        assert servo.expect()["flags"] == P.PING
    finally:
        c.close()


def test_a_stall_of_the_controller_itself_is_not_link_lost(servo):
    """The controller finds the socket empty, then its process stalls past the deadline
    while the servo's state comes in: that state is taken, the link is fine."""
    c = client_in_loop(servo)
    real = c.clock

    def stalled():
        servo.send(2)
        arrived(c)                        # while this process was away, the state came
        c.clock = real
        return real() + 1.0               # woke up long after the deadline
    try:
        c.clock = stalled
        assert c.read().q[0] == 2.0 and c.fault is None
    finally:
        c.close()


def test_servo_watchdog_and_limit_mismatch_fault_with_their_reason(servo):
    c = client_in_loop(servo)
    servo.send(2, flags=P.FAULT)
    c.read()
    assert c.fault.startswith("servo fault: its watchdog latched")
    c.close()
    c = client_in_loop(servo)
    servo.send(2, limit=(1.0, 1.0, 0.5, 1.0))
    c.read()
    assert "servo limits" in c.fault and "0.5" in c.fault
    c.close()
    # before the loop runs, a reply to an older HELLO (other limits) is no fault
    c = UdpServoClient(servo.addr, limit=(1.0,) * 4)
    c._send(c._zero, P.HELLO)
    servo.expect()
    servo.send(1, limit=(2.0,) * 4)
    assert c._wait_state(c.clock() + 1.0, idle=True) and c.fault is None
    c.close()


def test_an_unanswered_heartbeat_before_the_loop_is_link_lost_with_its_reason(servo):
    """Before the loop runs, a read asks the servo for its frozen state (HOLD, so it
    brakes): a servo that stays silent 0.2 s is a lost link, and the reason says so."""
    c = UdpServoClient(servo.addr, limit=(1.0,) * 4)
    try:
        c._send(c._zero, P.HELLO)
        servo.expect()
        servo.send(1)
        assert c._wait_state(c.clock() + 1.0, idle=True) and c.fault is None
        s = c.read()                           # the servo leaves this one unanswered
        assert servo.expect()["flags"] == P.HOLD
        assert c.fault == "link lost: no answer to a heartbeat"
        assert s.q[0] == 1.0                   # the last state, not invented data
    finally:
        c.close()


def test_the_servos_missed_periods_are_counted_once_each_and_reported(servo):
    """A state flagged MISSED (the servo ran its safe action that period) counts once; the
    link's report after a run names every count."""
    from chamfer.hardware.servo_link.client import format_link_stats

    c = client_in_loop(servo)
    try:
        servo.send(2, flags=P.MISSED)
        c.read()
        servo.send(3)
        c.read()
        assert c.stats.servo_missed == 1 and c.stats.states == 2   # counted from the loop's start
        d = c.stats.as_dict()
        d.update(lost=2, late=3, out_of_order=4, dropped=5, cmd_late=6, cmd_lost=7, cmd_ooo=8)
        text = format_link_stats(d)
        assert text.startswith("2 states; lost 2, late 3, out of order 4, dropped 5; servo: 1 periods")
        assert "commands late 6, lost 7, out of order 8; round trip p99" in text
    finally:
        c.close()


def test_a_servo_of_another_version_is_refused_at_connect(servo):
    c = UdpServoClient(servo.addr)
    try:
        c._send(c._zero, P.HELLO)
        servo.expect()
        servo.send(1, version=P.VERSION + 1)
        with pytest.raises(LinkError, match=f"speaks protocol version {P.VERSION + 1}; "
                                                  f"this controller speaks {P.VERSION}"):
            c._wait_state(c.clock() + 1.0, idle=True)
    finally:
        c.close()


def test_injected_drops_are_counted_apart(servo):
    c = client_in_loop(servo)
    c._drop = 0.5                      # as ?drop=0.5 would, from here on
    try:
        for k in range(2, 40):
            servo.send(k)
        time.sleep(0.01)
        c.read()
        assert 5 < c.stats.dropped < 33 and c.stats.out_of_order == 0
    finally:
        c.close()


# -- against the emulator, in its own process ----------------------------------------------

def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_emulator(*extra, compiled=True):
    """The emulator in its own process; ``compiled=False``: its plant's kernels as Python
    (``CHAMFER_JIT=0``, the same numbers), for tests of the link alone, where numba's
    import and cache load would be 0.7 s of the process's 2.1 s of CPU."""
    port = free_port()
    env = None if compiled else dict(os.environ, CHAMFER_JIT="0")
    p = subprocess.Popen([sys.executable, "-m", "chamfer.cli", "servo", str(TASK), "--port", str(port),
                          "--seconds", "30", "--json", *extra],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT, env=env)
    return p, f"udp://127.0.0.1:{port}"


def finish(p):
    try:
        out, err = p.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
    return out, err


def steady_session(link, cycles=200, attempts=5):
    """A client whose loop has run ``cycles`` periods in a row without a fault. On this
    shared 2-core machine a stall can fault the link first; then a new session is opened
    (HELLO: the servo resets its watchdog), at most ``attempts`` times."""
    old = None
    for _ in range(attempts):
        c = UdpServoClient.connect(link + "?rt=1", timeout=120.0)
        if old is not None:
            old.close()          # after the new HELLO: the servo ignores a stranger's BYE
        good = 0
        while good < cycles and c.fault is None:
            c.read()
            c.write(np.zeros(4))
            good += 1
        if c.fault is None:
            return c
        old = c
    pytest.fail(f"no steady session in {attempts} attempts: {old.fault}")


@pytest.mark.parametrize("how", ["kill", "stop"])
def test_a_killed_or_hung_emulator_faults_the_controller_within_3_periods(how):
    p, link = start_emulator("--rt", compiled=False)
    c = None
    try:
        c = steady_session(link)
        os.kill(p.pid, signal.SIGKILL if how == "kill" else signal.SIGSTOP)
        os.waitpid(p.pid, os.WUNTRACED if how == "stop" else 0)   # dead, or stopped, now
        seq_at_kill = c._last_seq
        cycles = 0
        while c.fault is None and cycles < 20:
            c.read()
            c.write(np.zeros(4))
            cycles += 1
        assert c.fault is not None and c.fault.startswith("link lost"), c.fault
        # killed: its host refuses the PING at once; stopped: 3 periods of silence
        assert ("connection refused" if how == "kill" else "for 3 periods") in c.fault
        # a state already on its way when the servo died counts as a cycle too
        assert cycles + (c._last_seq - seq_at_kill) <= 3
    finally:
        if c is not None:
            c.close()
        if how == "stop":
            os.kill(p.pid, signal.SIGKILL)
            os.waitpid(p.pid, 0)
        else:
            p.returncode = -9       # reaped above
        finish(p)


def test_a_short_loopback_run_is_the_in_process_run_when_no_period_is_missed():
    """Over the link the servo applies each command in the period it was computed for,
    as the in-process simulation does: with no missed period the run is the same run,
    to the last bit. The servo runs lockstep (a period ends when its command is in), so
    this checks protocol, servo rules and adapter over a real socket without depending
    on this shared machine's scheduling; keeping 1 kHz is bench/udp_link.py's question
    (a version of this test on the wall clock missed periods in 8 tries out of 8 in a
    full CI run). The servo's plant runs its kernels as Python, the reference's compiled:
    the same numbers, so the same run."""
    import json

    from chamfer.automata import load_task
    from chamfer.run import Run

    task = load_task(TASK)
    reference = Run(task, robot="adeptone", max_time=0.3).execute()
    p, link = start_emulator("--lockstep", compiled=False)
    # silent periods mean nothing without a clock: only a dead servo loses the link
    # the servo process loads its model first: on a loaded machine that outlasts 10 s
    run = Run(task, robot="adeptone", link=link + "?missed=1000&timeout=120", max_time=0.3)
    result = run.execute()
    servo = json.loads(finish(p)[0].splitlines()[-1])
    stats = run.robot.link_stats
    assert servo["applied"] + servo["missed"] + servo["holds"] + servo["braked"] == servo["periods"]
    assert servo["missed"] == 0 and servo["late"] == 0 and servo["out_of_order"] == 0
    assert result.fault is None and result.outcome == reference.outcome == "timeout"
    assert result.ticks == reference.ticks and result.sim_time == reference.sim_time
    assert result.final_pose == reference.final_pose
    assert stats["states"] == result.ticks - 1 and stats["lost"] == 0   # counted from the first command


def test_the_adeptone_servo_safe_action_holds_the_arm_where_zero_torque_drops_it():
    """The servo's own fallback (identified gravity through the identified actuator
    model, motor damping; a brake after a fault) on the real plant: 0.3 s of it keeps the
    quill within 0.1 mm, where 0.3 s of zero torque lets it fall tens of mm."""
    from chamfer.automata import load_task
    from chamfer.hardware.adeptone import ScaraKinematics
    from chamfer.hardware.servo_link.emulator import adeptone_servo
    from chamfer.run import task_world

    _, scene, start = task_world(load_task(TASK), 1)
    q0 = ScaraKinematics.from_model(scene.mj_model, scene.tool_site).inverse(start)
    drift = {}
    for mode in ("safe", "brake", "zero"):
        s = adeptone_servo(scene, q0, watchdog=10**6)
        s.idle = False                       # as after a first command
        if mode == "brake":
            s.faulted, s._brake_at = True, s._state.q.copy()
        psi0 = s._state.q.copy()
        for _ in range(300):
            if mode == "zero":
                s.plant.write(np.zeros(4))
                s._state = s.plant.read()
            else:
                s.step()
        drift[mode] = abs(s._state.q[2] - psi0[2])     # the nut: quill travel, m
    assert drift["safe"] < 1e-4 and drift["brake"] < 1e-4, drift
    assert drift["zero"] > 5e-3, drift
