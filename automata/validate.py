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
    def __init__(self, task: Task):
        self.states = task.all_states()
        self.parent = {c.name: s.name for s in self.states.values() for c in s.states.values()}

    def chain(self, name) -> list[str]:
        out = [name]
        while out[-1] in self.parent:
            out.append(self.parent[out[-1]])
        return out  # leaf ... root

    def leaves_under(self, name) -> list[str]:
        s = self.states[name]
        return [d.name for d in s.walk() if not d.states]

    def entry_leaves(self, name, history) -> list[str]:
        """Leaves a transition into ``name`` can end in (every initial choice; with
        history, any leaf below)."""
        s: StateSpec = self.states[name]
        if not s.states:
            return [name]
        if history:
            return self.leaves_under(name)
        return [leaf for _, child, _ in s.initial_choices for leaf in self.entry_leaves(child, None)]

    def successors(self, leaf) -> list[str]:
        return [x for a in self.chain(leaf) for tr in self.states[a].transitions
                for x in self.entry_leaves(tr.to, tr.history)]


def check(task: Task) -> list[str]:
    g = _Graph(task)
    states = g.states
    warnings: list[str] = []

    def warn(loc, msg):
        warnings.append(f"{loc.file}:{loc.line}:{loc.col}: warning: {msg}")

    # reachability over leaves; a composite is reached when one of its leaves is
    reached: set[str] = set()
    todo = g.entry_leaves(task.initial, None) + [FAULT_STATE]  # fault: the supervisor reaches it
    while todo:
        n = todo.pop()
        if n not in reached:
            reached.add(n)
            todo.extend(g.successors(n))
    reached_any = {a for leaf in reached for a in g.chain(leaf)}
    for n, s in states.items():
        if n not in reached_any:
            warn(s.loc, f"state {n!r} is unreachable from the initial state {task.initial!r}")

    # which leaves can still end in accept (fixpoint over the successor relation)
    good = {"accept"}
    changed = True
    while changed:
        changed = False
        for leaf in reached - good:
            if any(x in good for x in g.successors(leaf)):
                good.add(leaf)
                changed = True
    for n, s in states.items():
        if s.final or n not in reached_any:
            continue
        if not s.states and not any(states[a].transitions for a in g.chain(n)):
            warn(s.loc, f"state {n!r} is not final and has no outgoing transition: the task would stay there")
        elif not any(leaf in good for leaf in g.leaves_under(n)):
            warn(s.loc, f"no path from state {n!r} to 'accept': every way out ends in a fault")

    used_events = {tr.on for s in states.values() for tr in s.transitions}
    combined = {p.name for d in task.detectors.values() for p in d.options.get("parts", ())}
    for name, d in task.detectors.items():
        if name not in used_events and name not in combined:
            warn(d.loc, f"detector {name!r} is not used by any transition")
    for name, loc in task.behaviours.items():
        if name not in task.used_templates:
            warn(loc, f"behaviour template {name!r} is not used by any state")
    return warnings
