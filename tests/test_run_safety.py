"""Run-time safety: the signal stage, the command guard, the supervisor's raw checks, and
whole runs with a bad reading, a bad value or a signal to stop: nothing non-finite reaches
a motor, a fault says why, and the logs end complete."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from chamfer.automata import load_task, load_task_text
from chamfer.automata.schema import Injection
from chamfer.guard import CommandGuard
from chamfer.run import Run
from chamfer.safety import SafetySupervisor
from chamfer.signal_stage import SignalStage
from chamfer.telemetry import EventLogSink

ROOT = Path(__file__).parent.parent
TASK = ROOT / "tasks" / "peg_in_hole.yaml"
AXES = ("x", "y", "z", "rz")


def strict(line: str):
    """json.loads refusing NaN and Infinity, as a strict parser would."""
    def refuse(c):
        raise ValueError(f"not JSON: {c}")
    return json.loads(line, parse_constant=refuse)


# ------------------------------------------------------------------ the signal stage
def test_the_stage_rotates_filters_and_names_the_wrench():
    yaw = math.pi / 2
    R = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    R6t = np.zeros((6, 6))
    R6t[:3, :3] = R6t[3:, 3:] = R.T
    st = SignalStage(AXES, rotation=R6t, cutoff=50.0, dt=1e-3)
    pose, vel = np.array([0.01, 0.02, 0.03, 0.4]), np.zeros(4)
    s = st.start(0.0, pose, vel, [1.0, 0, 0, 0, 0, 0])
    assert s["fy"] == pytest.approx(-1.0) and s["fx"] == pytest.approx(0.0, abs=1e-12)  # world x = task -y
    assert (s["x"], s["rz"], s["ax"], s["arz"]) == (0.01, 0.4, 0.01, 0.4)  # the attractor starts at the tool
    s = st.update(0.001, pose, vel, [0, 0, 10.0, 0, 0, 0])
    alpha = 1 - math.exp(-2 * math.pi * 50 * 1e-3)
    assert s["fz"] == pytest.approx(alpha * 10.0) and s["f_norm"] == pytest.approx(math.hypot(alpha * 10, 1 - alpha))
    assert st.raw[2] == 10.0  # the raw reading of the tick, for the supervisor


def test_a_non_finite_reading_never_enters_the_filter():
    st = SignalStage(AXES, cutoff=50.0, dt=1e-3)
    st.start(0.0, np.zeros(4), np.zeros(4), [0, 0, 5.0, 0, 0, 0])
    before = st.wrench.copy()
    for bad in (math.nan, math.inf):
        s = st.update(0.001, np.zeros(4), np.zeros(4), [0, 0, 5.0, 0, 0, bad])
        assert np.array_equal(st.wrench, before) and math.isfinite(s["tz"])
        assert not math.isfinite(st.raw[5])
    st.update(0.002, np.zeros(4), np.zeros(4), [0, 0, 5.0, 0, 0, 0])
    assert np.isfinite(st.wrench).all()


def test_injected_faults_reach_the_signals_not_the_peak():
    st = SignalStage(AXES, cutoff=50.0, dt=1e-3, inject=[Injection(0.001, 0.0, "fz", add=600.0)])
    st.start(0.0, np.zeros(4), np.zeros(4), np.zeros(6))
    st.update(0.001, np.zeros(4), np.zeros(4), [0, 0, 2.0, 0, 0, 0])
    assert st.raw[2] == 602.0 and st.signals["fz"] > 100.0
    assert st.peak < 3.0  # the part felt 2 N


def test_the_wrists_room_is_its_joint_room_over_its_yaw_rate():
    J = np.zeros((4, 4))
    J[0, 0] = J[1, 1] = J[2, 2] = 1.0   # j1-j3 carry the tool
    J[3, 0], J[3, 3] = 0.5, -2.0        # j1 turns it a little, j4 (the wrist) fast, backwards
    st = SignalStage(AXES, joint_limits=(-np.ones(4), np.ones(4)))
    q = np.array([0.0, 0.0, 0.0, 0.5])
    s = st.start(0.0, np.zeros(4), np.zeros(4), np.zeros(6), q, J)
    assert s["rz_room_up"] == pytest.approx(1.5 / 2) and s["rz_room_down"] == pytest.approx(0.5 / 2)


# ------------------------------------------------------------------- the command guard
def test_the_guard_passes_clips_and_refuses():
    g = CommandGuard(np.array([10.0, 10.0]), ["j1", "j2"])
    tau, why = g.check(np.array([3.0, -4.0]))
    assert why is None and tau.tolist() == [3.0, -4.0]
    tau, why = g.check(np.array([30.0, -4.0]))
    assert why is None and tau.tolist() == [10.0, -4.0]
    tau, why = g.check(np.array([1.0, math.nan]))
    assert "j2" in why and tau.tolist() == [10.0, -4.0]  # the last command that passed
    g2 = CommandGuard(np.array([10.0]), ["j1"])
    tau, why = g2.check(np.array([math.inf]))
    assert why and tau.tolist() == [0.0]


def test_the_supervisor_checks_every_raw_channel_and_the_raw_force():
    sup = SafetySupervisor()
    signals = {"f_norm": 1.0, "x": 0.0, "y": 0.0, "z": 0.0}
    q = np.zeros(4)
    assert sup.check(signals, q, q, np.zeros(6)) is None
    for k, name in enumerate(("fx", "fy", "fz", "tx", "ty", "tz")):
        raw = np.zeros(6)
        raw[k] = math.nan
        assert name in sup.check(signals, q, q, raw)
    assert "raw limit" in sup.check(signals, q, q, np.array([0, 0, 600.0, 0, 0, 0]))
    assert sup.check(signals, q, q, np.array([0, 0, 300.0, 0, 0, 0])) is None  # filtered limit's job


# ---------------------------------------------------------------------- whole runs
class Motors:
    """Every command the robot was given."""

    def __init__(self, run):
        self.sent = []
        write = run.robot.write

        def recorded(tau):
            self.sent.append(np.array(tau, float))
            write(tau)
        run.robot.write = recorded


@pytest.mark.parametrize("robot", ["adeptone", "kinova"])
@pytest.mark.parametrize("signal_, how", [("tz", {"value": math.nan}), ("tx", {"value": math.nan}),
                                         ("fz", {"add": 600.0})])
def test_a_one_tick_bad_reading_faults_within_two_ticks(robot, signal_, how, tmp_path):
    at = 0.5  # in the approach, in free air
    log = tmp_path / "ev.jsonl"
    run = Run(load_task(TASK), seed=2, robot=robot, max_time=1.2, telemetry=EventLogSink(log),
              inject=[Injection(at, 0.0, signal_, **how)])
    motors = Motors(run)
    r = run.execute()
    assert r.outcome == "fault", r
    fault = next(e for e in r.events if e["name"] == "fault")
    assert at - 1e-9 <= fault["t"] <= at + 2 * run.robot.dt + 1e-9
    assert r.fault and r.fault_by == "supervisor"
    assert all(np.isfinite(t).all() for t in motors.sent)
    lines = [strict(x) for x in log.read_text().splitlines()]
    assert lines[-1]["kind"] == "end" and lines[-1]["outcome"] == "fault" and lines[-1]["reason"] == r.fault
    assert any(x.get("reason") == r.fault for x in lines if x["kind"] == "event")
    # the hold after the fault: the arm stays where it stopped
    assert abs(r.final_pose[2] - fault["values"]["z"]) < 2e-3


def small_task(body: str, variables: str = "{}", fault: str = "{final: true}"):
    return load_task_text(f"""
