"""The compiled reference automaton driven by synthetic signal traces (no physics)."""

import math
from pathlib import Path

import numpy as np
import pytest

from chamfer.automata.compiler import compile_task
from chamfer.automata.errors import TaskError
from chamfer.automata.executor import Executor
from chamfer.automata.loader import load_task
from chamfer.automata.signals import signal_kinds, signal_names
from chamfer.signal_stage import SignalStage

DATA = Path(__file__).parent / "data"
AXES = ("x", "y", "z", "rz")
DT = 1e-3


class Trace:
    """A fake run loop: the tool sits at ``pose`` and feels ``fz``; time advances 1 ms."""

    def __init__(self, path=DATA / "peg_in_hole.yaml"):
        self.task = load_task(path)
        self.ex = Executor(compile_task(self.task), AXES)
        self.sb = SignalStage(AXES)
        self.t = 0.0
        self.pose = np.array([0.0, 0.0, 0.025, 0.0])
        self.fz = 0.0
        self.b = None
        self.ex.start(self.signals(), self.pose)

    def signals(self):
        return self.sb.update(self.t, self.pose, np.zeros(4), [0, 0, self.fz, 0, 0, 0])

    def run(self, seconds, fz=None, z=None, dt=DT, until=None):
        if fz is not None:
            self.fz = fz
        if z is not None:
            self.pose[2] = z
        for _ in range(int(round(seconds / dt))):
            self.t = round(self.t + dt, 9)
            self.b = self.ex.tick(self.signals(), self.pose.copy())
            if until and self.ex.state == until:
                break
        return self.ex.state

    def radius(self):
        a = self.b.attractor
        return math.hypot(a[0] - self.spiral_origin[0], a[1] - self.spiral_origin[1])


def names(ex):
    return [e.name for e in ex.events]


def to_search(tr, z=0.004, state="search"):
    tr.run(0.030, fz=9.0, z=z, until=state)
    assert tr.ex.state == state
    tr.spiral_origin = tr.pose.copy()


def test_start_in_approach_with_press_behaviour():
    tr = Trace()
    assert tr.ex.state == "approach" and tr.ex.visited == ["approach"]
    assert not tr.ex.final and tr.ex.outcome is None
    tr.run(0.005)
    b = tr.b
    assert b.force_axis.tolist() == [False, False, True, False]
    assert b.force[2] == -15.0
    assert b.stiffness.tolist() == [2000, 2000, 2000, 20]
    assert b.damping.tolist() == [300, 300, 600, 2]
    assert b.attractor == pytest.approx([0, 0, 0.025, 0])


def test_contact_held_too_short_is_no_event():
    tr = Trace()
    tr.run(0.010, fz=9.0)      # 10 ms of contact force: hold is 20 ms
    tr.run(0.005, fz=0.0)
    tr.run(0.010, fz=9.0)      # again 10 ms: the hold timer restarted
    assert tr.ex.state == "approach" and tr.ex.events == []


def test_contact_records_z0_and_goes_to_search():
    tr = Trace()
    tr.run(0.1, fz=0.0, z=0.010)
    t_on = tr.t
    tr.run(0.025, fz=9.0, z=0.004)
    assert tr.ex.state == "search"
    ev = tr.ex.events[0]
    assert ev.name == "contact" and ev.source == "approach" and ev.dest == "search"
    assert ev.t == pytest.approx(t_on + 0.021)      # first tick on, + 20 ms held
    assert ev.values["fz"] == 9.0 and ev.values["held"] == pytest.approx(0.020)
    assert tr.ex.variables["z0"] == pytest.approx(0.004)
    # search: spiral in x-y, force setpoint -10 N on z, springs elsewhere
    tr.spiral_origin = tr.pose.copy()
    tr.run(1.0, fz=9.0)
    assert tr.b.force_axis.tolist() == [False, False, True, False] and tr.b.force[2] == -10.0
    assert 0.0 < tr.radius() < 0.023


