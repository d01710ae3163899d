"""The run loop: one task on one robot, tick by tick (DESIGN.md, "One tick").

    read → kinematics → signals → safety → automaton (detectors, events, behaviour)
         → controller → command guard → write → telemetry

``Run(task, ...)`` wires the parts (the scene, the robot, the program, the law, the
signal stage, the supervisor); ``Run.execute`` is the loop. Data flows one way through
the tick; events and state changes reach telemetry and the law switch as they happen,
through the executor's listeners. Each phase is timed, so the summary (and
``bench/tick.py``) can show where the microseconds go.
"""

from __future__ import annotations

import math
import signal
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from chamfer.automata import Executor, compile_task
from chamfer.controllers import REGISTRY as CONTROLLERS
from chamfer.controllers import TaskFrame
from chamfer.controllers.scara_kinematics import task_kinematics
from chamfer.controllers.switch import Switch
from chamfer.hardware import ROBOTS
from chamfer.robots import resolve
from chamfer.scenes import build_scene

from .feasibility import RobotAtPose
from .guard import CommandGuard
from .loop_parts import FaultHold, LawSelector, Profiler
from .safety import SafetySupervisor
from .eventlog import json_safe
from .signal_stage import SignalStage
from .stopping import FINISH, HOLD, SIGNALS, Stop, stop_reason, stops_on_signals
from .stopping import Terminated  # noqa: F401 - where callers have always found it
from .telemetry import RunInfo, Telemetry

PHASES = Profiler.PHASES


@dataclass
class RunResult:
    """How a run ended: ``outcome`` (accept | fault | timeout | interrupted | error),
    ``sim_time`` and ``wall_time`` (s), ``ticks``, the states ``visited`` in order, every
    event (``{t, name, from, to, values}``), ``peak_force`` (N), and for a fault its
    ``fault`` reason and ``fault_by`` (supervisor or program). ``as_dict()`` is what
    ``chamfer run --json`` prints."""

    task: str
    seed: int
    controller: str
    outcome: str  # accept | fault | timeout | interrupted | error
    sim_time: float
    wall_time: float
    ticks: int
    visited: list[str]
    events: list[dict]
    peak_force: float
    fault: str | None = None  # why it faulted (or was interrupted): never None for a fault
    fault_by: str | None = None  # "supervisor" (limits, errors at run time) or "program"
    timing_us: dict[str, float] = field(default_factory=dict)  # median-free means per tick
    final_pose: list[float] = field(default_factory=list)
    truth: dict = field(default_factory=dict)  # the scene's ground truth, for reports only
    # joint -> fraction of ticks its torque was at the effort limit (joints that ever were):
    # a task asking more force than the arm has where it is
    saturation: dict[str, float] = field(default_factory=dict)

    @property
    def real_time_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf

    def as_dict(self) -> dict:
        """The summary as strict JSON values (non-finite numbers as None)."""
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["real_time_factor"] = self.real_time_factor
        return json_safe(d)


@contextmanager
def finishing(stop):
    """The clean-up after the loop (the robot closed, the logs ended, the recording
    flushed), which a stop must not cut short: the run may have ended, or be ending, when
    the signal comes. ``stop`` is in its FINISH mode for it (chamfer/stopping.py): a SIGTERM
    is ignored; a first Ctrl-C is noted and the clean-up goes on, a second abandons it."""
    stop.finish()
    yield


@contextmanager
def _stop_for():
    """The ``Stop`` a run's loop works with: the command's (``stops_on_signals``, turned
    back to stopping at once after the run), else the run's own for its span. A library
    caller's SIGTERM is not swallowed: once the files are closed it goes on to the handler
    that was there before (by default it ends the process); a Ctrl-C ends the run as
    ``interrupted``, as it always did."""
    stop = Stop.in_force()
    if stop is not None:
        try:
            yield stop
        finally:
            stop.done()
        return
    # a signal this process ignores (a pool worker's Ctrl-C, the parent's to handle) stays so
    taken = tuple(s for s in SIGNALS if signal.getsignal(s) is not signal.SIG_IGN)
    with stops_on_signals(taken, HOLD) as own:
        yield own
    if own.sigterm:
        signal.raise_signal(signal.SIGTERM)


