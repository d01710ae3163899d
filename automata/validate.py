"""Static checks of a task file. Errors raise TaskError (from the loader: names, types,
units, nondeterminism); what is legal but probably wrong comes back as warnings, each
``file:line:col: warning: message``: unreachable states, states from which ``accept``
cannot be reached, non-final states with no way out, unused detectors and templates.
"""

from __future__ import annotations

from .compiler import FAULT_STATE
from .loader import load_task
from .schema import StateSpec, Task


def validate(path, overrides: dict[str, str] | None = None, fixtures=None) -> list[str]:
    return check(load_task(path, overrides, fixtures=fixtures))


class _Graph:
    """The leaf-to-leaf transition graph, built once: every check below is a walk over it,
    linear in states and transitions (a program of 15 000 states checks in well under a
    second)."""

    def __init__(self, task: Task):
        self.states = task.all_states()
        self.parent = {c.name: s.name for s in self.states.values() for c in s.states.values()}
        self._leaves: dict[str, list[str]] = {}
        self._entry: dict[tuple, list[str]] = {}
        self.succ = {n: self._successors(n) for n, s in self.states.items() if not s.states}
        self.pred: dict[str, list[str]] = {n: [] for n in self.succ}
        for n, out in self.succ.items():
            for x in out:
                self.pred[x].append(n)

    def chain(self, name) -> list[str]:
        out = [name]
        while out[-1] in self.parent:
            out.append(self.parent[out[-1]])
        return out  # leaf ... root

    def leaves_under(self, name) -> list[str]:
        if name not in self._leaves:
            s = self.states[name]
            self._leaves[name] = [d.name for d in s.walk() if not d.states]
        return self._leaves[name]

    def entry_leaves(self, name, history) -> list[str]:
        """Leaves a transition into ``name`` can end in (every initial choice; with
        history, any leaf below)."""
        key = (name, bool(history))
        if key not in self._entry:
            s: StateSpec = self.states[name]
            if not s.states:
                out = [name]
            elif history:
                out = self.leaves_under(name)
            else:
                out = list(dict.fromkeys(leaf for _, child, _ in s.initial_choices
                                         for leaf in self.entry_leaves(child, None)))
            self._entry[key] = out
        return self._entry[key]

    def _successors(self, leaf) -> set[str]:
        return {x for a in self.chain(leaf) for tr in self.states[a].transitions
                for x in self.entry_leaves(tr.to, tr.history)}

    def closure(self, start, edges) -> set[str]:
        seen, todo = set(start), list(start)
        while todo:
            for x in edges[todo.pop()]:
                if x not in seen:
                    seen.add(x)
                    todo.append(x)
        return seen


def check(task: Task) -> list[str]:
    g = _Graph(task)
    states = g.states
    warnings: list[str] = []

    def warn(loc, msg):
        warnings.append(f"{loc.file}:{loc.line}:{loc.col}: warning: {msg}")

    # reachability over leaves; a composite is reached when one of its leaves is
    # (fault: the supervisor reaches it from anywhere)
    reached = g.closure(g.entry_leaves(task.initial, None) + [FAULT_STATE], g.succ)
    reached_any = {a for leaf in reached for a in g.chain(leaf)}
    for n, s in states.items():
        if n not in reached_any:
            warn(s.loc, f"state {n!r} is unreachable from the initial state {task.initial!r}")

    # which leaves can still end in accept: those accept is reachable from
    good = g.closure(["accept"], g.pred) & (reached | {"accept"})
    for n, s in states.items():
        if s.final or n not in reached_any:
            continue
        if not s.states and not any(states[a].transitions for a in g.chain(n)):
            warn(s.loc, f"state {n!r} is not final and has no outgoing transition: the task would stay there")
        elif not any(leaf in good for leaf in g.leaves_under(n)):
            warn(s.loc, f"no path from state {n!r} to 'accept': every way out ends in a fault")

    for s in states.values():
        for tr in s.transitions:
            d = task.detectors.get(tr.on)
            if tr.to in g.chain(s.name) and _fires_at_once(d) and not _moves_its_condition(tr, d):
                warn(tr.loc, f"state {s.name!r}: the transition on {tr.on!r} re-enters {tr.to!r} "
                     f"and {tr.on!r} needs no time to fire again: it would fire every tick"
                     + (" while its guard holds" if tr.guard is not None else ""))

    used_events = {tr.on for s in states.values() for tr in s.transitions}
    combined = {p.name for d in task.detectors.values() for p in d.options.get("parts", ())}
    for name, d in task.detectors.items():
        if name not in used_events and name not in combined:
            warn(d.loc, f"detector {name!r} is not used by any transition")
    for name, loc in task.behaviours.items():
        if name not in task.used_templates:
            warn(loc, f"behaviour template {name!r} is not used by any state")
    return warnings


def _fires_at_once(d) -> bool:
    """A detector that can fire on the first tick after its state is entered, and again
    after every re-entry: a zero timeout, a level test (threshold, stall) with no hold."""
    if d is None:
        return False
    if d.kind == "timeout":
        return d.options["after"] <= 0
    return d.kind in ("threshold", "stall") and d.options["hold"] <= 0


def _moves_its_condition(tr, d) -> bool:
    """The transition's actions assign a variable the detector reads (``z0 = z0 - 6 mm``
    on a loop over layers): the condition is not the same after re-entry."""
    targets = {a.target for a in tr.actions if hasattr(a, "target")}
    return bool(targets & set(d.options.get("names", ())))
