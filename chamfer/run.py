"""The run loop: one task on one robot, tick by tick (DESIGN.md, "One tick").

    read → kinematics → signals → safety → automaton (detectors, events, behaviour)
         → controller → write → telemetry

Data flows one way through the tick. Each phase is timed, so the summary (and
``bench/tick.py``) can show where the microseconds go.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from chamfer.automata import Executor, compile_task
from chamfer.automata.signals import WRENCH, attractor_name, velocity_name
from chamfer.controllers import REGISTRY as CONTROLLERS
from chamfer.controllers import Behaviour, Kinematics, TaskFrame
from chamfer.controllers.switch import Switch
from chamfer.hardware import ROBOTS
from chamfer.scenes import build_scene

from .faults import Injector
from .feasibility import RobotAtPose
from .safety import SafetySupervisor
from .telemetry import Telemetry

PHASES = ("physics", "kinematics", "signals", "safety", "automaton", "controller")


@dataclass
class RunResult:
    task: str
    seed: int
    controller: str
    outcome: str  # accept | fault | timeout | interrupted
    sim_time: float
    wall_time: float
    ticks: int
    visited: list[str]
    events: list[dict]
    peak_force: float
    fault: str | None = None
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
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["real_time_factor"] = self.real_time_factor
        return d


def task_world(task, seed: int, scene_params: dict | None = None):
    """The task's frame, its scene built for ``seed`` and the start pose (x, y, z, rz) in
    world coordinates: what the robot side needs, in process or in a servo emulator."""
    frame = TaskFrame(task.task_frame.origin, task.task_frame.yaw)
    params = dict(task.scene.params) | dict(scene_params or {})
    scene = build_scene(task.scene.fixture, params, seed, tuple(frame.origin),
                        part=task.scene.part, fixture_file=task.scene.fixture_file)
    axes = ("x", "y", "z", "rz")
    start = tuple(frame.to_world(np.array([task.start.get(a, 0.0) for a in axes]), axes))
    return frame, scene, start


class Run:
    """Everything one execution of a task needs, wired together."""

    def __init__(self, task, *, seed: int | None = None, controller: str | None = None,
                 robot: str | None = None, link: str | None = None,
                 max_time: float | None = None, realtime: bool = False,
                 telemetry: Telemetry | None = None, wrench_cutoff: float = 50.0,
                 profile: bool = False, inject=(), scene_params: dict | None = None):
        self.task = task
        self.seed = task.scene.seed if seed is None else seed
        self.realtime = realtime
        # With profile=True every tick's phase split (ns) is kept, for bench/tick.py.
        self.profile: list[tuple[int, ...]] | None = [] if profile else None
        self.telemetry = telemetry or Telemetry()
        # A scenario may override scene parameters and inject sensor faults.
        self.frame, self.scene, start = task_world(task, self.seed, scene_params)
        # robot: the task's, or --robot; link: None (in process) or udp://127.0.0.1:PORT
        self.robot_name = robot or task.robot
        self.robot = ROBOTS[self.robot_name](self.scene, start, **({"link": link} if link else {}))
        self.axes = self.robot.axes
        self.kin = Kinematics(self.robot.model, self.robot.tool_frame, self.robot.axis_rows, self.frame)

        spec = task.controller
        program = compile_task(task)
        for var, param in task.scene_variables.items():  # the scene as built, not as written
            program.variables[var] = self.scene.params[param]
        # a robot may run a task's law as its own equivalent (hardware/kinova.py: laws)
        self.controller_name = controller or getattr(self.robot, "law_for", str)(spec.type)
        arm = (self.robot.model, self.kin, self.robot.dt, self.robot.friction, self.robot.effort_limit)
        # States may name their own law (`controller:` in a state); then a Switch holds
        # them all and cross-fades at the change. `--controller` runs everything under one.
        state_laws = {sp.controller for sp in program.states.values() if sp.controller}
        if controller is None and state_laws - {self.controller_name}:
            laws = {self.controller_name: spec.params} | {n: {} for n in state_laws - {self.controller_name}}
            self.controller = Switch(*arm, laws=laws, initial=self.controller_name)
            self._switch: Switch | None = self.controller
        else:
            self.controller = CONTROLLERS[self.controller_name](*arm, **spec.params)
            self._switch = None
        self.executor = Executor(program, self.axes)
        model = self.robot.model
        self._joint_names = (getattr(getattr(self.robot, "description", None), "joints", None)
                             or [f"joint {k + 1}" for k in range(model.nv)])
        self._joint_lo = np.asarray(model.lowerPositionLimit, float)
        self._joint_hi = np.asarray(model.upperPositionLimit, float)
        self.safety = SafetySupervisor(
            joint_limits=(self._joint_lo, self._joint_hi) if model.nq == model.nv else None,
            joint_names=self._joint_names,
            prismatic=[j.shortname().startswith("JointModelP") for j in model.joints[1:]])
        self.max_time = max_time or task.max_time
        # After a fault the robot holds still (springs to where it stopped) this long
        # before the run ends, so the recording shows it come to rest.
        self.fault_hold = 0.2
        # First-order low-pass on the sensed wrench (contact forces from a stiff simulated
        # contact, like a real F/T sensor, are noisy at 1 kHz).
        self.alpha = 1.0 - math.exp(-2 * math.pi * wrench_cutoff * self.robot.dt)
        self.injector = Injector(inject, self.robot.dt) if inject else None
        self._wrench_rows = list(self.robot.axis_rows)
        self._velocity_names = [velocity_name(a) for a in self.axes]
        self._attractor_names = [attractor_name(a) for a in self.axes]
        # the tool's turning room about z (rz_room_up/down): its wrist (found at the first
        # tick) against the wrist's position limits
        self._rz_row = self.axes.index("rz") if "rz" in self.axes else None
        self._wrist = None  # found at the first tick
        self._hold_stiffness = np.array([spec.stiffness[a] for a in self.axes])
        self._hold_damping = np.array([spec.damping[a] for a in self.axes])

    def execute(self) -> RunResult:
        robot, kin, ctrl, ex, tel = self.robot, self.kin, self.controller, self.executor, self.telemetry
        R6t = self.frame.R6t
        wrench = np.zeros(6)
        # The executor's own environment is the signal set: filled in place, never copied.
        signals: dict[str, float] = ex.env
        totals = [0] * len(PHASES)
        peak = 0.0  # N, of the filtered contact force (without injected sensor faults)
        contact = np.zeros(3)
        outcome = None
        fault_reason = None
        hold: Behaviour | None = None
        hold_until: float | None = None
        ticks = 0
        profile = self.profile
        switch, default_law = self._switch, self.controller_name
        injector = self.injector
        clock = time.perf_counter_ns
        at_limit = 0.999 * robot.effort_limit
        saturated = np.zeros(len(at_limit), dtype=np.int64)
        wall0 = time.perf_counter()

        state = robot.read()
        # the robot where the task starts: the values the program reads as {robot: ...}
        if self.task.robot_variables:
            at_start = RobotAtPose(robot, kin, state.q)
            for var, name in self.task.robot_variables.items():
                ex.env[var] = at_start.value(name)
        kin.update(state.q, state.dq)
        ctrl.reset(state.q, state.dq)
        wrench[:] = R6t @ state.wrench
        if self._rz_row is not None:
            # the wrist: most yaw per metre of tool travel (a SCARA's j1 and j2 turn the
            # tool too, but carry it round; the wrist turns it in place)
            J = kin.J
            travel = np.linalg.norm(J[[i for i, a in enumerate(self.axes) if a in ("x", "y", "z")]], axis=0)
            self._wrist = int(np.argmax(np.abs(J[self._rz_row]) / (travel + 1e-3)))
        self._fill(signals, state.t, kin, wrench)
        self._rz_room(signals, state.q, kin)
        signals.update(zip(self._attractor_names, kin.pose.tolist()))  # attractor at the tool
        ex.start(signals, kin.pose.copy())
        tel.start(self)
        try:
            while True:
                t0 = clock()
                state = robot.read()
                t1 = clock()
                kin.update(state.q, state.dq)
                t2 = clock()
                raw = R6t @ state.wrench
                if injector is not None:
                    # the peak is the part's, not the faked sensor's: filter the truth too
                    contact += self.alpha * (raw[:3] - contact)
                    injector(state.t, raw)
                wrench += self.alpha * (raw - wrench)
                self._fill(signals, state.t, kin, wrench)
                self._rz_room(signals, state.q, kin)
                f = signals["f_norm"] if injector is None else math.sqrt(contact @ contact)
                if f > peak:
                    peak = f
                t3 = clock()
                n_events = len(ex.events)
                # the robot's own fault first (a lost link): its readings are stale then
                reason = robot.fault or self.safety.check(signals, state.q, state.dq)
                if reason:
                    if not ex.final:
                        fault_reason = reason
                        ex.fault(reason, state.t)
                    if not math.isfinite(wrench.sum()):
                        wrench[:] = 0.0  # a bad reading must not poison the filter
                t4 = clock()
                if ex.final:
                    if hold is None:
                        hold = Behaviour.hold(kin.pose.copy(), self._hold_stiffness, self._hold_damping)
                    behaviour = hold
                else:
                    behaviour = ex.tick(signals, kin.pose)
                signals.update(zip(self._attractor_names, behaviour.attractor.tolist()))
                if switch is not None:
                    law = ex.controller or default_law
                    if law != switch.active_name:
                        switch.select(law, state.q, state.dq)
                t5 = clock()
                tau = ctrl.compute(state.q, state.dq, wrench[self._wrench_rows], behaviour, state.load)
                t6 = clock()
                robot.write(tau)
                t7 = clock()
                saturated += np.abs(tau) >= at_limit
                ticks += 1
                split = ((t1 - t0) + (t7 - t6), t2 - t1, t3 - t2, t4 - t3, t5 - t4, t6 - t5)
                totals = [a + b for a, b in zip(totals, split)]
                if profile is not None:
                    profile.append(split)
                if len(ex.events) != n_events:
                    for ev in ex.events[n_events:]:
                        tel.event(ev)
                tel.tick(state.t, signals, behaviour, ex.state)

                if ex.final:
                    outcome = ex.outcome
                    if hold_until is None:
                        hold_until = state.t + (self.fault_hold if outcome == "fault" else 0.0)
                    if state.t >= hold_until:
                        break
                if state.t >= self.max_time:
                    outcome = "timeout"
                    break
                if self.realtime:
                    lag = state.t - (time.perf_counter() - wall0)
                    if lag > 0:
                        time.sleep(lag)
        except KeyboardInterrupt:
            # Ctrl-C: the robot holds where it is (in simulation: stops stepping); the
            # logs are flushed by telemetry.close() below.
            outcome = "interrupted"
            fault_reason = "interrupted by the user"
        finally:
            wall = time.perf_counter() - wall0
            robot.close()
            tel.close()
        return RunResult(
            task=self.task.name, seed=self.seed, controller=self.controller_name,
            outcome=outcome, sim_time=state.t, wall_time=wall, ticks=ticks,
            visited=list(ex.visited), events=[_event_dict(e) for e in ex.events],
            peak_force=peak, fault=fault_reason,
            timing_us={k: v / 1e3 / max(ticks, 1) for k, v in zip(PHASES, totals)},
            final_pose=[float(v) for v in kin.pose], truth=_plain(self.scene.truth),
            saturation=self._saturation(saturated, ticks))

    def _saturation(self, counts, ticks) -> dict[str, float]:
        return {n: int(c) / ticks for n, c in zip(self._joint_names, counts) if c and ticks}

    def _rz_room(self, signals, q, kin) -> None:
        """rz_room_up/down: the tool's turn about z left before the wrist's limits (its
        joint's room over its share of the tool's yaw rate)."""
        if self._wrist is None:
            return
        k = self._wrist
        rate = float(kin.J[self._rz_row, k])
        if rate == 0.0:  # the wrist no longer turns the tool (a singular pose)
            signals["rz_room_up"] = signals["rz_room_down"] = 0.0
            return
        up, down = self._joint_hi[k] - q[k], q[k] - self._joint_lo[k]
        if rate < 0:
            up, down = down, up
        signals["rz_room_up"], signals["rz_room_down"] = up / abs(rate), down / abs(rate)

    def _fill(self, signals, t, kin, wrench):
        """The flat signal set the detectors read (automata/signals.py names them)."""
        signals["t"] = t
        signals.update(zip(self.axes, kin.pose.tolist()))
        signals.update(zip(self._velocity_names, kin.velocity.tolist()))
        w = wrench.tolist()
        signals.update(zip(WRENCH, w))
        signals["f_norm"] = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])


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
    return {"t": ev.t, "name": ev.name, "from": ev.source, "to": ev.dest,
            "values": {k: float(v) for k, v in (ev.values or {}).items()}}
