"""The real-arm backend (002 ch. 4's Kortex low-level servoing) against the kortex_api stand-in: the calls it
makes, in order and content, on start, every cycle, and every way of stopping."""

import math
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from chamfer.hardware import kinova_kortex
from chamfer.hardware.kinova_kortex import (KortexArm, KortexError, KortexUnavailable,
                                            arm_for_link, make_kortex_arm)
from kortex_standin import (CURRENT, LOW_LEVEL_SERVOING, POSITION, SINGLE_LEVEL_SERVOING,
                            FakeClock, StandInArm)

from chamfer.telemetry import Telemetry

IDS = [1, 2, 3, 4, 5, 7]  # 002's client: the Gen3 Lite's actuator device ids


@pytest.fixture(autouse=True)
def sigterm_handler_is_given_back():
    before = signal.getsignal(signal.SIGTERM)
    yield
    assert signal.getsignal(signal.SIGTERM) is before, "SIGTERM handler left installed"


@pytest.fixture
def standin(monkeypatch):
    s = StandInArm(device_ids=IDS)
    s.install(monkeypatch)
    return s


def make(standin, **kw):
    kw.setdefault("stall_thread", False)
    return KortexArm("192.168.1.10", "admin", "secret", clock=standin.clock,
                     sleep=standin.clock.sleep, log=lambda *a: None, **kw)


def stop_calls(standin, since=0):
    return [c for c in standin.calls[since:] if c[0] != "BaseCyclic.Refresh"]


def assert_handed_back(standin, ids=IDS, since=0):
    """Every actuator in POSITION, then single-level servoing, then both sessions closed
    and both transports disconnected, in that order."""
    calls = stop_calls(standin, since)
    # the POSITION calls of start (before low-level servoing) are not the hand-back
    low = [i for i, c in enumerate(calls) if c[:2] == ("Base.SetServoingMode", LOW_LEVEL_SERVOING)]
    calls = calls[low[0] + 1:] if low else calls
    names = [c[0] for c in calls]
    positions = [c for c in calls if c[0] == "ActuatorConfig.SetControlMode" and c[1] == POSITION]
    assert sorted(c[2] for c in positions) == sorted(ids)
    i_servo = len(names) - 1 - names[::-1].index("Base.SetServoingMode")   # the last one
    assert calls[i_servo][1] == SINGLE_LEVEL_SERVOING
    assert max(i for i, c in enumerate(calls) if c in positions) < i_servo
    # quick timeouts while handing back, so a dead link does not hold the exit for minutes
    assert all(c[-1] <= 1000 for c in positions) and calls[i_servo][-1] <= 1000
    assert all(c[-1] <= 1000 for c in calls if c[0] == "SessionManager.CloseSession")
    tail = names[i_servo + 1:]
    assert tail == ["SessionManager.CloseSession", "SessionManager.CloseSession",
                    "UDPTransport.disconnect", "TCPTransport.disconnect"]
    assert standin.servoing == SINGLE_LEVEL_SERVOING
    assert all(m == POSITION for m in standin.mode.values())
    assert standin.sessions_open == 0
    assert not any(standin.connected.values())


def test_without_kortex_api_the_error_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "kortex_api", None)  # import kortex_api -> ImportError
    for build in (KortexArm, make_kortex_arm):
        with pytest.raises(KortexUnavailable) as e:
            build()
        msg = str(e.value)
        # a RuntimeError: what `chamfer run` turns into one line and exit 2 when a robot
        # factory refuses to build
        assert isinstance(e.value, RuntimeError)
        assert "\n" not in msg
        assert "kortex_api" in msg and "pip install" in msg and ".whl" in msg
        assert "artifactory.kinovaapps.com" in msg


