"""Run a compiled Program tick by tick.

Per tick (``tick``): copy the signals into the environment, set ``t_state``, update
only the detectors of the active states (leaf first, then its ancestors), and only when
one fires, look for a transition: the active states from the leaf outwards (an inner
state's transition wins over its parent's), each state's transitions on that event in
priority order, the first whose guard holds. Then return the active Behaviour: the
skill's attractor, the state's per-axis stiffness/damping, force setpoints from
``force:`` and from ``skill.axis_forces()``. The Behaviour is the active state's, made
when it is entered; each tick sets its attractor (the next tick overwrites it: a caller
that keeps a tick's attractor keeps the array, not the Behaviour). The quiet path costs
a few µs.

Taking a transition (statechart order): exit the active states up to the least common
ancestor of source and destination (leaf first: exit actions, skills suspended, history
recorded), run the transition's ``do:``, then enter down to the destination (entry
actions, skills started or resumed, detectors reset) and on through initial substates,
whose conditional choices see the variables as the actions and entries left them.

History: ``history: deep`` (``resume: true``) re-enters the destination's last active
leaf and every state on the way continues its suspended skill where it stopped (004 Fig.
5.8: the spiral picks up at the radius it had reached); ``history: shallow`` restores
only the destination's last active child, below which initial substates start afresh.
Without history the destination starts afresh. ``reset(state)`` in a ``do:``/``entry:``/
``exit:`` list forgets a state's (and its substates') suspended skills and history.

Listeners (``bind``, as Sismic's interpreter binds them): ``event(ev)`` for every event
taken, as it is taken (the destination already entered), then ``state(t, leaf)`` when
the active leaf state changed; ``state`` also hears the initial state at ``start``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..behaviour import Behaviour, held_attractor
from ..skills import MODIFIERS
from ..skills import REGISTRY as SKILLS
from .compiler import FAULT_STATE, Program, frozen
from .expressions import Expr
from .schema import Reset
from .signals import signal_names

# what a guard, action, skill parameter or skill may raise at run time: the executor
# faults, with the error as its reason
RUNTIME_ERRORS = (ArithmeticError, TypeError, ValueError, OverflowError)


class NonFinite(ValueError):
    """A variable or skill parameter that evaluated to inf or NaN at run time: nothing
    downstream (an attractor, a torque) may be computed from it."""


class Refused(ValueError):
    """A skill or modifier that refused the parameters its state gave it on entry."""


def _at(e: Exception, path: str) -> Exception:
    """Mark ``e`` with the state whose code raised it (the innermost mark is kept)."""
    if getattr(e, "state", None) is None:
        e.state = path
    return e


def _made(what: str, path: str, make, *args, **params):
    """``make(*args, **params)``: a skill or a modifier, whose refusal of its parameters
    is worded as the executor's other faults, "<what> in state <path>: why"."""
    try:
        return make(*args, **params)
    except (TypeError, ValueError) as e:
        why = str(e).removeprefix(f"{what} ")
        raise Refused(f"{what} in state {path!r}: {why}") from e


def _reason(e: Exception, state: str | None) -> str:
    """A run-time fault's reason, naming the state it arose in (the executor's own
    refusals name it already)."""
    if isinstance(e, (NonFinite, Refused)):
        return str(e)
    return f"expression error in state {getattr(e, 'state', None) or state!r}: {e}"


@dataclass
class Event:
    name: str
    t: float
    source: str | None
    dest: str | None
    values: dict = field(default_factory=dict)    # floats: the signal values it saw
    reason: str | None = None                     # why, for supervisor faults
    assigned: dict = field(default_factory=dict)  # variables its actions set, new values


class _Given:
    """An event delivered from outside (``Executor.dispatch``) with the values it saw."""

    def __init__(self, values: dict):
        self.values = values