def task_world(task, seed: int, scene_params: dict | None = None, robot: str | None = None):
    """The task's frame, its scene built for ``seed`` around ``robot`` (default: the
    task's) and the start pose (x, y, z, rz) in world coordinates: what the robot side
    needs, in process or in a servo emulator."""
    frame = TaskFrame(task.task_frame.origin, task.task_frame.yaw)
    params = dict(task.scene.params) | dict(scene_params or {})
    spec = resolve(robot or task.robot)
    scene = build_scene(task.scene.fixture, params, seed, tuple(frame.origin), robot=spec.scene_robot,
                        part=task.scene.part, fixture_file=task.scene.fixture_file, task_frame_yaw=frame.yaw)
    axes = ("x", "y", "z", "rz")
    start = tuple(frame.to_world(np.array([task.start.get(a, 0.0) for a in axes]), axes))
    return frame, scene, start


class Run:
    """One execution of a task: the scene built, the robot, the compiled program, the
    control law, the signal stage and the guards wired together; ``execute`` runs the
    1 kHz loop until a final state, a fault or ``max_time``.

    Parameters (all keyword-only but ``task``):
        task: a ``Task`` from ``load_task``.
        seed: draws the scene's hidden uncertainty (hole position, …) and the sensor
            noise; default the file's ``scene.seed``.
        controller: run every state under this law (a name or alias of
            reference/controllers.md), instead of the file's.
        robot: a robot name of chamfer/robots.py (``adeptone``, ``kinova``) instead of
            the file's ``robot:``.
        link: ``udp://HOST:PORT``: drive the robot through the servo link, not in process.
        max_time: stop after this much simulated time (s); default the task's.
        realtime: pace the loop to wall time (for watching a simulation live).
        telemetry: a ``chamfer.telemetry.Telemetry`` sink (event log, Rerun), told each
            tick and event.
        wrench_cutoff: the force/torque low-pass cutoff (Hz).
        profile: keep every tick's phase timings (``.profile``).
        inject: sensor faults, a scenario's ``inject`` list.
        scene_params: fixture parameters over the file's (a scenario's ``params``).

    Raises:
        ValueError, chamfer.robots.UnknownRobot: a scene or robot that cannot be built
            (``chamfer validate`` reports these as located errors first).

    Example::

        run = Run(load_task("tasks/peg_in_hole.yaml"), seed=3, max_time=20.0)
        result = run.execute()          # a RunResult
        assert result.outcome in ("accept", "fault", "timeout")
    """

    def __init__(self, task, *, seed: int | None = None, controller: str | None = None,
                 robot: str | None = None, link: str | None = None,
                 max_time: float | None = None, realtime: bool = False,
                 telemetry: Telemetry | None = None, wrench_cutoff: float = 50.0,
                 profile: bool = False, inject=(), scene_params: dict | None = None):
        self.task = task
        self.seed = task.scene.seed if seed is None else seed
        self.realtime = realtime
        self.telemetry = telemetry or Telemetry()
        # robot: the task's, or --robot; link: None (in process) or udp://127.0.0.1:PORT
        self.robot_name = resolve(robot or task.robot).name
        # A scenario may override scene parameters and inject sensor faults.
        self.frame, self.scene, start = task_world(task, self.seed, scene_params, self.robot_name)
        self.robot = ROBOTS[self.robot_name](self.scene, start, **({"link": link} if link else {}))
        try:
            self._wire(task, controller, wrench_cutoff, profile, inject, max_time)
        except BaseException:   # a stop (Ctrl-C) or an error in the set-up: the robot made is closed
            self.robot.close()
            raise

    def _wire(self, task, controller, wrench_cutoff, profile, inject, max_time) -> None:
        """The rest of the set-up, around the robot: kinematics, program, law, signals, guards."""
        r, model = self.robot, self.robot.model
        self.kin = task_kinematics(model, r.tool_frame, r.axis_rows, self.frame, getattr(r, "terms", None))
        program = compile_task(task)
        for var, param in task.scene_variables.items():  # the scene as built, not as written
            program.variables[var] = self.scene.params[param]
        self.executor = Executor(program, r.axes)
        self._wire_law(task.controller, controller, program)
        joint_names = (getattr(getattr(r, "description", None), "joints", None)
                       or [f"joint {k + 1}" for k in range(model.nv)])
        limits = (np.asarray(model.lowerPositionLimit, float), np.asarray(model.upperPositionLimit, float))
        self.signals = SignalStage(r.axes, signals=self.executor.env, rotation=self.frame.R6t,
                                   cutoff=wrench_cutoff, dt=r.dt, inject=inject, joint_limits=limits,
                                   law_rows=r.axis_rows)
        self.safety = SafetySupervisor(
            joint_limits=limits if model.nq == model.nv else None, joint_names=joint_names,
            prismatic=[j.shortname().startswith("JointModelP") for j in model.joints[1:]],
            joint_speeds=getattr(getattr(r, "description", None), "velocity_limit", None))
        self.guard = CommandGuard(r.effort_limit, joint_names)
        self.saturation = self.guard.saturation  # counted in the guard's pass over the command
        # After a fault the robot holds still (springs to where it stopped) this long
        # before the run ends, so the recording shows it come to rest.
        spec = task.controller
        self.hold = FaultHold([spec.stiffness[a] for a in r.axes], [spec.damping[a] for a in r.axes], 0.2)
        self.profiler = Profiler(keep=profile)
        self.max_time = max_time or task.max_time

    def _wire_law(self, spec, override: str | None, program) -> None:
        """The task's law (or ``--controller``), as this robot runs it (hardware/kinova.py:
        ``law_for``). States may name their own law (``controller:`` in a state); then a
        Switch holds them all and cross-fades at the change."""
        r = self.robot
        self.controller_name = override or getattr(r, "law_for", str)(spec.type)
        arm = (r.model, self.kin, r.dt, r.friction, r.effort_limit)
        own = {sp.controller for sp in program.states.values() if sp.controller} - {self.controller_name}
        if override is None and own:
            laws = {self.controller_name: spec.params} | {n: {} for n in own}
            self.controller = Switch(*arm, laws=laws, initial=self.controller_name)
            self.laws = LawSelector(self.controller, self.controller_name, self.executor)
        else:
            self.controller = CONTROLLERS[self.controller_name](*arm, **spec.params)
            self.laws = None

    @property
    def profile(self) -> list[tuple[int, ...]] | None:
        """Every tick's phase split (ns), when the run was made with ``profile=True``."""
        return self.profiler.splits

    def describe(self) -> RunInfo:
        """What telemetry is told about the run (it never sees the run itself)."""
        task, ctrl = self.task, self.controller
        return RunInfo(
            task=task.name, path=task.path, seed=self.seed, controller=self.controller_name,
            robot=self.robot_name, axes=tuple(self.robot.axes), states=tuple(self.executor.program.states),
            fixture=task.scene.fixture, scene_params=dict(task.scene.params),
            variables=self.executor.variables, frame_origin=tuple(self.frame.origin),
            frame_yaw=float(self.frame.yaw), signals=self.executor.env,
            model_pose=(lambda: ctrl.model_pose) if ctrl.model_pose is not None else None,
            start=dict(task.start))

    def execute(self) -> RunResult:
        """Run the loop once, to a final state, a fault, ``max_time`` or Ctrl-C/SIGTERM
        (then ``outcome`` is ``interrupted``); the robot is left safe either way. A signal
        before the loop has begun stops it as it begins; one after the loop has ended
        cannot cut the clean-up short (chamfer/stopping.py). Under ``stops_on_signals``
        the command decides what follows; otherwise a SIGTERM goes on to the handler
        before once the files are closed. Returns the ``RunResult``; a run is not
        restarted (make a new ``Run``)."""
        robot, kin, ctrl, ex, tel = self.robot, self.kin, self.controller, self.executor, self.telemetry
        sense, safety, guard, hold, laws = self.signals, self.safety, self.guard, self.hold, self.laws
        prof, clock = self.profiler, time.perf_counter_ns
        # telemetry's tick only when a sink listens (the base class's does nothing)
        tick = None if type(tel).tick is Telemetry.tick else tel.tick
        with _stop_for() as stop:
            stop.hold()   # until the loop has begun (its logs started) a signal waits for it
            outcome = stopped = state = None
            wall0 = time.perf_counter()
            try:  # from here on a stop (Ctrl-C, SIGTERM) or an error still ends the logs
                # The sinks' set-up (files, a viewer, the scene and layout of a recording)
                # before the robot's first reading: on hardware the first command follows
                # that reading by one tick, and the run's clock counts the loop alone.
                tel.open(self.describe(), self.robot.sim_view())
                robot.start()   # hardware takes commands from here: the loop follows at once
                wall0 = time.perf_counter()
                state = robot.read()
                signals = self._begin(state)
                stop.arm()
                while True:
                    t0 = clock()
                    state = robot.read()
                    t1 = clock()
                    kin.update(state.q, state.dq)
                    pose = kin.pose_values  # read once: pinocchio's kinematics converts it when read
                    t2 = clock()
                    sense.update(state.t, pose, kin.velocity_values, state.wrench, state.q, kin.J)
                    t3 = clock()
                    # the robot's own fault first (a lost link): its readings are stale then
                    reason = robot.fault or safety.check(signals, state.q, state.dq, sense.raw)
                    if reason and not ex.final:
                        ex.fault(reason, state.t)
                    t4 = clock()
                    if ex.final:
                        behaviour = hold.behaviour(kin.pose)
                        attractor = behaviour.attractor
                    else:
                        behaviour = ex.tick(signals, pose)
                        reason = guard.behaviour(behaviour, ex.state)
                        attractor = guard.attractor  # the list the guard checked
                        if reason:  # never handed on: the robot holds where it is
                            ex.fault(reason, state.t)
                            behaviour = hold.behaviour(kin.pose)
                            attractor = behaviour.attractor
                    sense.attractor(attractor)
                    if laws is not None:
                        laws.apply(state.q, state.dq)
                    t5 = clock()
                    tau = ctrl.compute(state.q, state.dq, sense.law_wrench, behaviour, state.load)
                    tau, reason = guard.check(tau)
                    if reason and not ex.final:
                        ex.fault(reason, state.t)
                    t6 = clock()
                    robot.write(tau)
                    t7 = clock()
                    prof.add((t0, t1, t2, t3, t4, t5, t6, t7))
                    if tick is not None:
                        tick(state.t, signals, behaviour, ex.state)
                    if ex.final:
                        outcome = ex.outcome
                        if hold.over(state.t, outcome):
                            break
                    if state.t >= self.max_time:  # a fault held to the end is still a fault
                        outcome = ex.outcome if ex.final else "timeout"
                        break
                    if self.realtime:  # pace simulated time to the wall clock
                        time.sleep(max(0.0, state.t - (time.perf_counter() - wall0)))
                stop.finish()   # still inside the try: a signal from here on waits for the files
            except KeyboardInterrupt as e:
                # Ctrl-C or SIGTERM: the robot holds where it is (in simulation: stops
                # stepping); the logs are completed and closed below.
                stop.mode = FINISH   # a store, not a call: no signal lands before it
                outcome, stopped = "interrupted", stop_reason(e)
            except Exception as e:  # a bug: the logs still end, saying so, and it propagates
                stop.mode = FINISH
                outcome, stopped = "error", f"internal error: {type(e).__name__}: {e}"
                raise
            finally:
                with finishing(stop):
                    wall = time.perf_counter() - wall0
                    robot.close()
                    result = self._result(outcome, stopped, state.t if state is not None else 0.0, wall)
                    tel.end(result.outcome, result.sim_time, result.fault)
                    tel.close()
        return result

    def _begin(self, state) -> dict:
        """The first tick: the law and the signals start from the robot's state, telemetry
        and the law switch subscribe to the executor, the program enters its initial state."""
        kin, ex, tel = self.kin, self.executor, self.telemetry
        # the robot where the task starts: the values the program reads as {robot: ...}
        if self.task.robot_variables:
            at_start = RobotAtPose(self.robot, kin, state.q)
            for var, name in self.task.robot_variables.items():
                ex.env[var] = at_start.value(name)
        kin.update(state.q, state.dq)
        self.controller.reset(state.q, state.dq)
        signals = self.signals.start(state.t, kin.pose, kin.velocity, state.wrench, state.q, kin.J)
        tel.start(state.t)
        ex.bind(event=tel.event, state=tel.state)
        if self.laws is not None:
            ex.bind(state=self.laws.changed)
        ex.start(signals, kin.pose.copy())
        return signals

    def _result(self, outcome: str, stopped: str | None, t: float, wall: float) -> RunResult:
        ex, ticks = self.executor, self.profiler.ticks
        fault, by = stopped, None
        if ex.outcome == "fault" and stopped is None:
            # the event that entered the fault state: the supervisor's has its reason
            ev = next((e for e in reversed(ex.events) if e.dest == ex.state), None)
            by = "supervisor" if ev is None or ev.reason else "program"
            fault = (ev.reason if ev is not None and ev.reason else
                     f"the program chose fault: event {ev.name!r} in state {ev.source!r}" if ev is not None
                     else "fault")
        return RunResult(
            task=self.task.name, seed=self.seed, controller=self.controller_name,
            outcome=outcome, sim_time=t, wall_time=wall, ticks=ticks,
            visited=list(ex.visited), events=[_event_dict(e) for e in ex.events],
            peak_force=self.signals.peak, fault=fault, fault_by=by, timing_us=self.profiler.means_us(),
            final_pose=[float(v) for v in self.kin.pose], truth=_plain(self.scene.truth),
            saturation=self.saturation.fractions(ticks))


def _plain(value):
    """JSON-ready copy: numpy arrays and scalars become lists and floats."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _event_dict(ev) -> dict:
    d = {"t": ev.t, "name": ev.name, "from": ev.source, "to": ev.dest,
         "values": {k: float(v) for k, v in (ev.values or {}).items()}}
    if ev.reason is not None:
        d["reason"] = ev.reason
    return d