def test_start_connects_logs_in_and_enters_current_mode_without_a_jump(standin):
    arm = make(standin)
    arm.start()
    names = standin.names()
    assert standin.calls[0] == ("TCPTransport.connect", "192.168.1.10", 10000)
    sessions = [c for c in standin.calls if c[0] == "SessionManager.CreateSession"]
    assert [s[1] for s in sessions] == ["tcp", "udp"]
    for s in sessions:
        assert s[2]["username"] == "admin" and s[2]["password"] == "secret"
        assert s[2]["session_inactivity_timeout"] > 0 and s[2]["connection_inactivity_timeout"] > 0
    assert ("UDPTransport.connect", "192.168.1.10", 10001) in standin.calls
    # ids found from the device list (sorted by order, interconnect left out)
    assert arm.device_ids == IDS
    i_feedback = names.index("BaseCyclic.RefreshFeedback")
    i_low = names.index("Base.SetServoingMode")
    assert standin.calls[i_low][1] == LOW_LEVEL_SERVOING
    assert i_feedback < i_low
    modes = [(i, c) for i, c in enumerate(standin.calls) if c[0] == "ActuatorConfig.SetControlMode"]
    # as 002's client: every actuator to POSITION while still single-level, then low level,
    # then one by one to CURRENT
    before = [(i, c) for i, c in modes if i < i_low]
    assert [c[1] for _, c in before] == [POSITION] * 6 and [c[2] for _, c in before] == IDS
    modes = [(i, c) for i, c in modes if i > i_low]
    assert [c[1] for _, c in modes] == [CURRENT] * 6
    assert [c[2] for _, c in modes] == IDS
    for i, _ in modes:          # a fresh measurement and a frame right before every switch
        assert i > i_low
        assert [x[0] for x in standin.calls[i - 2:i]] == ["BaseCyclic.RefreshFeedback",
                                                          "BaseCyclic.Refresh"]
    # the first frame is the measurement: position (degrees as reported) and current
    first = standin.frames[0]["actuators"]
    assert [a["position"] for a in first] == pytest.approx([350.0, 15.0, 80.0, 300.0, 2.0, 179.0])
    assert [a["current_motor"] for a in first] == pytest.approx(standin.hold_current)
    assert all(a["flags"] == 1 for a in first)
    assert all(a["command_id"] == 0 for a in first)   # 002's client never set it
    assert standin.jumps == []
    assert all(standin.mode[d] == CURRENT for d in IDS)
    # the sessions' keep-alive reports a silent arm to us
    for callback in standin.session_timeout_callbacks:
        callback()
    assert arm.stats.session_timeouts == 2
    arm.stop()


def test_each_cycle_sends_the_currents_with_the_next_frame_id(standin):
    arm = make(standin)
    arm.start()
    fb = arm.read()
    assert fb.q == pytest.approx(np.radians([-10.0, 15.0, 80.0, -60.0, 2.0, 179.0]))
    n0 = len(standin.frames)
    currents = [np.array([0.1, -0.2, 0.05, 0.0, 0.3, -0.1]) * (1 + 0.1 * k) + standin.hold_current
                for k in range(20)]
    for c in currents:
        before = arm.read()
        arm.write(c)
        frame = standin.frames[-1]
        assert [a["current_motor"] for a in frame["actuators"]] == pytest.approx(c)
        # position and velocity commands are what the actuator last reported (degrees,
        # degrees per second): 002's client copies both from the feedback every cycle
        assert np.radians([a["position"] for a in frame["actuators"]]) == pytest.approx(
            np.mod(before.q, 2 * np.pi))
        assert np.radians([a["velocity"] for a in frame["actuators"]]) == pytest.approx(before.dq)
        assert frame["timeout_ms"] == 3
    ids = [f["frame_id"] for f in standin.frames]
    assert ids == list(range(1, len(ids) + 1))
    for f in standin.frames:
        assert all(a["command_id"] == 0 for a in f["actuators"])
    assert len(standin.frames) - n0 == 20
    fb = arm.read()
    assert fb.current == pytest.approx(currents[-1])
    assert fb.dq == pytest.approx(np.radians(standin.velocity))
    assert standin.jumps == []
    assert arm.stats.cycles == 20 and arm.stats.missed_in_a_row == 0
    arm.stop()


def test_frame_id_wraps_at_65535(standin):
    arm = make(standin)
    arm.start()
    arm.command.frame_id = 65534
    arm.write(np.zeros(6))
    arm.write(np.zeros(6))
    assert [f["frame_id"] for f in standin.frames[-2:]] == [65535, 0]
    arm.stop()


def test_positions_fold_into_plus_minus_180_degrees_reading_by_reading(standin):
    """Kortex reports [0, 360); every reading folds on its own into (-180, 180], where
    the Gen3 Lite's joint ranges lie (002's client folds at the range's top), so a lost or
    late frame cannot shift a joint by a turn."""
    arm = make(standin)
    arm.start()
    # joint 1 starts at 350 deg (-10): drive it across 0 and back
    q = [arm.read().q.copy()]
    hold = np.array(standin.hold_current)
    for k in range(60):
        c = hold.copy()
        c[0] += 5.0 if k < 30 else -5.0     # 200 deg/s/A: 1 deg per cycle
        arm.write(c)
        q.append(arm.read().q.copy())
    q = np.array(q)
    assert np.max(np.abs(np.diff(q[:, 0]))) < math.radians(1.5)           # across 0: no jump
    assert q[30, 0] == pytest.approx(math.radians(-10 + 30), abs=1e-9)
    assert q[-1, 0] == pytest.approx(math.radians(-10), abs=1e-9)
    # a reading out of every joint's range folds, whatever came before
    standin.position[5] = 190.0
    arm.write(hold)
    assert arm.read().q[5] == pytest.approx(math.radians(-170.0), abs=1e-9)
    arm.stop()