def test_force_drop_hold_then_insert_then_accept():
    tr = Trace()
    to_search(tr, z=0.004)
    tr.run(0.5, fz=9.0)
    tr.run(0.010, fz=1.0)          # 10 ms below 2 N: not yet a found hole
    tr.run(0.005, fz=9.0)
    assert tr.ex.state == "search"
    tr.run(0.040, fz=1.0, z=0.003, until="insert")
    assert tr.ex.state == "insert"
    ev = tr.ex.events[-1]
    assert ev.name == "force_dropped" and ev.values["held"] == pytest.approx(0.030)
    assert tr.ex.variables["z0"] == pytest.approx(0.003)   # do: [z0 = z]
    tr.run(0.002)
    assert tr.b.force[2] == -20.0 and tr.b.force_axis[2]
    tr.run(0.1, z=-0.005)          # 8 mm in: depth is 9 mm
    assert tr.ex.state == "insert"
    tr.run(0.002, z=-0.0065)       # 9.5 mm in
    assert tr.ex.state == "accept" and tr.ex.final and tr.ex.outcome == "accept"
    assert tr.ex.visited == ["approach", "search", "insert", "accept"]
    assert names(tr.ex) == ["contact", "force_dropped", "inserted"]
    tr.run(0.01)                   # a final state holds its entry pose
    assert not tr.b.force_axis.any()
    assert tr.b.attractor == pytest.approx([0, 0, -0.0065, 0])


def test_false_found_hole_resumes_spiral_where_suspended():
    tr = Trace()
    to_search(tr, z=0.004)
    tr.run(3.0, fz=9.0)
    r_suspended = tr.radius()
    assert r_suspended > 0.005
    tr.run(0.040, fz=1.0, until="insert")       # false found hole
    assert tr.ex.state == "insert"
    tr.run(0.3, fz=1.0)                          # time passes in insert
    tr.run(0.030, fz=9.0, z=0.0035, until="search")   # contact again near z0: false
    assert tr.ex.state == "search"
    assert names(tr.ex)[-1] == "contact" and tr.ex.events[-1].source == "insert"
    tr.run(0.001)
    # continues from its radius (the pause in insert does not count), not from 0
    assert tr.radius() == pytest.approx(r_suspended, abs=0.0005)
    assert tr.ex.visited == ["approach", "search", "insert", "search"]
    tr.run(1.0)
    assert tr.radius() > r_suspended


def test_contact_far_from_z0_in_insert_does_not_go_back():
    tr = Trace()
    to_search(tr, z=0.004)
    tr.run(0.040, fz=1.0, until="insert")
    tr.run(0.05, fz=9.0, z=-0.003)      # 7 mm below z0: guard false
    assert tr.ex.state == "insert"
    assert names(tr.ex) == ["contact", "force_dropped"]


def test_fresh_entry_restarts_the_spiral(tmp_path):
    # without resume: true the spiral starts again from the centre
    text = (DATA / "peg_in_hole.yaml").read_text().replace(", resume: true}", "}")
    path = tmp_path / "noresume.yaml"
    path.write_text(text)
    tr = Trace(path)
    to_search(tr, z=0.004)
    tr.run(3.0, fz=9.0)
    tr.run(0.040, fz=1.0, until="insert")
    tr.run(0.030, fz=9.0, z=0.0035, until="search")
    tr.spiral_origin = tr.pose.copy()
    tr.run(0.001)
    assert tr.radius() < 0.001


def test_timeout_goes_to_fault():
    tr = Trace()
    tr.run(59.9, dt=0.1)
    assert tr.ex.state == "approach"
    tr.run(0.2, dt=0.1)
    assert tr.ex.state == "fault" and tr.ex.outcome == "fault" and tr.ex.final
    ev = tr.ex.events[-1]
    assert ev.name == "too_long" and ev.values["t_in_state"] == pytest.approx(60.0)


def test_timeout_counts_time_in_state():
    tr = Trace()
    tr.run(50.0, dt=0.1)
    to_search(tr)
    tr.run(0.040, fz=1.0, until="insert")
    tr.run(20.0, dt=0.1)                 # 70 s in the task, 20 s in insert
    assert tr.ex.state == "insert"