name: t
robot: adeptone
controller:
  type: nac
  stiffness: {{x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}}
  damping: {{x: 300 N*s/m, y: 300 N*s/m, z: 600 N*s/m, rz: 2 N*m*s/rad}}
scene: {{fixture: peg_in_hole, seed: 1}}
task_frame: {{origin: [0.55 m, 0.25 m, 0.40 m]}}
start: {{z: 25 mm}}
variables: {variables}
detectors:
  soon: {{after: 50 ms}}
initial: a
states:
{body}
  accept: {{final: true}}
  fault: {fault}
""", str(ROOT / "tasks" / "inline.yaml"))


@pytest.mark.parametrize("body, variables, words", [
    ("  a:\n    transitions:\n      - {on: soon, do: [k = k * k], to: accept}\n", "{k: 1e200}", "k = inf"),
    ("  a:\n    transitions:\n      - {on: soon, do: [k = k * 1e300], to: b}\n"
     "  b:\n    behaviour: {skill: goto, params: {x: k * 1e300, y: 0 mm}}\n"
     "    transitions: [{on: soon, to: accept}]\n", "{k: 1 m}", "parameter x"),
    ("  a:\n    transitions:\n      - {on: soon, if: 1 / k > 0, to: accept}\n", "{k: 0}", "expression error"),
])
def test_a_bad_value_at_run_time_is_a_fault_with_its_reason(body, variables, words, tmp_path):
    log = tmp_path / "ev.jsonl"
    run = Run(small_task(body, variables), max_time=1.0, telemetry=EventLogSink(log))
    motors = Motors(run)
    r = run.execute()
    assert r.outcome == "fault" and words in r.fault, r.fault
    assert all(np.isfinite(t).all() for t in motors.sent)
    d = r.as_dict()
    assert d["fault"] == r.fault
    json.dumps(d, allow_nan=False)
    end = strict(log.read_text().splitlines()[-1])
    assert end == {"kind": "end", "outcome": "fault", "t": pytest.approx(r.sim_time), "reason": r.fault}


def test_a_programs_own_fault_says_which_event_and_state():
    body = "  a:\n    transitions:\n      - {on: soon, to: fault}\n"
    r = Run(small_task(body), max_time=1.0).execute()
    assert r.outcome == "fault" and r.fault_by == "program"
    assert "'soon'" in r.fault and "'a'" in r.fault


def test_a_failing_fault_entry_still_ends_in_fault():
    body = "  a:\n    transitions:\n      - {on: soon, to: fault}\n"
    r = Run(small_task(body, "{k: 0}", fault="{final: true, entry: [k = 1 / k]}"), max_time=1.0).execute()
    assert r.outcome == "fault" and "expression error" in r.fault, r.fault


def test_sigterm_stops_a_run_like_ctrl_c(tmp_path):
    import warnings

    from rerun.chunk import RrdReader

    rrd, log = tmp_path / "run.rrd", tmp_path / "run.events.jsonl"
    # CHAMFER_JIT=0: the stop is checked, not the compiled kernels (the same numbers in plain
    # Python, without numba's import and cache load in the spawned command)
    env = dict(os.environ, HOME=str(tmp_path), CHAMFER_JIT="0")
    # paced to the wall clock, so the loop (8 s simulated) still runs when the signal comes
    p = subprocess.Popen([sys.executable, "-m", "chamfer.cli", "run", str(TASK), "--save", str(rrd),
                          "--log", str(log), "--realtime"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)

    def ticked() -> bool:  # the loop has logged signals to the (growing) recording
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")   # no footer yet: the run is still writing
                return any(c.entity_path.startswith("/signals/") for c in RrdReader(rrd).stream().to_chunks())
        except (OSError, ValueError, RuntimeError):   # not there yet, or no store in it yet
            return False

    deadline = time.time() + 120
    while time.time() < deadline and p.poll() is None and not ticked():
        time.sleep(0.1)
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=120)
    assert "Traceback" not in err, err
    assert p.returncode == 1 and "INTERRUPTED" in out, (out, err)
    lines = [strict(x) for x in log.read_text().splitlines()]
    assert lines[-1]["kind"] == "end" and lines[-1]["outcome"] == "interrupted"
    assert "SIGTERM" in lines[-1]["reason"]
    chunks = RrdReader(rrd).stream().to_chunks()  # a complete file: it reads to the end
    assert any("events" in str(c.entity_path) or "signals" in str(c.entity_path) for c in chunks)


def test_a_sigterm_before_the_loop_begins_is_a_clean_stop(tmp_path, monkeypatch, capsys):
    """A SIGTERM after the event log is open but before the loop has begun (here: while
    the robot is first read) stops the run as one during the loop does: the robot never
    moved, the summary says interrupted, the event log ends with its end line, exit 1."""
    from chamfer import cli
    from chamfer.hardware.adeptone import AdeptOne

    read, written, before = AdeptOne.read, [], signal.getsignal(signal.SIGTERM)
    log = tmp_path / "ev.jsonl"

    def first_read(self):   # the first read once the log is open: execute's first
        if not written and log.exists():
            written.append("signalled")
            os.kill(os.getpid(), signal.SIGTERM)
        return read(self)

    monkeypatch.setattr(AdeptOne, "read", first_read)
    monkeypatch.setattr(AdeptOne, "write", lambda self, tau: written.append(tau))
    assert cli.main(["run", str(TASK), "--log", str(log), "--seed", "1"]) == 1
    assert "INTERRUPTED" in capsys.readouterr().out and written == ["signalled"]
    lines = [strict(x) for x in log.read_text().splitlines()]
    assert lines[0]["kind"] == "run" and lines[-1]["kind"] == "end"
    assert lines[-1]["outcome"] == "interrupted" and "SIGTERM" in lines[-1]["reason"]
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_sigterm_the_moment_the_handler_is_in_waits_for_the_loop_to_begin():
    """Held (from the event log's opening until the loop begins) the handler notes a
    SIGTERM; ``arm`` (inside ``execute``'s clean-stop span) raises it; armed, one raises at
    once, a second is ignored; the handler before is given back."""
    from chamfer.run import Terminated
    from chamfer.stopping import stops_on_signals

    before = signal.getsignal(signal.SIGTERM)
    with stops_on_signals() as stop:
        stop.hold()
        os.kill(os.getpid(), signal.SIGTERM)   # nothing raised here
        assert stop.noted
        with pytest.raises(Terminated):
            stop.arm()
    with stops_on_signals() as stop:
        stop.arm()
        with pytest.raises(Terminated):
            os.kill(os.getpid(), signal.SIGTERM)
        os.kill(os.getpid(), signal.SIGTERM)   # a second one: ignored
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_sigterm_noted_where_no_loop_began_stops_the_command_as_it_leaves():
    """Noted in a block that never ran a loop (a refusal before the run, say): not
    swallowed; raised once the handler before is back."""
    from chamfer.run import Terminated
    from chamfer.stopping import stops_on_signals

    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Terminated):
        with stops_on_signals() as stop:
            stop.hold()
            os.kill(os.getpid(), signal.SIGTERM)
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_non_finite_attractor_never_reaches_the_law(monkeypatch):
    """A skill that computes a NaN attractor from finite parameters (a bug, say): the
    guard faults before the law sees it, and the robot holds."""
    from chamfer.skills.spiral import Spiral

    real = Spiral.attractor
    monkeypatch.setattr(Spiral, "attractor", lambda self: (real(self)[0] * math.nan, real(self)[1]))
    run = Run(load_task(TASK), seed=1, max_time=4.0)
    motors = Motors(run)
    r = run.execute()
    assert r.outcome == "fault" and "non-finite attractor" in r.fault and "search" in r.fault
    assert all(np.isfinite(t).all() for t in motors.sent)


def test_a_stop_while_the_files_close_does_not_cut_them_short(capsys):
    """After the loop (the run over, or already stopping) the logs and the recording are
    closed: a SIGTERM then is ignored, a first Ctrl-C is noted and waits, a second one
    abandons the clean-up."""
    from chamfer.run import finishing
    from chamfer.stopping import stops_on_signals

    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    closed = []
    with stops_on_signals() as stop, finishing(stop):
        os.kill(os.getpid(), signal.SIGTERM)
        os.kill(os.getpid(), signal.SIGINT)
        closed.append("log")
    assert closed == ["log"]
    assert "Ctrl-C again" in capsys.readouterr().err
    with pytest.raises(KeyboardInterrupt):
        with stops_on_signals() as stop, finishing(stop):
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGINT)
            closed.append("never")
    assert closed == ["log"]
    # the handlers are the ones before
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before