def test_an_actuator_fault_bit_faults_the_arm_on_the_cycle_it_arrives(standin):
    arm = make(standin)
    arm.start()
    arm.write(np.array(standin.hold_current))
    assert not arm.faulted
    standin.fault_bank_a[2] = 0x4
    n = len(standin.frames)
    arm.write(np.array(standin.hold_current))          # the frame whose feedback has it
    assert arm.faulted and "actuator 3 (device 3)" in arm.fault_reason and "0x4" in arm.fault_reason
    assert np.all(np.isnan(arm.read().q))
    frames = len(standin.frames)
    arm.write(np.array(standin.hold_current))          # nothing more is sent
    assert len(standin.frames) == frames and frames > n
    assert_handed_back(standin)


def test_an_arm_in_fault_is_refused_before_low_level(standin):
    standin.fault_bank_a[5] = 0x1
    arm = make(standin)
    with pytest.raises(KortexError, match="actuator 6 .* fault bank A 0x1.*clear"):
        arm.start()
    assert LOW_LEVEL_SERVOING not in [c[1] for c in standin.calls if c[0] == "Base.SetServoingMode"]
    assert standin.sessions_open == 0


def test_stop_hands_the_arm_back_and_is_idempotent(standin):
    arm = make(standin)
    arm.start()
    for _ in range(5):
        arm.write(np.array(standin.hold_current) - 0.2)    # all turning at 40 deg/s
    mark = len(standin.calls)
    arm.stop()
    assert_handed_back(standin, since=mark)
    # each actuator leaves current mode right after a fresh measurement and a frame
    # commanding exactly it
    for i, c in enumerate(standin.calls):
        if c[0] == "ActuatorConfig.SetControlMode" and i >= mark:
            assert [x[0] for x in standin.calls[i - 2:i]] == ["BaseCyclic.RefreshFeedback",
                                                              "BaseCyclic.Refresh"]
    assert standin.jumps == []
    n = len(standin.calls)
    arm.stop()
    arm.stop()
    arm.write(np.zeros(6))            # nothing goes to an arm handed back
    assert len(standin.calls) == n


def test_an_exception_in_the_loop_hands_the_arm_back(standin):
    with pytest.raises(RuntimeError, match="controller bug"):
        with make(standin) as arm:
            for k in range(10):
                arm.write(np.zeros(6))
                if k == 3:
                    raise RuntimeError("controller bug")
    assert_handed_back(standin)


def test_ctrl_c_inside_refresh_hands_the_arm_back(standin):
    arm = make(standin)
    arm.start()
    standin.interrupt_at = len(standin.frames) + 4
    with pytest.raises(KeyboardInterrupt):
        for _ in range(10):
            arm.write(np.zeros(6))
    assert_handed_back(standin)


def test_sigterm_hands_the_arm_back_and_restores_the_handler(standin):
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        pytest.skip("SIGTERM already handled in this process")
    arm = make(standin)
    arm.start()
    assert signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
    standin.sigterm_at = len(standin.frames) + 3
    with pytest.raises(SystemExit) as e:
        for _ in range(10):
            arm.write(np.zeros(6))
            time.sleep(0)        # where Python runs signal handlers at the latest
    assert e.value.code == 128 + signal.SIGTERM
    assert_handed_back(standin)
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_ctrl_c_during_start_hands_back_what_was_switched(standin):
    # interrupt the frame sent before the third actuator's switch to CURRENT
    standin.interrupt_at = 3
    with pytest.raises(KeyboardInterrupt):
        make(standin).start()
    switched = [c[2] for c in standin.calls
                if c[0] == "ActuatorConfig.SetControlMode" and c[1] == CURRENT]
    assert switched == IDS[:2]
    assert_handed_back(standin, ids=IDS[:2])


def test_watchdog_faults_after_max_missed_refresh_errors(standin):
    arm = make(standin, max_missed=5)
    arm.start()
    base = standin._refreshes
    # four errors in a row are survived; the counter resets on a good frame
    standin.refresh_errors = set(range(base + 2, base + 6))
    for _ in range(8):
        arm.write(np.zeros(6))
    assert not arm.faulted
    assert arm.stats.refresh_errors == 4 and arm.stats.max_missed_in_a_row == 4
    assert arm.stats.missed_in_a_row == 0
    # five in a row fault and stop
    base = standin._refreshes
    standin.refresh_errors = set(range(base, base + 100))
    for _ in range(5):
        arm.write(np.zeros(6))
    assert arm.faulted and "5 cycles in a row" in arm.fault_reason
    assert arm.stats.refresh_errors == 9
    assert_handed_back(standin)
    n = len(standin.calls)
    arm.write(np.zeros(6))
    assert len(standin.calls) == n
    fb = arm.read()
    assert not np.isfinite(fb.q).any() and not np.isfinite(fb.current).any()
    # time goes on a period per read, so the run loop's fault hold ends
    t = [arm.read().t for _ in range(3)]
    assert np.diff([fb.t] + t) == pytest.approx([0.001] * 3)