def test_spiral_done_goes_to_fault():
    tr = Trace()
    to_search(tr)
    tr.run(40.0, fz=9.0, dt=0.01, until="fault")
    assert tr.ex.state == "fault"
    assert names(tr.ex) == ["contact", "done"]


def test_supervisor_fault_from_anywhere():
    tr = Trace()
    to_search(tr)
    tr.ex.fault("force limit 80 N", tr.t)
    assert tr.ex.state == "fault" and tr.ex.outcome == "fault" and tr.ex.final
    ev = tr.ex.events[-1]
    assert ev.name == "fault" and ev.source == "search" and ev.dest == "fault"
    assert ev.reason == "force limit 80 N" and ev.t == tr.t
    assert all(isinstance(v, float) for v in ev.values.values()) and "fz" in ev.values
    tr.run(0.01)
    assert tr.ex.state == "fault"
    tr.ex.fault("again", tr.t)             # already in fault: not recorded twice
    assert names(tr.ex).count("fault") == 1


def test_a_supervisor_fault_is_told_to_the_listeners():
    """The event log and the viewer hear of a fault as of any event taken: the event,
    then the new leaf state, once."""
    tr = Trace()
    heard, states = [], []
    tr.ex.bind(event=heard.append, state=lambda t, leaf: states.append(leaf))
    to_search(tr)
    tr.ex.fault("force limit 80 N", tr.t)
    tr.ex.fault("again", tr.t)
    assert heard[-1] is tr.ex.events[-1] and heard[-1].reason == "force limit 80 N"
    assert [e.name for e in heard].count("fault") == 1
    assert states[-1] == "fault" and states.count("fault") == 1


def test_nested_states(tmp_path):
    text = (DATA / "peg_in_hole.yaml").read_text().replace("""  search:
    behaviour:
      skill: spiral
      params: {clearance: 3.5 mm, speed: 15 mm/s, max_radius: 23 mm}
      force: {z: -10 N}
    transitions:""", """  search:
    initial: settle
    behaviour: {force: {z: -10 N}, stiffness: {x: 1000 N/m}}
    states:
      settle:
        behaviour: {skill: hold}
        transitions:
          - {on: settled, to: spiral}
      spiral:
        behaviour:
          skill: spiral
          params: {clearance: 3.5 mm, speed: 15 mm/s, max_radius: 23 mm}
          stiffness: {y: 1500 N/m}
        transitions:
          - {on: done, to: fault}
    transitions:""").replace("  too_long:", "  settled:       {after: 200 ms}\n  too_long:").replace(
        "      - {on: done, to: fault}                   # spiral exhausted: no hole found\n", "")
    path = tmp_path / "nested.yaml"
    path.write_text(text)
    tr = Trace(path)
    to_search(tr, state="search.settle")
    tr.run(0.002)
    assert tr.b.force[2] == -10.0 and tr.b.stiffness[0] == 1000.0 and tr.b.stiffness[1] == 2000.0
    tr.run(0.25, until="search.spiral")
    assert tr.ex.state == "search.spiral"
    tr.run(0.5)
    assert tr.b.stiffness[:2].tolist() == [1000.0, 1500.0] and tr.radius() > 0
    # the parent's transition (force_dropped) works from inside a child
    tr.run(0.040, fz=1.0, until="insert")
    assert tr.ex.state == "insert"
    assert tr.ex.visited == ["approach", "search", "search.settle", "search.spiral", "insert"]


def test_signal_names():
    assert signal_names(AXES) == ("t", "t_state", "x", "y", "z", "rz", "vx", "vy", "vz", "wz",
                                  "fx", "fy", "fz", "tx", "ty", "tz", "f_norm",
                                  "ax", "ay", "az", "arz", "rz_room_up", "rz_room_down")
    # every rotational axis: its velocity is w + its letter, an angle and an angular speed
    kinds = signal_kinds(("x", "rx", "ry", "rz"))
    assert [kinds[n] for n in ("rx", "wx", "ry", "wy", "vx")] == [
        "angle", "angular_speed", "angle", "angular_speed", "speed"]


