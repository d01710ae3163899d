"""Compile a ``Task`` into a ``Program``: per-state runtime tables plus the description of
a ``transitions`` HierarchicalMachine, which ``build_machine`` instantiates for one
executor (the machine's callbacks are bound to that executor).

Every source and destination is validated before the machine is built (transitions
itself only notices a bad name when the trigger fires). State paths use ``.`` as the
nesting separator (``search.boundary``); names never contain it (the loader checks).
Each event becomes one trigger ``ev_<event>``; guards (``if``) are conditions, ``do``
assignments are ``before`` callbacks. Two internal triggers: ``sys_start`` (from the
pseudo state ``_init`` to the task's initial state, so entering it runs the entry
callbacks like any other state) and ``sys_fault`` (from everywhere to ``fault``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from transitions.extensions.nesting import HierarchicalMachine, NestedState

from ..skills import REGISTRY as SKILLS
from ..skills import Skill
from . import detectors as det
from .errors import TaskError
from .expressions import Assignment, Expr
from .schema import SEPARATOR, DetectorSpec, StateSpec, Task

INIT_STATE = "_init"
START_TRIGGER = "sys_start"
FAULT_TRIGGER = "sys_fault"
FAULT_STATE = "fault"


def trigger_name(event: str) -> str:
    return "ev_" + event


class _State(NestedState):
    separator = SEPARATOR


class _Machine(HierarchicalMachine):
    state_cls = _State


@dataclass
class TransitionProgram:
    event: str
    source: str          # path
    dest: str            # path
    guard: Expr | None
    actions: list[Assignment]
    resume: bool
    loc: Any = None


@dataclass
class StateProgram:
    path: str
    name: str
    parent: str | None
    children: list[str]
    initial: str | None          # path of the initial child
    final: bool
    skill_cls: type[Skill] | None
    skill_params: dict[str, Any]
    # effective per-axis values for this state when it is the active leaf
    stiffness: np.ndarray
    damping: np.ndarray
    force: np.ndarray
    force_mask: np.ndarray
    events: list[str]            # events of this state's own transitions, in file order
    transitions: list[TransitionProgram] = field(default_factory=list)
    chain: tuple[str, ...] = ()  # root ... self


@dataclass
class Program:
    task: Task
    axes: tuple[str, ...]
    states: dict[str, StateProgram]          # by path
    by_name: dict[str, str]                  # state name -> path
    transitions: list[TransitionProgram]
    detectors: dict[str, DetectorSpec]
    variables: dict[str, float]
    initial: str                             # path
    machine_states: list[dict]

    def make_detector(self, event: str):
        spec = self.detectors[event]
        return det.REGISTRY[spec.kind](event, spec.options)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def compile_task(task: Task) -> Program:
    axes = tuple(task.axes)
    idx = {a: i for i, a in enumerate(axes)}
    ctrl = task.controller
    states: dict[str, StateProgram] = {}
    by_name: dict[str, str] = {}
    transitions: list[TransitionProgram] = []

    def visit(st: StateSpec, parent: StateProgram | None) -> dict:
        if SEPARATOR in st.name:
            raise st.loc.error(f"state name {st.name!r} must not contain {SEPARATOR!r}")
        b = st.behaviour
        if parent is None:
            stiff = np.array([ctrl.stiffness[a] for a in axes], float)
            damp = np.array([ctrl.damping[a] for a in axes], float)
            force, mask = np.zeros(len(axes)), np.zeros(len(axes), bool)
        else:
            stiff, damp = parent.stiffness.copy(), parent.damping.copy()
            force, mask = parent.force.copy(), parent.force_mask.copy()
        if b:
            for a, v in b.stiffness.items():
                stiff[idx[a]] = v
            for a, v in b.damping.items():
                damp[idx[a]] = v
            for a, v in b.force.items():
                force[idx[a]] = v
                mask[idx[a]] = True
        events = []
        for tr in st.transitions:
            if tr.on not in events:
                events.append(tr.on)
        sp = StateProgram(
            path=st.path, name=st.name, parent=parent.path if parent else None,
            children=[c.path for c in st.states.values()],
            initial=st.states[st.initial].path if st.initial else None, final=st.final,
            skill_cls=SKILLS[b.skill] if b and b.skill else None,
            skill_params=dict(b.params) if b else {},
            stiffness=_frozen(stiff), damping=_frozen(damp), force=_frozen(force),
            force_mask=_frozen(mask), events=events,
            chain=(parent.chain if parent else ()) + (st.path,))
        states[st.path] = sp
        by_name[st.name] = st.path
        node: dict[str, Any] = {"name": st.name}
        if st.states:
            node["children"] = [visit(c, sp) for c in st.states.values()]
            node["initial"] = st.initial
        return node

    machine_states = [visit(s, None) for s in task.states.values()]

    for path, sp in states.items():
        spec = _spec_of(task, sp)
        for tr in spec.transitions:
            if tr.to not in by_name:
                raise tr.to_loc.error(f"unknown state {tr.to!r} in 'to'")
            if tr.on not in task.detectors and tr.on not in det.BUILTIN_EVENTS:
                raise tr.on_loc.error(f"unknown event {tr.on!r} in 'on'")
            tp = TransitionProgram(tr.on, path, by_name[tr.to], tr.guard, list(tr.actions),
                                   tr.resume, tr.loc)
            sp.transitions.append(tp)
            transitions.append(tp)
    if FAULT_STATE not in by_name or task.initial not in by_name:
        raise TaskError(task.path, 1, 1, "task needs a 'fault' state and a valid 'initial'")
    # transitions' own name checks happen late: ours are complete, check them once more
    for tp in transitions:
        assert tp.source in states and tp.dest in states, (tp.source, tp.dest)
    return Program(task, axes, states, by_name, transitions, dict(task.detectors),
                   dict(task.variables), by_name[task.initial], machine_states)


def _spec_of(task: Task, sp: StateProgram) -> StateSpec:
    return task.all_states()[sp.name]


def build_machine(program: Program, model, hooks) -> HierarchicalMachine:
    """A transitions machine for ``model``, with callbacks into ``hooks``:
    ``hooks._enter(path)``, ``hooks._exit(path)``, ``hooks._set_resume()``, ``hooks.env``."""

    def decorate(nodes: list[dict], prefix: str) -> list[dict]:
        out = []
        for n in nodes:
            path = prefix + n["name"]
            m = dict(n)
            m["on_enter"] = [lambda path=path: hooks._enter(path)]
            m["on_exit"] = [lambda path=path: hooks._exit(path)]
            if "children" in n:
                m["children"] = decorate(n["children"], path + SEPARATOR)
            out.append(m)
        return out

    states = [{"name": INIT_STATE}] + decorate(program.machine_states, "")
    env = hooks.env
    trs = [{"trigger": START_TRIGGER, "source": INIT_STATE, "dest": program.initial},
           {"trigger": FAULT_TRIGGER, "source": "*", "dest": FAULT_STATE}]
    for tp in program.transitions:
        d: dict[str, Any] = {"trigger": trigger_name(tp.event), "source": tp.source, "dest": tp.dest}
        if tp.guard is not None:
            g = tp.guard.fn
            d["conditions"] = [lambda g=g: bool(g(env))]
        before = [lambda a=a: a.apply(env) for a in tp.actions]
        if tp.resume:
            before.append(hooks._set_resume)
        if before:
            d["before"] = before
        trs.append(d)
    return _Machine(model=model, states=states, transitions=trs, initial=INIT_STATE,
                    auto_transitions=False, ignore_invalid_triggers=True)
