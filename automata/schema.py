"""Typed form of a task file, as the loader returns it. All values are SI floats."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from .errors import TaskError
from .expressions import Assignment, Expr

SEPARATOR = "."  # nesting separator of state paths ("search.boundary"); never in a name


@dataclass(frozen=True, init=False)
class Loc:
    """Where something was written: 1-based line and column. ``text`` is the column where a
    scalar's text starts when it is written on one line exactly as read (plain, or quoted
    without escapes), so that a character inside it can be pointed at."""

    file: str
    line: int
    col: int
    text: int | None = field(default=None, compare=False)

    def __init__(self, file: str, line: int, col: int, text: int | None = None):
        # the fields written into the instance's dict, as the frozen dataclass's own
        # __init__ does one object.__setattr__ at a time: a quarter of the cost (the
        # loader makes two for every key of a task file)
        d = self.__dict__
        d["file"], d["line"], d["col"], d["text"] = file, line, col, text

    def at(self, offset: int | None) -> "Loc":
        """The place of the value's character ``offset`` (its start when not known)."""
        if offset is None or self.text is None:
            return self
        return Loc(self.file, self.line, self.text + offset)

    def error(self, message: str) -> TaskError:
        return TaskError(self.file, self.line, self.col, message)


@dataclass
class ControllerSpec:
    type: str
    stiffness: dict[str, float]  # per axis, every axis present
    damping: dict[str, float]
    loc: Loc | None = None
    params: dict[str, Any] = field(default_factory=dict)  # extra keyword args (SI or names)
    locs: dict[str, Loc] = field(default_factory=dict)   # "stiffness.<axis>", "damping.<axis>", each param


@dataclass
class TaskFrameSpec:
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)  # world position [m]
    yaw: float = 0.0                                      # about world z [rad]


@dataclass
class SceneSpec:
    fixture: str | None = None
    seed: int | None = None
    params: dict[str, float] = field(default_factory=dict)
    param_kinds: dict[str, str] = field(default_factory=dict)
    # the user's own files (automata/scene.py): SI values, absolute paths; None: built-in
    part: dict[str, Any] | None = None
    fixture_file: dict[str, Any] | None = None
    # where each scene value was written ("fixture", "part.mesh", "params.hole_diameter")
    locs: dict[str, Loc] = field(default_factory=dict)


@dataclass
class DetectorSpec:
    name: str
    kind: str          # key in detectors.REGISTRY
    options: dict[str, Any]  # parsed by the detector class (expressions compiled)
    loc: Loc


@dataclass
class BehaviourSpec:
    skill: str | None = None
    # SI floats, strings (axis names), or Expr evaluated when the state is entered
    params: dict[str, Any] = field(default_factory=dict)
    force: dict[str, float | Expr] = field(default_factory=dict)  # per-axis force setpoints
    stiffness: dict[str, float] = field(default_factory=dict)  # overrides of the controller
    damping: dict[str, float] = field(default_factory=dict)
    # the most the spring may pull with, per axis (N, N·m; none: no cap): ``held_attractor``
    max_spring_force: dict[str, float] = field(default_factory=dict)
    # added on top of the skill's attractor, by name (wiggle): their params as above
    modifiers: dict[str, dict[str, Any]] = field(default_factory=dict)
    loc: Loc | None = None
    # where each value was written: "params.<name>", "force.<axis>" (a template's own line)
    locs: dict[str, Loc] = field(default_factory=dict)


@dataclass(frozen=True)
class Reset:
    """``reset(state)`` in a ``do:`` list: forget that state's suspended skills and its
    history, so the next entry starts it afresh even through ``resume``/``history``."""

    text: str
    state: str
    loc: Loc | None = None


Action = Assignment | Reset


@dataclass
class TransitionSpec:
    on: str                      # event: a detector name or "done"
    to: str                      # destination state name
    guard: Expr | None = None    # ``if:``
    actions: list[Action] = field(default_factory=list)  # ``do:``
    resume: bool = False         # short for history: deep
    history: str | None = None   # None (fresh entry), "shallow" or "deep"
    priority: int | None = None  # higher first among transitions on one event
    loc: Loc | None = None
    on_loc: Loc | None = None
    to_loc: Loc | None = None


