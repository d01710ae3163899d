"""Static checks of a task file. Errors raise TaskError (from the loader); what is legal
but probably wrong comes back as warnings, each ``file:line:col: warning: message``."""

from __future__ import annotations

from .compiler import FAULT_STATE
from .loader import load_task
from .schema import Task


def validate(path, overrides: dict[str, str] | None = None) -> list[str]:
    return check(load_task(path, overrides))


def check(task: Task) -> list[str]:
    states = task.all_states()
    parent = {}
    for s in states.values():
        for c in s.states.values():
            parent[c.name] = s.name

    def chain(name):
        out = [name]
        while out[-1] in parent:
            out.append(parent[out[-1]])
        return out  # leaf ... root

    warnings: list[str] = []

    def warn(loc, msg):
        warnings.append(f"{loc.file}:{loc.line}:{loc.col}: warning: {msg}")

    # reachability: entering a state enters its ancestors and its initial substates
    reached: set[str] = set()
    todo = [task.initial, FAULT_STATE]  # fault: the safety supervisor reaches it from anywhere
    while todo:
        n = todo.pop()
        if n in reached:
            continue
        reached.add(n)
        s = states[n]
        todo.extend(chain(n)[1:])
        if s.initial:
            todo.append(s.initial)
        for tr in s.transitions:
            todo.append(tr.to)
    for n, s in states.items():
        if n not in reached:
            warn(s.loc, f"state {n!r} is unreachable from the initial state {task.initial!r}")

    for n, s in states.items():
        if s.final or s.states:
            continue
        if not any(states[a].transitions for a in chain(n)):
            warn(s.loc, f"state {n!r} is not final and has no outgoing transition: the task would stay there")

    used_events = {tr.on for s in states.values() for tr in s.transitions}
    for name, d in task.detectors.items():
        if name not in used_events:
            warn(d.loc, f"detector {name!r} is not used by any transition")
    return warnings