def test_watchdog_faults_on_late_cycles(standin):
    arm = make(standin, max_missed=3)
    arm.start()
    base = standin._refreshes
    standin.late = {base + k: 0.004 for k in range(2, 5)}   # 4 ms round trips at 1 kHz
    for _ in range(6):
        arm.write(np.zeros(6))
    assert arm.stats.late == 3 and arm.stats.refresh_errors == 0
    assert arm.faulted and "missed" in arm.fault_reason
    assert_handed_back(standin)


def test_cycles_are_paced_to_the_period(standin):
    arm = make(standin)
    arm.start()
    t = []
    for _ in range(50):
        arm.write(np.zeros(6))
        t.append(standin.clock.t)
    period = np.diff(t)
    assert period == pytest.approx(np.full(49, 0.001), abs=5e-5)
    assert arm.stats.late == 0
    arm.stop()


def test_non_finite_current_faults_without_sending_it(standin):
    arm = make(standin)
    arm.start()
    arm.write(np.zeros(6))
    n = len(standin.frames)
    arm.write(np.array([0.0, np.nan, 0, 0, 0, 0]))
    # only stop()'s frames went out, one per actuator before its switch to POSITION,
    # with the currents measured (what the last good write drove: 0 A), never the NaN
    assert len(standin.frames) == n + 6
    assert [a["current_motor"] for a in standin.frames[n]["actuators"]] == [0.0] * 6
    assert all(np.isfinite(a["current_motor"]) for f in standin.frames for a in f["actuators"])
    assert arm.faulted and "finite" in arm.fault_reason
    assert_handed_back(standin)


def test_max_current_clips_the_command(standin):
    arm = make(standin, max_current=[1.0, 1.0, 1.0, 0.5, 0.5, 0.5])
    arm.start()
    arm.write(np.array([3.0, -3.0, 0.2, 0.9, -0.9, 0.1]))
    sent = [a["current_motor"] for a in standin.frames[-1]["actuators"]]
    assert sent == pytest.approx([1.0, -1.0, 0.2, 0.5, -0.5, 0.1])
    arm.stop()


def test_a_stalled_controller_is_caught_by_the_watchdog_thread(monkeypatch):
    # real time here: a background thread must notice that no write came
    clock = type("RealClock", (), {"__call__": lambda self: time.monotonic(),
                                   "sleep": lambda self, s: None})()
    standin = StandInArm(device_ids=IDS, clock=clock)
    standin.install(monkeypatch)
    # 200 periods (0.2 s) without a write: wide enough that a loaded host's pause between
    # the five writes below is not taken for a stall, short beside the 2 s wait for one
    arm = KortexArm(clock=time.monotonic, sleep=time.sleep, stall_thread=True, max_missed=200,
                    startup_timeout=0.05, log=lambda *a: None)
    arm.start()
    for _ in range(5):
        arm.write(np.zeros(6))
    assert not arm.faulted
    deadline = time.monotonic() + 2.0
    while not arm.faulted and time.monotonic() < deadline:
        time.sleep(0.01)
    assert arm.faulted and "stalled" in arm.fault_reason and arm.stats.stalls == 1
    assert_handed_back(standin)
    n = len(standin.calls)
    arm.stop()          # the adapter's close(): nothing more is sent
    assert len(standin.calls) == n


def test_no_first_write_within_the_startup_timeout_faults(monkeypatch):
    clock = type("RealClock", (), {"__call__": lambda self: time.monotonic(),
                                   "sleep": lambda self, s: None})()
    standin = StandInArm(device_ids=IDS, clock=clock)
    standin.install(monkeypatch)
    arm = KortexArm(stall_thread=True, startup_timeout=0.05, log=lambda *a: None)
    arm.start()
    deadline = time.monotonic() + 2.0
    while not arm.faulted and time.monotonic() < deadline:
        time.sleep(0.01)
    assert arm.faulted and "stalled" in arm.fault_reason
    assert_handed_back(standin)
    arm.stop()