def test_t_state_is_available_to_expressions(tmp_path):
    text = (DATA / "peg_in_hole.yaml").read_text().replace(
        "  too_long:      {after: 60 s}", "  too_long:      {signal: t_state, above: 2 s}")
    path = tmp_path / "tstate.yaml"
    path.write_text(text)
    tr = Trace(path)
    tr.run(1.9)
    assert tr.ex.state == "approach"
    tr.run(0.2)
    assert tr.ex.state == "fault"


def test_executor_rejects_other_axes():
    with pytest.raises(ValueError, match=r"executor axes \('x', 'y', 'z'\) differ from the task's "
                       r"\('x', 'y', 'z', 'rz'\)"):
        Executor(compile_task(load_task(DATA / "peg_in_hole.yaml")), ("x", "y", "z"))


def test_quiet_ticks_change_nothing():
    """Ticks on which no detector fires leave the state and the event log alone (what a
    quiet tick costs is bench/tick.py's automaton phase, not a test's)."""
    tr = Trace()
    to_search(tr)
    sig = tr.signals()
    ex, pose = tr.ex, tr.pose
    events = len(ex.events)
    for k in range(5000):
        sig["t"] = tr.t + (k + 1) * DT
        ex.tick(sig, pose)
    assert ex.state == "search"
    assert len(ex.events) == events


MINIMAL = (DATA / "minimal.yaml").read_text()


def _minimal(*replacements):
    from chamfer.automata.loader import load_task_text

    text = MINIMAL
    for old, new in replacements:
        assert old in text
        text = text.replace(old, new)
    return Executor(compile_task(load_task_text(text, "t.yaml")), AXES)


def _signals(t, pose, fz=0.0):
    return SignalStage(AXES).update(t, np.asarray(pose, float), np.zeros(4), [0, 0, fz, 0, 0, 0])


def test_an_executor_given_no_axes_takes_the_programs():
    """``Executor(program)``: the task's own axes, as if given them."""
    from chamfer.automata.loader import load_task_text

    program = compile_task(load_task_text(MINIMAL, "t.yaml"))
    assert Executor(program).axes == program.axes == AXES


def test_an_executor_not_started_is_in_no_state_and_not_final():
    ex = _minimal()
    assert ex.state is None and not ex.final and ex.outcome is None and ex.events == []


def test_an_initial_entry_that_fails_faults_at_start_with_its_error():
    """The initial state's entry action divides by zero at start: the executor is in
    ``fault`` from the first tick, with the expression's own error as the reason, and the
    listeners hear of it (the safety supervisor's path, not an exception)."""
    ex = _minimal(("  wait:\n", "  wait:\n    entry: [z0 = z / (z - z) * 1 mm]\n"))
    heard = []
    ex.bind(event=heard.append)
    pose = [0.0, 0.0, 0.02, 0.0]
    ex.start(_signals(0.0, pose), np.array(pose))
    assert ex.state == "fault" and ex.outcome == "fault" and ex.final
    ev = ex.events[-1]
    assert ev.name == "fault" and heard == [ev]
    assert ev.reason == "expression error in state 'wait': float division by zero"


