"""Run a compiled Program tick by tick.

Per tick (``tick``): copy the signals into the environment, set ``t_state``, update
only the detectors of the active states (leaf first, then its ancestors), fire a
``transitions`` trigger only when a detector fires (a trigger costs ~60 µs; the quiet
path costs a few µs), then return the active Behaviour: the skill's attractor, the
state's per-axis stiffness/damping (controller defaults overridden by the states on the
active chain), force setpoints from ``force:`` and from ``skill.axis_forces()``.

Skills: entering a state creates its skill and starts it at the current pose; leaving
suspends it; a ``resume: true`` transition into a state whose skill was suspended resumes
that instance instead (004 Fig. 5.8). A state without a skill holds the pose it was
entered at.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..controllers.behaviour import Behaviour
from ..skills import REGISTRY as SKILLS
from .compiler import (FAULT_STATE, FAULT_TRIGGER, START_TRIGGER, Program, build_machine,
                       trigger_name)
from .signals import signal_names


@dataclass
class Event:
    name: str
    t: float
    source: str | None
    dest: str | None
    values: dict = field(default_factory=dict)  # floats: the signal values it saw
    reason: str | None = None                   # why, for supervisor faults


class _Done:
    """The built-in ``done`` event: fires once when the owning state's skill is done."""

    def __init__(self, ex: "Executor", path: str):
        self.ex, self.path, self.fired, self.values = ex, path, False, {}

    def reset(self, t):
        self.fired = False

    def update(self, env):
        if self.fired:
            return False
        sk = self.ex._skills.get(self.path)
        if sk is not None and sk.done:
            self.fired = True
            self.values = {"t": env["t"]}
            return True
        return False


class _Model:
    """The transitions model (kept apart from the executor so that trigger names can
    never shadow executor attributes)."""


class Executor:
    def __init__(self, program: Program, axes=None):
        self.program = p = program
        self.axes = tuple(axes) if axes is not None else p.axes
        if self.axes != p.axes:
            raise ValueError(f"executor axes {self.axes} differ from the task's {p.axes}")
        self._idx = {a: i for i, a in enumerate(self.axes)}
        self.env: dict = dict.fromkeys(signal_names(self.axes), 0.0)
        self.env.update(p.variables)
        self._var_names = tuple(p.variables)
        self._snapshot = ("t",) + self.axes + ("fx", "fy", "fz", "tx", "ty", "tz", "f_norm")
        self.events: list[Event] = []
        self.visited: list[str] = []
        self.final = False
        self.outcome: str | None = None
        self._t = 0.0
        self._pose = np.zeros(len(self.axes))
        self._resume = False
        self._skills: dict = {}       # path -> running or suspended skill instance
        self._entered: dict[str, float] = {}
        # detector instances per state (reset on entry of that state)
        self._dets = {}
        for path, sp in p.states.items():
            self._dets[path] = [(ev, _Done(self, path) if ev == "done" else p.make_detector(ev))
                                for ev in sp.events]
        self._active: list = []
        self._leaf = None
        self._skill = None
        self._model = _Model()
        self._machine = build_machine(p, self._model, self)
        self._trigger = self._model.trigger

    # ------------------------------------------------------------------ public
    @property
    def state(self) -> str | None:
        s = self._model.state
        return None if s == "_init" else s

    @property
    def variables(self) -> dict[str, float]:
        return {k: self.env[k] for k in self._var_names}

    def start(self, signals: dict, pose: np.ndarray) -> None:
        """Enter the initial state at ``signals["t"]`` with the robot at ``pose``."""
        self.env.update(signals)
        self._t = signals["t"]
        self._pose = np.asarray(pose, float)
        self.env["t_state"] = 0.0
        self._trigger(START_TRIGGER)
        self._refresh()

    def tick(self, signals: dict, pose: np.ndarray) -> Behaviour:
        env = self.env
        if signals is not env:  # the run loop fills env itself: nothing to copy
            env.update(signals)
        t = signals["t"]
        env["t_state"] = t - self._t_leaf
        self._pose = pose
        fired = None
        try:
            for ev, d in self._active:
                if d.update(env):
                    if fired is None:
                        fired = [(ev, d)]
                    else:
                        fired.append((ev, d))
        except ArithmeticError as e:
            self.fault(f"expression error: {e}", t)
            fired = None
        if fired:
            try:
                self._fire(fired, t)
            except ArithmeticError as e:  # a guard or action that divides by zero, ...
                self.fault(f"expression error: {e}", t)
        sk = self._skill
        att, vel = sk.update(t)
        af = sk.axis_forces()
        if af:
            force, mask = self._force.copy(), self._mask.copy()
            for ax, v in af.items():
                i = self._idx[ax]
                force[i] = v
                mask[i] = True
        else:
            force, mask = self._force, self._mask
        return Behaviour(att, vel, self._stiff, self._damp, force, mask)

    def fault(self, reason: str, t: float) -> None:
        """Safety supervisor: go to ``fault`` from anywhere; recorded as an event."""
        if self.outcome == "fault":
            return
        self._t = t
        src = self.state
        self._trigger(FAULT_TRIGGER)
        env = self.env
        snap = {k: float(env[k]) for k in self._snapshot}
        self.events.append(Event("fault", t, src, self.state, snap, reason=str(reason)))
        self._refresh()

    # ------------------------------------------------------------ internals
    def _fire(self, fired, t):
        self._t = t
        for ev, d in fired:
            src = self._model.state
            if self._trigger(trigger_name(ev)):
                self.events.append(Event(ev, t, src, self._model.state, dict(d.values)))
                self._refresh()
                return
            self._resume = False

    def _refresh(self) -> None:
        """Cache the active chain's detectors, skill and per-axis arrays."""
        p = self.program
        leaf = self._model.state
        sp = p.states[leaf]
        self._leaf = leaf
        self._t_leaf = self._entered.get(leaf, self._t)
        self._active = [x for path in reversed(sp.chain) for x in self._dets[path]]
        self._skill = next(self._skills[path] for path in reversed(sp.chain)
                           if path in self._skills)
        self._stiff, self._damp = sp.stiffness, sp.damping
        self._force, self._mask = sp.force, sp.force_mask
        self._resume = False

    def _set_resume(self) -> None:
        self._resume = True

    def _enter(self, path: str) -> None:
        t = self._t
        sp = self.program.states[path]
        self.visited.append(path)
        self._entered[path] = t
        for _, d in self._dets[path]:
            d.reset(t)
        old = self._skills.get(path)
        if sp.skill_cls is not None and self._resume and old is not None and old.started:
            old.resume(t)
        else:
            states = self.program.states
            inherits = any(states[a].skill_cls is not None for a in sp.chain[:-1])
            cls = sp.skill_cls or (None if inherits else SKILLS["hold"])
            if cls is not None:
                sk = cls(**sp.skill_params)
                sk.start(self._pose, t)
                self._skills[path] = sk
            else:
                self._skills.pop(path, None)
        if sp.final:
            self.final = True
            self.outcome = sp.name  # "accept" or "fault" (the loader requires both)
        else:
            self.final = False
            self.outcome = None

    def _exit(self, path: str) -> None:
        sk = self._skills.get(path)
        if sk is not None:
            sk.suspend(self._t)