def test_wrong_actuator_count_is_refused_before_low_level(standin):
    with pytest.raises(KortexError, match="expected 7 actuators"):
        make(standin, n=7).start()
    assert "Base.SetServoingMode" not in standin.names()
    assert standin.sessions_open == 0 and not any(standin.connected.values())


def test_stop_goes_on_when_a_step_fails(standin):
    arm = make(standin)
    arm.start()
    arm.write(np.zeros(6))
    standin.fail["Base.SetServoingMode"] = TimeoutError("no answer")
    arm.stop()
    assert standin.names().count("Base.SetServoingMode") == 1 + 2   # enter, then 2 tries
    assert any("SetServoingMode" in e for e in arm.stop_errors)
    assert standin.sessions_open == 0 and not any(standin.connected.values())
    assert all(m == POSITION for m in standin.mode.values())


def test_device_ids_can_be_given(standin):
    arm = make(standin, device_ids=IDS)
    arm.start()
    assert "DeviceManager.ReadAllDevices" not in standin.names()
    arm.stop()


def test_stop_is_registered_with_atexit(standin, monkeypatch):
    registered, unregistered = [], []
    monkeypatch.setattr(kinova_kortex.atexit, "register", registered.append)
    monkeypatch.setattr(kinova_kortex.atexit, "unregister", unregistered.append)
    arm = make(standin)
    arm.start()
    assert registered == [arm.stop]
    registered[0]()                    # what the interpreter does at exit
    assert_handed_back(standin)
    assert unregistered == [arm.stop]


def test_the_factory_takes_the_login_from_the_environment(standin, monkeypatch):
    monkeypatch.setenv("CHAMFER_KINOVA_IP", "10.0.0.7")
    monkeypatch.setenv("CHAMFER_KINOVA_USER", "op")
    monkeypatch.setenv("CHAMFER_KINOVA_PASSWORD", "pw")
    arm = make_kortex_arm(clock=standin.clock, sleep=standin.clock.sleep, stall_thread=False,
                          log=lambda *a: None)
    arm.start()
    assert standin.calls[0] == ("TCPTransport.connect", "10.0.0.7", 10000)
    session = next(c for c in standin.calls if c[0] == "SessionManager.CreateSession")
    assert (session[2]["username"], session[2]["password"]) == ("op", "pw")
    arm.stop()


def test_without_a_login_the_arm_is_asked_with_kinovas_factory_one(standin):
    arm = KortexArm(clock=standin.clock, sleep=standin.clock.sleep, log=lambda *a: None,
                    stall_thread=False)
    arm.start()
    try:
        session = next(c for c in standin.calls if c[0] == "SessionManager.CreateSession")
        assert (session[2]["username"], session[2]["password"]) == ("admin", "admin")
    finally:
        arm.stop()


def test_sigterm_after_a_stop_from_another_thread_does_the_default(standin, monkeypatch):
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        pytest.skip("SIGTERM already handled in this process")
    arm = make(standin)
    arm.start()
    t = threading.Thread(target=arm.stop)   # as the watchdog thread does
    t.start()
    t.join()
    assert_handed_back(standin)
    handler = signal.getsignal(signal.SIGTERM)
    assert handler is not signal.SIG_DFL      # only the main thread may put it back
    kills = []
    monkeypatch.setattr(kinova_kortex.os, "kill", lambda pid, sig: kills.append(sig))
    handler(signal.SIGTERM, None)            # no SystemExit: the arm is not ours any more
    assert kills == [signal.SIGTERM]
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_stop_leaves_a_sigterm_handler_installed_over_ours_in_force(standin, monkeypatch):
    """A run's stop handling installs its handler over the arm's around the loop, and the
    arm is stopped inside it: stop() must not put the default back under the run's feet
    (a SIGTERM while the files are finished would kill the process half way)."""
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        pytest.skip("SIGTERM already handled in this process")
    arm = make(standin)
    arm.connect()
    ours = signal.getsignal(signal.SIGTERM)
    assert ours is not signal.SIG_DFL

    def runs(signum, frame):
        pass
    signal.signal(signal.SIGTERM, runs)            # the run's, over ours
    try:
        arm.stop()
        assert signal.getsignal(signal.SIGTERM) is runs
    finally:
        signal.signal(signal.SIGTERM, ours)        # the run's handling ends: ours back
    kills = []
    monkeypatch.setattr(kinova_kortex.os, "kill", lambda pid, sig: kills.append(sig))
    ours(signal.SIGTERM, None)                     # no SystemExit: the arm is not ours any more
    assert kills == [signal.SIGTERM]
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL


def test_a_link_names_the_arm(standin, monkeypatch):
    monkeypatch.setenv("CHAMFER_KINOVA_PASSWORD", "pw")
    arm = arm_for_link("kortex://op@10.0.0.9", clock=standin.clock, sleep=standin.clock.sleep,
                       stall_thread=False, log=lambda *a: None)
    assert (arm.ip, arm.username, arm.password) == ("10.0.0.9", "op", "pw")
    for bad in ("udp://127.0.0.1:5000", "kortex://10.0.0.9:10000", "kortex://"):
        with pytest.raises(ValueError, match="expected kortex://"):
            arm_for_link(bad)


def test_an_unreachable_arm_is_one_line_and_nothing_is_left_open(standin):
    standin.fail["UDPTransport.connect"] = ConnectionRefusedError("[Errno 111]\nrefused")
    arm = make(standin)
    with pytest.raises(KortexError) as e:
        arm.start()
    assert isinstance(e.value, RuntimeError) and "\n" not in str(e.value)
    assert "cannot connect to the Kinova at 192.168.1.10" in str(e.value)
    assert standin.sessions_open == 0 and not any(standin.connected.values())
    assert "Base.SetServoingMode" not in standin.names()


def test_a_refused_mode_change_is_one_line_and_hands_back(standin):
    from kortex_standin import KServerException
    standin.fail["ActuatorConfig.SetControlMode"] = KServerException("WRONG_SERVOING_MODE")
    with pytest.raises(KortexError, match="refused low-level current mode"):
        make(standin).start()
    assert standin.servoing == SINGLE_LEVEL_SERVOING and standin.sessions_open == 0


def mode_calls(standin):
    return [c for c in standin.calls if c[0] in ("ActuatorConfig.SetControlMode", "Base.SetServoingMode")]


def test_connect_reaches_and_checks_the_arm_without_commanding_it(standin):
    arm = make(standin)
    arm.connect()
    assert standin.sessions_open == 2 and arm.device_ids == IDS
    assert "BaseCyclic.RefreshFeedback" in standin.names()
    assert mode_calls(standin) == []
    assert standin.servoing == SINGLE_LEVEL_SERVOING
    assert np.all(np.isnan(arm.read().q))          # nothing to read before current mode
    with pytest.raises(KortexError, match="before start"):
        arm.write(np.zeros(6))
    assert "BaseCyclic.Refresh" not in standin.names()
    arm.stop()                                     # close() without start(): sessions closed
    assert [c[0] for c in stop_calls(standin)[-4:]] == [
        "SessionManager.CloseSession", "SessionManager.CloseSession",
        "UDPTransport.disconnect", "TCPTransport.disconnect"]
    assert standin.sessions_open == 0 and not any(standin.connected.values())
    assert mode_calls(standin) == []
    with pytest.raises(KortexError, match="after stop"):
        arm.start()


def test_a_wrong_or_faulted_arm_is_refused_at_connect(standin):
    with pytest.raises(KortexError, match="expected 7 actuators"):
        make(standin, n=7).connect()
    standin.fault_bank_a[1] = 0x2
    with pytest.raises(KortexError, match="actuator 2 .* fault bank A 0x2.*clear"):
        make(standin).connect()
    assert mode_calls(standin) == []
    assert standin.sessions_open == 0 and not any(standin.connected.values())


def test_start_after_connect_measures_again_and_refuses_a_fault_since(standin):
    arm = make(standin)
    arm.connect()
    standin.fault_bank_a[3] = 0x8                  # tripped while the run was being built
    with pytest.raises(KortexError, match="actuator 4 .* 0x8"):
        arm.start()
    assert arm.faulted and np.all(np.isnan(arm.read().q))
    assert LOW_LEVEL_SERVOING not in [c[1] for c in standin.calls if c[0] == "Base.SetServoingMode"]
    assert standin.sessions_open == 0


# -- under a run: the arm enters current mode as the loop begins -------------------------

TASK = Path(__file__).parent.parent / "tasks" / "peg_in_hole.yaml"


class SlowSink(Telemetry):
    """A sink whose set-up outlasts the arm's start-up timeout (a recording's scene, a
    viewer spawned), noting what the arm was doing meanwhile."""

    def __init__(self, standin, seconds):
        self.standin, self.seconds, self.seen = standin, seconds, None

    def open(self, info, sim=None):
        s = self.standin
        self.seen = (s.servoing, sorted(set(s.mode.values())), s.sessions_open)
        s.clock.sleep(self.seconds)     # the arm's clock: the stall watchdog reads it
        time.sleep(0.1)                 # and the watchdog thread its turn (it looks every 5 ms)


_START_DEG = []


