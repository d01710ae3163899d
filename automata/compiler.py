"""Compile a ``Task`` into a ``Program``: flat per-state runtime tables the executor runs.

Each state gets its chain of ancestors, its per-axis stiffness/damping/force (the
controller defaults overridden by every state on the chain), its skill class and
parameters, entry and exit actions, its initial choices, and its transitions grouped by
event in the order they are tried: higher ``priority`` first, then file order.

Why no ``transitions`` HierarchicalMachine at run time (the first version used one):
the language needs deep and shallow history, conditional initial substates (004 Fig.
5.5), ``reset``, and the statechart order exit → transition actions → entry, none of
which that library has; and its trigger costs 60–140 µs. The executor's own dispatch
over these tables is a few dozen lines and costs a few µs per event.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..skills import REGISTRY as SKILLS
from ..skills import Skill
from . import detectors as det
from .expressions import Expr
from .schema import DetectorSpec, StateSpec, Task

FAULT_STATE = "fault"


@dataclass
class TransitionProgram:
    event: str
    source: str          # path of the state that owns it
    dest: str            # path
    guard: Expr | None
    actions: list
    history: str | None  # None, "shallow", "deep"
    priority: int = 0
    loc: Any = None

    @property
    def resume(self) -> bool:
        return self.history is not None


@dataclass
class StateProgram:
    path: str
    name: str
    parent: str | None
    children: list[str]
    initial: str | None                     # path of the default initial child
    initial_choices: list[tuple[Any, str]]  # (guard fn or None, child path)
    final: bool
    skill_cls: type[Skill] | None
    skill_params: dict[str, Any]            # values, or Expr evaluated on entry
    stiffness: np.ndarray
    damping: np.ndarray
    force: np.ndarray
    force_mask: np.ndarray
    events: list[str]            # events of this state's own transitions, in file order
    entry: list = field(default_factory=list)
    exit: list = field(default_factory=list)
    transitions: list[TransitionProgram] = field(default_factory=list)
    by_event: dict[str, list[TransitionProgram]] = field(default_factory=dict)
    chain: tuple[str, ...] = ()  # root ... self
    controller: str | None = None  # the law while active: its own, else its parent's
    modifiers: dict[str, dict[str, Any]] = field(default_factory=dict)  # wiggle: its params
    # stiffness, damping, spring cap and force setpoints written as expressions, evaluated
    # on entry: {("stiffness", axis index): Expr}; their entries in ``stiffness``,
    # ``damping``, ``max_spring_force``, ``force`` are NaN until then
    gain_exprs: dict[tuple[str, int], Expr] = field(default_factory=dict)
    # where each is written in the task file (a fault on entry cites it)
    gain_locs: dict[tuple[str, int], Any] = field(default_factory=dict)
    # the spring's cap per axis (N, N·m; inf: none), inherited like the stiffness; None
    # where no axis has one (chamfer/behaviour.py ``held_attractor``)
    max_spring_force: np.ndarray | None = None

@dataclass
class Program:
    axes: tuple[str, ...]
    states: dict[str, StateProgram]          # by path
    by_name: dict[str, str]                  # state name -> path
    transitions: list[TransitionProgram]
    detectors: dict[str, DetectorSpec]
    variables: dict[str, Any]
    initial: str                             # path
    # the controller's stiffness and damping per axis: what the fault state stands in with
    # where its own gain expressions fail (Executor.fault)
    hold_gains: dict[str, tuple[float, ...]] = field(default_factory=dict)

    def make_detector(self, event: str):
        spec = self.detectors[event]
        return det.REGISTRY[spec.kind](event, spec.options)


def frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _capped(cap: np.ndarray, exprs: dict) -> bool:
    """Whether some axis has a spring cap: a value, or an expression still to evaluate."""
    return bool(np.isfinite(cap).any()) or any(sect == "max_spring_force" for sect, _ in exprs)


def compile_task(task: Task) -> Program:
    axes = tuple(task.axes)
    idx = {a: i for i, a in enumerate(axes)}
    ctrl = task.controller
    states: dict[str, StateProgram] = {}
    specs: dict[str, StateSpec] = {}

    def visit(st: StateSpec, parent: StateProgram | None) -> None:
        b = st.behaviour
        if parent is None:
            stiff = np.array([ctrl.stiffness[a] for a in axes], float)
            damp = np.array([ctrl.damping[a] for a in axes], float)
            force, mask = np.zeros(len(axes)), np.zeros(len(axes), bool)
            exprs, locs, cap = {}, {}, np.full(len(axes), np.inf)
        else:
            stiff, damp = parent.stiffness.copy(), parent.damping.copy()
            force, mask = parent.force.copy(), parent.force_mask.copy()
            exprs, locs = dict(parent.gain_exprs), dict(parent.gain_locs)
            cap = parent.max_spring_force.copy() if parent.max_spring_force is not None else np.full(len(axes), np.inf)
        if b:
            for sect, arr in (("stiffness", stiff), ("damping", damp), ("max_spring_force", cap)):
                for a, v in getattr(b, sect).items():
                    exprs.pop((sect, idx[a]), None)
                    if isinstance(v, Expr):
                        exprs[sect, idx[a]], v = v, np.nan
                        locs[sect, idx[a]] = b.locs.get(f"{sect}.{a}", b.loc)
                    arr[idx[a]] = v
            for a, v in b.force.items():
                exprs.pop(("force", idx[a]), None)
                if isinstance(v, Expr):
                    exprs["force", idx[a]], v = v, np.nan
                    locs["force", idx[a]] = b.locs.get(f"force.{a}", b.loc)
                force[idx[a]] = v
                mask[idx[a]] = True
        events = list(dict.fromkeys(tr.on for tr in st.transitions))
        prefix = st.path + "." if st.states else ""
        sp = StateProgram(
            path=st.path, name=st.name, parent=parent.path if parent else None,
            children=[c.path for c in st.states.values()],
            initial=prefix + st.initial if st.initial else None,
            initial_choices=[(g.fn if g is not None else None, prefix + c) for g, c, _ in st.initial_choices],
            final=st.final,
            # a wiggle without a skill wiggles about the entry pose
            skill_cls=SKILLS[b.skill] if b and b.skill else SKILLS["hold"] if b and b.modifiers else None,
            skill_params=dict(b.params) if b else {},
            stiffness=frozen(stiff), damping=frozen(damp), force=frozen(force),
            force_mask=frozen(mask), events=events, entry=list(st.entry), exit=list(st.exit),
            chain=(parent.chain if parent else ()) + (st.path,),
            controller=st.controller or (parent.controller if parent else None),
            modifiers=dict(b.modifiers) if b else {}, gain_exprs=exprs,
            gain_locs={k: locs[k] for k in exprs},
            max_spring_force=frozen(cap) if _capped(cap, exprs) else None)
        states[st.path] = sp
        specs[st.path] = st
        for c in st.states.values():
            visit(c, sp)

    for s in task.states.values():
        visit(s, None)
    by_name = {sp.name: path for path, sp in states.items()}

    transitions: list[TransitionProgram] = []
    for path, sp in states.items():
        for tr in specs[path].transitions:
            tp = TransitionProgram(tr.on, path, by_name[tr.to], tr.guard, list(tr.actions),
                                   tr.history, tr.priority or 0, tr.loc)
            sp.transitions.append(tp)
            transitions.append(tp)
        for ev in sp.events:
            # stable sort: equal priorities keep file order (the loader has proved that
            # equal-priority transitions on one event never both hold)
            sp.by_event[ev] = sorted((t for t in sp.transitions if t.event == ev),
                                     key=lambda t: -t.priority)
    hold_gains = {"stiffness": tuple(float(ctrl.stiffness[a]) for a in axes),
                  "damping": tuple(float(ctrl.damping[a]) for a in axes)}
    return Program(axes, states, by_name, transitions, dict(task.detectors),
                   dict(task.variables), by_name[task.initial], hold_gains)