def test_a_fault_state_whose_entry_fails_is_still_final_and_holds():
    """The fault state's own entry action fails: the executor stands in ``fault`` anyway
    (both reasons named), and the ticks after it go on holding the pose, with a state
    time that counts from the fault."""
    ex = _minimal(("  fault: {final: true}", "  fault: {final: true, entry: [z0 = z / (z - z) * 1 mm]}"))
    pose = np.array([0.01, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    ex.tick(_signals(0.5, pose), pose)
    ex.fault("force limit", 0.5)
    assert ex.state == "fault" and ex.outcome == "fault" and ex.final
    reason = ex.events[-1].reason
    assert reason == "force limit; and entering 'fault' failed: expression error in state 'fault': float division by zero"
    for t in (0.6, 0.7):
        b = ex.tick(_signals(t, pose), pose)
        assert ex.env["t_state"] == pytest.approx(t - 0.5)
        assert b.attractor == pytest.approx(pose) and not b.force_axis.any()


def test_a_fault_state_whose_entry_fails_still_takes_its_stiffness_expression():
    """Standing in ``fault`` without its entry, the executor evaluates the fault state's
    stiffness expression then (it was never entered, so nothing evaluated it before)."""
    ex = _minimal(("depth: 9 mm}", "depth: 9 mm, k: 500}"),
                  ("  fault: {final: true}", "  fault: {final: true, entry: [z0 = z / (z - z) * 1 mm],\n"
                   "          behaviour: {stiffness: {x: 'k * 1 N/m'}}}"))
    pose = np.array([0.01, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    ex.fault("force limit", 0.5)
    b = ex.tick(_signals(0.6, pose), pose)
    assert ex.state == "fault" and "entering 'fault' failed" in ex.events[-1].reason
    assert b.stiffness.tolist() == [500.0, 2000.0, 2000.0, 20.0]


@pytest.mark.parametrize("behaviour, stiffness, force_axes", [
    # the fault state's own stiffness expression is 0 once its entry has run: the
    # controller's stiffness on x instead, the other axes as written
    ("{stiffness: {x: 'k * 1 N/m', z: 300 N/m}}", [2000.0, 2000.0, 300.0, 20.0], []),
    # a force setpoint that fails: that axis held by position, the others' setpoints kept
    ("{force: {z: '1 N / k', y: 2 N}}", [2000.0, 2000.0, 2000.0, 20.0], [1]),
])
def test_a_fault_state_whose_gains_fail_stands_in_with_the_controllers(behaviour, stiffness, force_axes):
    """The fault state's entry runs (k = 0) and then its behaviour's expressions fail:
    the run still stands in ``fault``, says why, and the motors get finite gains, the
    controller's on the axis that failed (nothing may fail once faulting)."""
    ex = _minimal(("depth: 9 mm}", "depth: 9 mm, k: 500}"),
                  ("  fault: {final: true}", "  fault: {final: true, entry: [k = 0],\n"
                   f"          behaviour: {behaviour}}}"))
    pose = np.array([0.01, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    ex.fault("force limit", 0.5)
    assert ex.state == "fault" and ex.outcome == "fault"
    assert ex.events[-1].reason.startswith("force limit; and entering 'fault' failed: ")
    for t in (0.6, 0.7):
        b = ex.tick(_signals(t, pose), pose)
        assert b.stiffness.tolist() == stiffness and np.isfinite(b.damping).all() and (b.damping > 0).all()
        assert np.flatnonzero(b.force_axis).tolist() == force_axes and np.isfinite(b.force).all()


def test_the_initial_states_entry_reads_a_state_time_of_zero():
    """``t_state`` is 0 when the initial state is entered, before the first tick: its
    entry actions may read it, and a state time the given signals carry (a recorded
    environment replayed) is not taken for it."""
    ex = _minimal(("depth: 9 mm}", "depth: 9 mm, t0: 5 s}"), ("  wait:\n", "  wait:\n    entry: [t0 = t_state]\n"))
    pose = [0.0, 0.0, 0.02, 0.0]
    ex.start(dict(_signals(3.0, pose), t_state=4.0), np.array(pose))
    assert ex.state == "wait" and ex.env["t0"] == 0.0


def test_a_wiggle_on_a_linear_axis_takes_a_length():
    """wiggle on x: its amplitude is a length (the unit follows the axis it names), added
    to the held pose on x only, 2 mm at the quarter period."""
    ex = _minimal(("  wait:\n", "  wait:\n    behaviour: {skill: hold, wiggle: {axis: x, amplitude: 2 mm, frequency: 5 Hz}}\n"))
    pose = np.array([0.01, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    b = ex.tick(_signals(0.05, pose), pose)       # a quarter of 200 ms
    assert b.attractor == pytest.approx(pose + [0.002, 0, 0, 0], abs=1e-9)


def test_a_wiggle_without_an_axis_turns_about_its_default_rz_in_radians():
    """wiggle's axis left to its default, rz: the amplitude is an angle (2 deg, read in
    rad), added on rz only, 2 deg at the quarter period."""
    ex = _minimal(("  wait:\n", "  wait:\n    behaviour: {skill: hold, wiggle: {amplitude: 2 deg, frequency: 5 Hz}}\n"))
    pose = np.array([0.01, 0.0, 0.02, 0.1])
    ex.start(_signals(0.0, pose), pose)
    b = ex.tick(_signals(0.05, pose), pose)
    assert b.attractor == pytest.approx(pose + [0, 0, 0, math.radians(2)], abs=1e-12)


def test_a_press_on_the_rotational_axis_takes_a_torque():
    """press's force on rz is a torque (N*m), the force setpoint on rz alone."""
    ex = _minimal(("  wait:\n", "  wait:\n    behaviour: {skill: press, params: {axis: rz, force: 0.5 N*m}}\n"))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    b = ex.tick(_signals(0.001, pose), pose)
    assert b.force_axis.tolist() == [False, False, False, True] and b.force[3] == 0.5


DEEP = """  wait:
    transitions:
      - {on: contact, to: work}
  work:
    initial: mid
    transitions:
      - {on: pause, to: rest}
    states:
      mid:
        behaviour: {skill: spiral, params: {clearance: 3.5 mm, speed: 15 mm/s, max_radius: 23 mm}}
        initial: leaf
        states:
          leaf: {}
  rest:
    transitions:
      - {on: again, to: work, history: deep}
"""


def test_deep_history_resumes_every_skill_on_the_way_to_the_leaf():
    """``history: deep`` into ``work`` re-enters its last leaf ``work.mid.leaf``, and the
    state between them, ``mid``, continues its suspended spiral where it stopped (004 Fig.
    5.8), not from the centre."""
    wait = "  wait:\n    transitions:\n      - {on: contact, to: accept}\n"
    ex = _minimal((wait, DEEP), ("  contact:", "  pause: {after: 100 s}\n  again: {after: 100 s}\n  contact:"))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    ex.dispatch("contact", 0.001)
    assert ex.state == "work.mid.leaf"

    def radius(t):
        a = ex.tick(_signals(t, pose), pose).attractor
        return math.hypot(a[0], a[1])

    for k in range(1, 300):
        r = radius(0.001 + 0.01 * k)
    assert r > 0.005
    ex.dispatch("pause", 3.0)
    radius(3.2)
    ex.dispatch("again", 3.5)
    assert ex.state == "work.mid.leaf"
    assert radius(3.501) == pytest.approx(r, abs=0.0005)


def test_the_behaviours_plain_gains_are_its_arrays():
    """``Behaviour.gains``, which the laws read in place of the arrays, is (stiffness,
    damping, force, force_axis) per axis as the arrays give them, in each state, with a
    skill's own force setpoint merged (press in approach, the state's force in search)."""
    tr = Trace()
    for until in (None, "search"):
        if until:
            to_search(tr)
        tr.run(0.002)
        b = tr.b
        assert b.gains == list(zip(b.stiffness.tolist(), b.damping.tolist(), b.force.tolist(),
                                   b.force_axis.tolist()))


def test_a_later_event_of_the_same_tick_is_taken_when_the_first_has_no_enabled_transition():
    """Two detectors fire on one tick: ``contact`` first (file order), whose only
    transition's guard is false, then ``heavy``, whose transition is taken (each fired
    event in turn, the first with an enabled transition wins)."""
    ex = _minimal(("      - {on: contact, to: accept}",
                   "      - {on: contact, if: z0 > 1 mm, to: fault}\n      - {on: heavy, to: accept}"),
                  ("  contact:", "  heavy: {signal: fz, above: 5 N}\n  contact:"))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    ex.tick(_signals(0.001, pose, fz=9.0), pose)
    assert ex.state == "accept" and names(ex) == ["heavy"]


def test_the_state_listener_hears_the_time_of_each_change():
    """``state(t, leaf)``: the start's time with the initial state, then the time of the
    tick whose event changed the leaf."""
    ex = _minimal()
    heard = []
    ex.bind(state=lambda t, leaf: heard.append((t, leaf)))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.25, pose), pose)
    ex.tick(_signals(0.5, pose), pose)
    ex.tick(_signals(0.75, pose, fz=9.0), pose)
    assert heard == [(0.25, "wait"), (0.75, "accept")]


def test_a_skill_parameter_that_evaluates_to_inf_faults_naming_it():
    """A skill parameter's expression that overflows to inf on entry (no exception in
    float arithmetic) is a fault naming the skill, the state, the parameter and its
    value: no attractor or force is computed from it."""
    press = "    behaviour: {skill: press, params: {axis: z, force: '(fz - 1 N) * 1e300 * 1e300'}}\n"
    ex = _minimal(("  wait:\n", "  wait:\n" + press))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    assert ex.state == "fault"
    assert ex.events[-1].reason == "skill 'press' in state 'wait': parameter force = -inf, not a finite value"


def test_a_supervisor_fault_in_a_substate_without_its_own_skill():
    """The leaf ``work.mid.leaf`` has no skill (``mid``'s spiral drives it): a fault
    there suspends the spiral of ``mid`` on the way out and stands in ``fault``."""
    wait = "  wait:\n    transitions:\n      - {on: contact, to: accept}\n"
    ex = _minimal((wait, DEEP), ("  contact:", "  pause: {after: 100 s}\n  again: {after: 100 s}\n  contact:"))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    ex.dispatch("contact", 0.001)
    ex.tick(_signals(0.5, pose), pose)
    spiral = ex._skills["work.mid"]
    ex.fault("force limit", 0.7)
    assert ex.state == "fault" and ex.events[-1].source == "work.mid.leaf"
    # suspended at the fault: its clock ran to 0.7 s and stops there
    assert spiral.elapsed == pytest.approx(0.699) and spiral._t_last is None


def test_a_transition_to_the_active_state_exits_and_re_enters_it():
    """A self-transition (statechart order): the state's exit action, the transition's
    ``do:``, then its entry action; it is visited again and its detectors restart (the
    timeout counts from the re-entry)."""
    wait = ("  wait:\n    entry: [z0 = z0 + 1 mm]\n    exit: [depth = z0]\n    transitions:\n"
            "      - {on: contact, do: [z0 = 0 mm], to: wait}\n      - {on: late, to: fault}\n")
    ex = _minimal(("  wait:\n    transitions:\n      - {on: contact, to: accept}\n", wait),
                  ("  contact:", "  late: {after: 1 s}\n  contact:"))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    assert ex.variables["z0"] == pytest.approx(0.001)
    ex.tick(_signals(0.8, pose, fz=9.0), pose)
    assert ex.state == "wait" and ex.visited == ["wait", "wait"]
    assert ex.variables == pytest.approx({"z0": 0.001, "depth": 0.001})   # exit, do, entry
    ex.tick(_signals(1.5, pose), pose)
    assert ex.state == "wait"                  # 0.7 s since the re-entry: no timeout yet
    ex.tick(_signals(1.8, pose), pose)
    assert ex.state == "fault"


def test_a_choice_parameter_is_taken_as_written_and_the_next_ones_read():
    """A skill's choice parameter (the spiral's ``direction``) keeps its word, and the
    parameters written after it are read too."""
    spiral = "    behaviour: {skill: spiral, params: {direction: in, clearance: 2 mm, max_radius: 8 mm}}\n"
    ex = _minimal(("  wait:\n", "  wait:\n" + spiral))
    params = ex.program.states["wait"].skill_params
    assert params["direction"] == "in"
    assert params["clearance"] == pytest.approx(0.002) and params["max_radius"] == pytest.approx(0.008)


def test_done_fires_once_per_entry():
    """A finished skill's ``done`` fires on one tick: its transition's guard is false
    then, and ``done`` does not fire again once the guard holds (004's events are edges,
    not levels)."""
    spiral = "    behaviour: {skill: spiral, params: {clearance: 2 mm, max_radius: 0 mm}}\n"
    ex = _minimal(("  wait:\n", "  wait:\n" + spiral),
                  ("      - {on: contact, to: accept}", "      - {on: done, if: fz > 5 N, to: accept}"))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    for k in range(1, 4):
        ex.tick(_signals(0.001 * k, pose), pose)
    assert ex._skill.done and ex.state == "wait"
    ex.tick(_signals(0.004, pose, fz=6.0), pose)
    assert ex.state == "wait" and ex.events == []


def test_the_controller_a_state_asks_for():
    """``controller:`` of the active state, None before the start and in a state that
    names none (the task's own law)."""
    ex = _minimal(("  accept: {final: true}", "  accept: {final: true, controller: implicit}"))
    assert ex.controller is None
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    assert ex.controller is None
    ex.tick(_signals(0.001, pose, fz=9.0), pose)
    assert ex.state == "accept" and ex.controller == "implicit"


def test_a_skill_that_fails_in_its_update_faults_naming_it():
    """A skill whose update raises (an arithmetic error on a path it cannot follow) is a
    fault naming the skill and the state, and the tick still returns the fault state's
    hold of the pose."""
    ex = _minimal()
    pose = np.array([0.01, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)

    def fails(t):
        raise ZeroDivisionError("float division by zero")
    ex._skill.update = fails
    name = ex._skill.name
    b = ex.tick(_signals(0.001, pose), pose)
    assert ex.state == "fault"
    assert ex.events[-1].reason == f"skill {name!r} in state 'wait': float division by zero"
    assert b.attractor == pytest.approx(pose) and not b.force_axis.any()


def test_an_action_that_assigns_a_non_finite_value_faults():
    """``do: [z0 = z]`` with a NaN height (a dead channel) is a fault naming the
    assignment, and the variable keeps its value: nothing non-finite is kept for a skill
    to read."""
    ex = _minimal(("      - {on: contact, to: accept}", "      - {on: contact, do: [z0 = z], to: accept}"))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    sig = _signals(0.001, pose, fz=9.0)
    sig["z"] = math.nan
    ex.tick(sig, pose)
    assert ex.state == "fault" and ex.events[-1].reason == "expression error in state 'wait': 'z0 = z' gives z0 = nan"
    assert ex.variables["z0"] == 0.0


def test_the_room_signals_come_only_with_rz_and_the_attractors_are_poses():
    assert "rz_room_up" not in signal_kinds(("x", "y", "z"))
    kinds = signal_kinds(("x", "y", "z", "rz"))
    assert kinds["rz_room_down"] == "angle"
    assert [kinds[n] for n in ("ax", "az", "arz")] == ["length", "length", "angle"]


def test_a_transition_into_a_substate_of_a_sibling_exits_the_source_and_enters_each_level():
    """``wait`` -> ``inner``, a substate of ``work``: ``wait``'s exit action runs, then
    ``work``'s entry and ``inner``'s, in that order (the two chains share no state)."""
    text = ("  wait:\n    exit: [z0 = 1 mm]\n    transitions:\n      - {on: contact, to: inner}\n"
            "  work:\n    entry: [depth = z0 + 1 mm]\n    initial: inner\n"
            "    states:\n      inner: {entry: [z0 = depth + 1 mm]}\n")
    ex = _minimal(("  wait:\n    transitions:\n      - {on: contact, to: accept}\n", text))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    ex.tick(_signals(0.001, pose, fz=9.0), pose)
    assert ex.state == "work.inner"
    assert ex.variables == pytest.approx({"z0": 0.003, "depth": 0.002})


def test_an_event_records_what_its_actions_assigned():
    """The event taken carries each variable its transition's ``do:`` assigned, with the
    value assigned (the telemetry's record of it)."""
    ex = _minimal(("      - {on: contact, to: accept}", "      - {on: contact, do: [z0 = z, depth = 2 * z], to: accept}"))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    ex.tick(_signals(0.001, pose, fz=9.0), pose)
    assert ex.state == "accept" and ex.events[-1].assigned == pytest.approx({"z0": 0.02, "depth": 0.04})


def test_an_exit_action_may_reset_another_state():
    """``exit: [reset(accept)]`` runs as the state is left (the configuration it resets
    against is the one being left), and the transition completes."""
    ex = _minimal(("  wait:\n", "  wait:\n    exit: [reset(accept)]\n"))
    pose = np.array([0.0, 0.0, 0.02, 0.0])
    ex.start(_signals(0.0, pose), pose)
    ex.tick(_signals(0.001, pose, fz=9.0), pose)
    assert ex.state == "accept" and names(ex) == ["contact"]