def task_start_deg() -> np.ndarray:
    """Where the simulated Kinova starts the peg-in-hole (deg, folded as read)."""
    from chamfer.automata import load_task
    from chamfer.run import Run

    if not _START_DEG:
        sim = Run(load_task(TASK), robot="kinova", max_time=0.01)
        _START_DEG.append(np.degrees(sim.robot.read().q))
        sim.robot.close()
    return _START_DEG[0].copy()


def kinova_run(standin, monkeypatch, telemetry, max_time=0.03, off_deg=(0.0,) * 6,
               link="kortex://192.168.1.10", execute=True):
    """A run of the peg-in-hole on the Kinova over ``kortex://`` with the stand-in arm at
    the task's start pose (``off_deg`` from it), on its simulated clock (so no cycle is
    late on a loaded host); as under `chamfer run`, a SIGTERM handler of the command's is
    in force throughout."""
    from chamfer.automata import load_task
    from chamfer.run import Run

    standin.position = [float(d) % 360.0 for d in task_start_deg() + off_deg]
    real = kinova_kortex.arm_for_link
    monkeypatch.setattr(kinova_kortex, "arm_for_link", lambda link, **kw: real(
        link, clock=standin.clock, sleep=standin.clock.sleep, log=lambda *a: None, **kw))
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: None)
    try:
        run = Run(load_task(TASK), robot="kinova", link=link, max_time=max_time,
                  telemetry=telemetry)
        return run, run.execute() if execute else None
    finally:
        signal.signal(signal.SIGTERM, previous)


def test_a_set_up_longer_than_the_startup_timeout_no_longer_faults_the_arm(monkeypatch):
    standin = StandInArm(device_ids=IDS, deg_per_s_per_amp=0.0)   # the arm holds still
    standin.install(monkeypatch)
    sink = SlowSink(standin, 0.8)
    run, result = kinova_run(standin, monkeypatch, sink)
    arm = run.robot.arm
    assert arm.startup_timeout < sink.seconds
    assert arm.stats.stalls == 0 and not arm.faulted, arm.fault_reason
    # while the sinks were set up the arm was reached, logged in, and still held itself
    assert sink.seen == (SINGLE_LEVEL_SERVOING, [POSITION], 2)
    assert result.fault is None and result.outcome == "timeout"
    assert arm.stats.cycles == result.ticks
    assert_handed_back(standin)


def test_an_arm_refusing_current_mode_as_the_loop_begins_faults_the_run_in_one_line(monkeypatch):
    from kortex_standin import KServerException

    standin = StandInArm(device_ids=IDS, deg_per_s_per_amp=0.0)
    standin.install(monkeypatch)

    class Refusing(Telemetry):
        def open(self, info, sim=None):       # the run is built: the arm was reached
            standin.fail["Base.SetServoingMode"] = KServerException("WRONG_SERVOING_MODE")

    run, result = kinova_run(standin, monkeypatch, Refusing())
    assert result.outcome == "fault"
    assert "refused low-level current mode" in result.fault and "\n" not in result.fault
    assert "BaseCyclic.Refresh" not in standin.names()   # no current ever commanded
    assert standin.sessions_open == 0 and not any(standin.connected.values())


# -- the start pose: an arm standing elsewhere is refused before current mode ----------

def test_an_arm_at_the_start_pose_within_the_tolerance_runs(monkeypatch):
    standin = StandInArm(device_ids=IDS, deg_per_s_per_amp=0.0)
    standin.install(monkeypatch)
    run, result = kinova_run(standin, monkeypatch, Telemetry(), off_deg=(0, 0, 4.0, 0, 0, 0))
    assert run.robot.arm.start_q == pytest.approx(np.radians(task_start_deg()))
    assert result.fault is None and result.outcome == "timeout"
    assert CURRENT in [c[1] for c in mode_calls(standin)]
    assert_handed_back(standin)


def test_an_arm_off_its_start_pose_is_refused_while_the_run_is_built(monkeypatch):
    standin = StandInArm(device_ids=IDS, deg_per_s_per_amp=0.0)
    standin.install(monkeypatch)
    with pytest.raises(KortexError) as e:
        kinova_run(standin, monkeypatch, Telemetry(), off_deg=(0, 0, 2.0, 0, -10.0, 0),
                   execute=False)
    msg = str(e.value)
    assert "\n" not in msg
    assert "not at the task's start pose: joint 5 is 10.0 deg from it" in msg
    assert "tolerance 5.0 deg" in msg and "start_tolerance" in msg
    assert "move the arm to (" in msg and "Web App" in msg
    assert mode_calls(standin) == []                 # never switched, not even to POSITION
    assert "BaseCyclic.Refresh" not in standin.names()
    assert standin.sessions_open == 0 and not any(standin.connected.values())