@dataclass
class StateSpec:
    name: str
    path: str                    # "search" or "search.boundary"
    behaviour: BehaviourSpec | None = None
    transitions: list[TransitionSpec] = field(default_factory=list)
    final: bool = False
    states: dict[str, "StateSpec"] = field(default_factory=dict)  # children
    initial: str | None = None   # child entered first (the unguarded default choice)
    # ``initial: [{if: guard, to: child}, ..., {to: child}]``: the first whose guard holds
    initial_choices: list[tuple[Expr | None, str, Loc]] = field(default_factory=list)
    entry: list[Action] = field(default_factory=list)   # ``entry:`` actions
    exit: list[Action] = field(default_factory=list)    # ``exit:`` actions
    controller: str | None = None  # the law while active (None: the parent's, the task's)
    loc: Loc | None = None

    def walk(self):
        yield self
        for c in self.states.values():
            yield from c.walk()


@dataclass
class Expect:
    outcome: str | None = None
    time_below: float | None = None
    peak_force_below: float | None = None
    visited: list[str] = field(default_factory=list)
    events: list[str] = field(default_factory=list)
    # a statistical scenario's (trials: N): the success rate's one-sided lower confidence
    # bound must reach at_least, (at_least, confidence); the cycle-time limits, seconds
    success_rate: tuple[float, float] | None = None
    time_mean_below: float | None = None
    time_p95_below: float | None = None
    exact: bool = False     # visited is the whole path, not a subsequence of it
    # seed -> the whole path that seed takes (a scenario whose seeds take different paths)
    paths: dict[int, list[str]] = field(default_factory=dict)
    # an expectation given per robot: key (time_below, visited, outcome, ...) -> robot ->
    # value; the field above holds the file's robot's
    per_robot: dict[str, dict[str, Any]] = field(default_factory=dict)

    def on(self, robot: str | None) -> "Expect":
        """These expectations on ``robot`` (None: the file's own): each per-robot one
        becomes that robot's value, or is not checked (None, an empty list) where the
        file gives that robot none; ``exact`` goes with the visited list it makes exact."""
        if robot is None or not self.per_robot:
            return self
        held = {k: per.get(robot, {"visited": [], "events": [], "paths": {}}.get(k))
                for k, per in self.per_robot.items()}
        exact = bool(held.pop("exact", self.exact)) and bool(held.get("visited", self.visited))
        return replace(self, **held, exact=exact)


@dataclass(frozen=True)
class Injection:
    """A fault injected into the sensed wrench (task axes) from ``at`` for ``duration``:
    the component ``signal`` (fx ... tz) is set to ``value`` or has ``add`` added (NaN
    is a value: a dead sensor). Before filtering, as a real sensor fault would be."""

    at: float
    duration: float
    signal: str
    value: float | None = None
    add: float | None = None


@dataclass
class ScenarioSpec:
    name: str
    seeds: list[int] = field(default_factory=list)
    trials: int | None = None  # a statistical scenario: judged by its rate over the seeds
    params: dict[str, float] = field(default_factory=dict)  # scene parameter overrides
    expect: Expect = field(default_factory=Expect)
    inject: list[Injection] = field(default_factory=list)
    loc: Loc | None = None


@dataclass
class Task:
    name: str
    robot: str
    axes: tuple[str, ...]
    controller: ControllerSpec
    scene: SceneSpec
    task_frame: TaskFrameSpec
    start: dict[str, float]
    variables: dict[str, Any]       # SI floats, booleans, strings, tuples (lists)
    variable_kinds: dict[str, str]
    detectors: dict[str, DetectorSpec]
    initial: str
    states: dict[str, StateSpec]   # top level
    scenarios: list[ScenarioSpec]
    path: str = ""
    locs: dict[str, Loc] = field(default_factory=dict)  # top-level key -> where
    max_time: float = 120.0  # run-loop time limit [s] (``max_time:``)
    behaviours: dict[str, Loc] = field(default_factory=dict)  # templates, where defined
    used_templates: set[str] = field(default_factory=set)
    includes: list[str] = field(default_factory=list)  # files read through ``include:``
    # variables that start from a scene parameter (``layers: {scene: layers}``): the run
    # sets them from the parameters the scene is actually built with (scenario, --set)
    scene_variables: dict[str, str] = field(default_factory=dict)
    # variables that start from the robot (``room: {robot: rz_range}``,
    # automata/robot_values.py): the run measures them on the robot it builds
    robot_variables: dict[str, str] = field(default_factory=dict)

    @property
    def task_frame_origin(self) -> tuple[float, ...]:
        return self.task_frame.origin

    def all_states(self) -> dict[str, StateSpec]:
        """Every state at any depth, by name (names are unique across the task)."""
        out = {}
        for s in self.states.values():
            for d in s.walk():
                out[d.name] = d
        return out

    def start_pose(self):
        import numpy as np
        return np.array([self.start.get(a, 0.0) for a in self.axes])