class _Done:
    """The built-in ``done`` event: fires once when the owning state's skill is done."""

    def __init__(self, ex: "Executor", path: str):
        self.ex, self.path, self.fired, self.values, self.on = ex, path, False, {}, False

    def reset(self, env):
        self.fired = self.on = False

    def update(self, env):
        if self.fired:
            return False
        sk = self.ex._skills.get(self.path)
        if sk is not None and sk.done:
            self.fired = self.on = True
            self.values = {"t": env["t"]}
            return True
        return False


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
        self._t_leaf = 0.0
        self._pose = np.zeros(len(self.axes))
        self._skills: dict = {}        # path -> running or suspended skill instance
        self._gains_at: dict = {}      # path -> (stiffness, damping, cap, force, mask) its expressions gave on entry
        self._cap = None               # the active state's (stiffness, spring cap) as lists, if capped
        self._entered: dict[str, float] = {}
        self._deep: dict[str, str] = {}     # composite path -> last active leaf below it
        self._shallow: dict[str, str] = {}  # composite path -> last active child
        self._dets = {path: [(ev, _Done(self, path) if ev == "done" else p.make_detector(ev))
                             for ev in sp.events] for path, sp in p.states.items()}
        self._active: list = []
        self._leaf: str | None = None
        self._config: tuple = ()      # the active states (root ... leaf), also mid-transition
        self._skill = None
        self._on_event: list = []
        self._on_state: list = []
        self._told: str | None = None  # the leaf the state listeners last heard of
        self._news: list = []          # (event or None, t, leaf) not yet told
        # The compiled kernels of every skill a state may run, made ready now, with the
        # run's set-up: a state's entry in the loop would pay it (numba's cache load, 5-8
        # ms; a compilation on a cold cache, most of a second), on a real robot a tick
        # that comes too late for its servo.
        for sp in p.states.values():
            for cls in (sp.skill_cls, *(MODIFIERS[m] for m in sp.modifiers)):
                for k in getattr(cls, "kernels", ()):
                    k.resolve()

    # ------------------------------------------------------------------ public
    @property
    def state(self) -> str | None:
        return self._leaf

    @property
    def controller(self) -> str | None:
        """The law the active state asks for (``controller:`` in the task), or None for
        the task's own."""
        return self.program.states[self._leaf].controller if self._leaf else None

    @property
    def variables(self) -> dict:
        return {k: self.env[k] for k in self._var_names}

    def bind(self, *, event=None, state=None) -> None:
        """Subscribe ``event(ev)`` to the events taken and ``state(t, leaf)`` to changes
        of the active leaf state."""
        if event is not None:
            self._on_event.append(event)
        if state is not None:
            self._on_state.append(state)

    def start(self, signals: dict, pose: np.ndarray) -> None:
        """Enter the initial state at ``signals["t"]`` with the robot at ``pose``."""
        if signals is not self.env:
            self.env.update(signals)
        self._t = signals["t"]
        self._pose = np.asarray(pose, float)
        self.env["t_state"] = 0.0
        try:
            self._enter_path((), self.program.initial, None)
        except RUNTIME_ERRORS as e:
            self.fault(_reason(e, self.program.initial), self._t)
            return
        self._refresh()
        self._tell(None)
        self._deliver()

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
            if fired:
                self._fire(fired, t)
        except RUNTIME_ERRORS as e:  # a guard or action that divides by zero, ...
            self.fault(_reason(e, self._leaf), t)
        try:
            att, vel = self._skill.update(t)
        except RUNTIME_ERRORS as e:  # a skill whose parameters it cannot follow
            self.fault(f"skill {self._skill.name!r} in state {self._leaf!r}: {e}", t)
            att, vel = self._skill.update(t)
        if self._news:
            self._deliver()
        if self._cap is not None:  # a spring the arm can hold: pulled with the cap at most
            att = held_attractor(att, pose, *self._cap)
        b = self._behaviour  # the active state's, made once on entry: this tick's attractor
        b.attractor, b.attractor_velocity = att, vel
        return b

    def fault(self, reason: str, t: float) -> None:
        """Safety supervisor: go to ``fault`` from anywhere; recorded as an event. The
        active states are left without their exit actions (they may be what failed)."""
        if self.outcome == "fault":
            return
        self._t = t
        src = self._leaf
        if src is not None:
            for path in reversed(self.program.states[src].chain):
                sk = self._skills.get(path)
                if sk is not None and sk.started:
                    sk.suspend(t)
        fault_path = self.program.by_name[FAULT_STATE]
        try:
            self._enter_path((), fault_path, None)
        except RUNTIME_ERRORS as e:  # the fault state's own entry failed: be there anyway
            reason = f"{reason}; and entering {FAULT_STATE!r} failed: {_reason(e, fault_path)}"
            self._be_final(fault_path)
        env = self.env
        snap = {k: float(env[k]) for k in self._snapshot}
        ev = Event("fault", t, src, self._leaf, snap, reason=str(reason))
        self.events.append(ev)
        self._refresh()
        self._tell(ev)
        self._deliver()

    def dispatch(self, event: str, t: float, values: dict | None = None) -> bool:
        """Deliver ``event`` at ``t`` as if its detector had fired: for replaying an event
        log, for tools, and for checking the executor against the reference statechart
        (automata/machine.py). True if a transition was taken."""
        n = len(self.events)
        self._fire([(event, _Given(values or {}))], t)
        self._deliver()
        return len(self.events) > n

    # ------------------------------------------------------------ internals
    def _fire(self, fired, t):
        """Take the first enabled transition for the fired events (leaf's events first)."""
        states = self.program.states
        env = self.env
        chain = states[self._leaf].chain
        for ev, d in fired:
            for path in reversed(chain):
                for tp in states[path].by_event.get(ev, ()):
                    try:
                        if tp.guard is None or tp.guard.fn(env):
                            self._take(tp, ev, d, t)
                            return
                    except RUNTIME_ERRORS as e:  # its guard or actions: the declaring state's
                        raise _at(e, path)

    def _take(self, tp, ev, d, t) -> None:
        self._t = t
        states = self.program.states
        src = self._leaf
        src_chain = states[src].chain
        dst_chain = states[tp.dest].chain
        k = 0
        while k < len(src_chain) and k < len(dst_chain) and src_chain[k] == dst_chain[k]:
            k += 1
        if k == len(dst_chain):  # the destination is active (itself or an ancestor): re-enter it
            k -= 1
        self._record_history(src_chain)
        for path in reversed(src_chain[k:]):
            self._exit(path)
        self._config = src_chain[:k]
        assigned = self._run(tp.actions)
        self._enter_path(dst_chain[:k], tp.dest, tp.history)
        event = Event(ev, t, src, self._leaf, dict(d.values), assigned=assigned)
        self.events.append(event)
        self._refresh()
        self._tell(event)

    def _tell(self, event: Event | None) -> None:
        """Queue the news for the listeners: the event taken, then the new leaf if it
        changed. They hear it from ``_deliver``, outside the guards' error handling (a
        listener's own error is not the task's)."""
        self._news.append((event, self._t, self._leaf))

    def _deliver(self) -> None:
        news, self._news = self._news, []
        for event, t, leaf in news:
            if event is not None:
                for fn in self._on_event:
                    fn(event)
            if leaf != self._told:
                self._told = leaf
                for fn in self._on_state:
                    fn(t, leaf)

    def _record_history(self, chain) -> None:
        leaf = chain[-1]
        for i, path in enumerate(chain[:-1]):
            self._deep[path] = leaf
            self._shallow[path] = chain[i + 1]

    def _enter_path(self, active: tuple, dest: str, history: str | None) -> None:
        """Enter from below the ``active`` chain down to ``dest``, then into its history
        or initial substates."""
        states = self.program.states
        target = states[dest].chain
        restore: set[str] = set()
        if history is not None:
            restore.add(dest)
            remembered = self._deep.get(dest) if history == "deep" else self._shallow.get(dest)
            if remembered is not None:
                target = states[remembered].chain
                restore.update(target if history == "deep" else (remembered,))
        for path in target[len(active):]:
            self._config = states[path].chain
            self._enter(path, path in restore)
        leaf = target[-1]
        while states[leaf].children:  # initial substates, choices evaluated now
            leaf = self._initial_child(states[leaf])
            self._enter(leaf, False)
        self._leaf = leaf
        self._config = states[leaf].chain

    def _initial_child(self, sp) -> str:
        env = self.env
        try:
            for guard, child in sp.initial_choices[:-1]:
                if guard(env):
                    return child
        except RUNTIME_ERRORS as e:
            raise _at(e, sp.path)
        return sp.initial  # the last choice, unguarded (the loader refuses a guarded one)

    def _enter(self, path: str, resume: bool) -> None:
        try:
            self._enter_state(path, resume)
        except RUNTIME_ERRORS as e:  # its entry actions, gains or skill: this state's
            raise _at(e, path)

    def _enter_state(self, path: str, resume: bool) -> None:
        t = self._t
        sp = self.program.states[path]
        self.visited.append(path)
        self._entered[path] = t
        self._run(sp.entry)
        if sp.gain_exprs:
            self._gains_at[path] = self._evaluated_gains(sp)
        for _, d in self._dets[path]:
            d.reset(self.env)
        old = self._skills.get(path)
        if resume and sp.skill_cls is not None and old is not None and old.started:
            old.resume(t)
        else:
            states = self.program.states
            inherits = any(states[a].skill_cls is not None for a in sp.chain[:-1])
            cls = sp.skill_cls or (None if inherits else SKILLS["hold"])
            if cls is not None:
                what = f"skill {cls.name!r}"
                sk = _made(what, path, cls, **self._params(sp.skill_params, f"{what} in state {path!r}"))
                for mod, values in sp.modifiers.items():  # wiggle: on top of the skill
                    sk = _made(mod, path, MODIFIERS[mod], sk, self.axes,
                               **self._params(values, f"{mod} in state {path!r}"))
                sk.start(self._pose, t)
                self._skills[path] = sk
            else:
                self._skills.pop(path, None)
        self.final = sp.final
        self.outcome = sp.name if sp.final else None  # "accept" or "fault" (or another final)

    def _evaluated_gains(self, sp, stand_in: bool = False) -> tuple:
        """The state's stiffness, damping, spring cap, force setpoints and force mask with
        its expressions evaluated now (after its entry actions, as its skill's parameters):
        each finite, and a gain or cap positive. ``stand_in``: the fault state stood in
        after its entry failed, where nothing may fail any more: an expression that fails
        or gives an unusable value takes the controller's gain on its axis, no cap, and
        a force expression's axis is held by position instead."""
        env = self.env
        arrays = {"stiffness": sp.stiffness.copy(), "damping": sp.damping.copy(), "force": sp.force.copy()}
        mask = sp.force_mask
        if sp.max_spring_force is not None:
            arrays["max_spring_force"] = sp.max_spring_force.copy()
        for (sect, i), e in sp.gain_exprs.items():
            try:
                v = e.fn(env)
                if not (isinstance(v, (int, float)) and math.isfinite(v) and (v > 0 or sect == "force")):
                    why = (f"state {sp.path!r}: {self.axes[i]} {sect} = {v}, not a finite "
                           f"{'' if sect == 'force' else 'positive '}value")
                    loc = sp.gain_locs.get((sect, i))   # where the expression is written
                    raise NonFinite(str(loc.error(why)) if loc is not None else why)
            except RUNTIME_ERRORS:
                if not stand_in:
                    raise
                v = self.program.hold_gains.get(sect, (math.inf,) * len(self.axes))[i]
                if sect == "force":
                    v, mask = 0.0, mask.copy()
                    mask[i] = False
            arrays[sect][i] = v
        cap = arrays.get("max_spring_force")
        return (frozen(arrays["stiffness"]), frozen(arrays["damping"]), None if cap is None else frozen(cap),
                frozen(arrays["force"]), frozen(mask) if mask is not sp.force_mask else mask)

    def _params(self, values: dict, what: str = "skill") -> dict:
        env = self.env
        out = {k: (v.fn(env) if isinstance(v, Expr) else v) for k, v in values.items()}
        for k, v in out.items():
            if isinstance(v, float) and not math.isfinite(v):
                raise NonFinite(f"{what}: parameter {k} = {v}, not a finite value")
        return out

    def _be_final(self, path: str) -> None:
        """Stand in the final state ``path`` without its entry actions, holding."""
        sk = SKILLS["hold"]()
        sk.start(self._pose, self._t)
        self._skills[path] = sk
        self._entered[path] = self._t
        self._leaf, self._config = path, self.program.states[path].chain
        self.final, self.outcome = True, self.program.states[path].name

    def _exit(self, path: str) -> None:
        sk = self._skills.get(path)
        if sk is not None and sk.started:
            sk.suspend(self._t)
        try:
            self._run(self.program.states[path].exit)
        except RUNTIME_ERRORS as e:
            raise _at(e, path)

    def _run(self, actions) -> dict:
        if not actions:
            return {}
        env = self.env
        assigned = {}
        for a in actions:
            if isinstance(a, Reset):
                self._reset(self.program.by_name[a.state])
            else:
                a.apply(env)  # refuses a non-finite value before it is stored
                assigned[a.target] = env[a.target]
        return assigned

    def _reset(self, path: str) -> None:
        """Forget suspended skills and history at and below ``path`` (never the running
        ones: a reset of an active state takes effect on its next entry)."""
        active = set(self._config)
        below = path + "."
        for p in self.program.states:
            if p == path or p.startswith(below):
                if p not in active:
                    self._skills.pop(p, None)
                self._deep.pop(p, None)
                self._shallow.pop(p, None)
        # an ancestor's deep history that pointed inside: it now re-enters ``path`` afresh
        for a, leaf in list(self._deep.items()):
            if leaf.startswith(below):
                self._deep[a] = path

    def _refresh(self) -> None:
        """Cache the active chain's detectors, skill and per-axis arrays."""
        sp = self.program.states[self._leaf]
        self._t_leaf = self._entered.get(self._leaf, self._t)
        self._active = [x for path in reversed(sp.chain) for x in self._dets[path]]
        self._skill = next(self._skills[path] for path in reversed(sp.chain)
                           if path in self._skills)
        if sp.gain_exprs:  # a leaf not entered (stood in as final) evaluates them now
            gains = self._gains_at.get(self._leaf)
            if gains is None:
                gains = self._gains_at[self._leaf] = self._evaluated_gains(sp, stand_in=True)
            self._stiff, self._damp, cap, force, mask = gains
        else:
            self._stiff, self._damp, cap, force, mask = (sp.stiffness, sp.damping, sp.max_spring_force, sp.force,
                                                         sp.force_mask)
        # the spring's cap, as lists for the tick (``held_attractor``); None: no axis has one
        self._cap = None if cap is None else (self._stiff.tolist(), cap.tolist())
        # A skill's own force setpoints (press) join the state's; they are fixed while
        # the skill runs, so they are merged here, once, not every tick.
        af = self._skill.axis_forces()
        if af:
            self._force, self._mask = force.copy(), mask.copy()
            for ax, v in af.items():
                self._force[self._idx[ax]] = v
                self._mask[self._idx[ax]] = True
        else:
            self._force, self._mask = force, mask
        self._no_acc = np.zeros(len(self.axes))
        self._gains = list(zip(self._stiff.tolist(), self._damp.tolist(), self._force.tolist(), self._mask.tolist()))
        # the behaviour ``tick`` returns while this state is active: only its attractor
        # (pose and velocity, the skill's) changes from tick to tick
        self._behaviour = Behaviour(self._no_acc, self._no_acc, self._stiff, self._damp, self._force,
                                    self._mask, self._no_acc, self._gains)