def test_the_links_start_tolerance_is_honoured(standin, monkeypatch):
    start = np.array([-10.0, 15.0, 80.0, -60.0, 2.0, 179.0])    # the stand-in's, folded
    kw = dict(clock=standin.clock, sleep=standin.clock.sleep, stall_thread=False,
              log=lambda *a: None)
    near = start + [0, 4.0, 0, 0, 0, 0]
    with pytest.raises(KortexError, match="joint 2 is 4.0 deg .*tolerance 3.0 deg"):
        arm_for_link("kortex://admin@10.0.0.9?start_tolerance=3deg", start_q=np.radians(near),
                     **kw).connect()
    arm = arm_for_link("kortex://admin@10.0.0.9", start_q=np.radians(near), **kw)
    assert arm.start_tolerance == pytest.approx(math.radians(5.0))   # the default
    arm.connect()
    arm.stop()
    far = start + [0, 0, 0, 0, 10.0, 0]
    arm = arm_for_link("kortex://admin@10.0.0.9?start_tolerance=0.2rad", start_q=np.radians(far),
                       **kw)
    assert arm.start_tolerance == pytest.approx(0.2)
    arm.connect()
    arm.stop()
    # a turn apart is the same place: 350 deg as Kortex reports it is -10 deg
    same = start + [360.0, 0, 0, -360.0, 0, 0]
    arm = arm_for_link("kortex://10.0.0.9", start_q=np.radians(same), **kw)
    arm.connect()
    arm.stop()
    assert mode_calls(standin) == []


def test_an_arm_moved_off_the_start_pose_after_connect_is_refused_at_start(standin):
    arm = make(standin, start_q=np.radians([-10.0, 15.0, 80.0, -60.0, 2.0, 179.0]))
    arm.connect()
    standin.position[0] = 10.0                     # jogged while the run was being built
    with pytest.raises(KortexError, match="joint 1 is 20.0 deg"):
        arm.start()
    assert arm.faulted and mode_calls(standin) == []
    assert standin.sessions_open == 0
    standin.position[0] = 350.0
    standin.position[2] = float("nan")             # no reading is no start pose
    with pytest.raises(KortexError, match="joint 3 is nan deg"):
        make(standin, start_q=np.radians([-10.0, 15.0, 80.0, -60.0, 2.0, 179.0])).connect()
    assert mode_calls(standin) == []


@pytest.mark.parametrize("query, says", [
    ("start_tolerance=3mm", "expects rad"), ("start_tolerance=-1deg", "must be positive"),
    ("start_tolerance=0", "must be positive"), ("start_tolerance=abc", "expected a value"),
    ("start_tolerance=nan%20deg", "finite"), ("start_tolerance=3deg&start_tolerance=4deg", "twice"),
    ("startup_timeout=0s", "must be positive"), ("startup_timeout=2m", "expects s"),
    ("max_current=2mm", "expects a plain number"), ("max_current=-1", "must be positive"),
    ("tolerance=3deg", "one of start_tolerance"), ("start_tolerance", "NAME=VALUE"),
    ("=3deg", "NAME=VALUE")])
def test_a_bad_link_setting_is_one_line(standin, query, says):
    link = f"kortex://10.0.0.9?{query}"
    with pytest.raises(ValueError) as e:
        arm_for_link(link, start_q=np.zeros(6))
    assert "\n" not in str(e.value) and str(e.value).startswith(f"link {link!r}")
    assert says in str(e.value)
    assert standin.calls == []


def test_chamfer_run_refuses_an_arm_off_its_start_pose_in_one_line(standin, tmp_path):
    from cli_helpers import chamfer

    # the stand-in stands at (350, 15, 80, 300, 2, 179) deg, far from the task's start
    r = chamfer("run", TASK, "--robot", "kinova", "--link", "kortex://192.168.1.10",
                "--log", tmp_path / "run.jsonl", "--max-time", "0.05")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert "not at the task's start pose" in lines[0] and "tolerance 5.0 deg" in lines[0]
    assert mode_calls(standin) == []
    assert standin.sessions_open == 0


def test_the_link_sets_the_startup_timeout_and_the_current_clip(standin):
    arm = arm_for_link("kortex://10.0.0.9?startup_timeout=1500ms&max_current=2",
                       clock=standin.clock, sleep=standin.clock.sleep, stall_thread=False,
                       log=lambda *a: None)
    assert arm.startup_timeout == pytest.approx(1.5)
    arm.start()
    arm.write(np.full(6, 5.0))
    assert [a["current_motor"] for a in standin.frames[-1]["actuators"]] == pytest.approx([2.0] * 6)
    arm.stop()
    assert arm_for_link("kortex://10.0.0.9", stall_thread=False).max_current is None
