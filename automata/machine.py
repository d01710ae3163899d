"""The program as a ``transitions`` HierarchicalMachine: the reference statechart.

The executor dispatches events itself (compiler.py says why: history, conditional
initial substates, the statechart order exit → do → entry, and 60–140 µs a trigger).
This module builds the same statechart with the `transitions` library — the nesting,
the initial substates, every transition with its guard, priority and actions — as an
independent reference implementation: ``tests/test_automata_machine.py`` drives both
with the same random event sequences and requires the same active states and variable
values. It covers the part of the language both share: no history, no guarded initial
choices, no ``reset``, no entry/exit actions (``ReferenceMachine`` refuses the rest).

State names are mapped to ``S<k>``: `transitions` joins nested names with ``_``, which
task state names may contain.
"""

from __future__ import annotations

from transitions.extensions import HierarchicalMachine

from .compiler import Program
from .expressions import Assignment


class Unsupported(ValueError):
    """The program uses a construct the reference machine does not model."""


class ReferenceMachine:
    def __init__(self, program: Program, env: dict):
        self.program = program
        self.env = env  # the machine's own copy of the variables and signals
        paths = list(program.states)
        self._token = {p: f"S{i}" for i, p in enumerate(paths)}
        self._path_of: dict[str, str] = {}
        for p, sp in program.states.items():
            if sp.initial_choices and any(g is not None for g, _ in sp.initial_choices):
                raise Unsupported(f"state {p!r}: guarded initial choices")
            if sp.entry or sp.exit:
                raise Unsupported(f"state {p!r}: entry or exit actions")
        roots = [p for p, sp in program.states.items() if sp.parent is None]
        states = [self._state(p) for p in roots]
        transitions = []
        for p, sp in program.states.items():
            # within a state: higher priority first, then file order (the executor's
            # order; `transitions` tries a trigger's transitions in the order added)
            for ev, tps in sp.by_event.items():
                for tp in tps:
                    if tp.history is not None and program.states[tp.dest].children:
                        raise Unsupported(f"{p!r} -> {tp.dest!r}: history into a composite state")
                    if not all(isinstance(a, Assignment) for a in tp.actions):
                        raise Unsupported(f"{p!r} -> {tp.dest!r}: actions beyond assignments")
                    transitions.append({
                        "trigger": ev, "source": self._name(p), "dest": self._name(tp.dest),
                        "conditions": [self._guard(tp.guard)] if tp.guard is not None else [],
                        "before": [self._actions(tp.actions)],
                    })
        self.model = type("Model", (), {})()
        self.machine = HierarchicalMachine(
            model=self.model, states=states, transitions=transitions,
            initial=self._name(program.initial), auto_transitions=False,
            ignore_invalid_triggers=True)

    def _name(self, path: str) -> str:
        """The machine's name of a state: its ancestors' tokens joined by ``_``."""
        chain = self.program.states[path].chain
        name = "_".join(self._token[p] for p in chain)
        self._path_of[name] = path
        return name

    def _state(self, path: str) -> dict | str:
        sp = self.program.states[path]
        token = self._token[path]
        self._name(path)
        if not sp.children:
            return token
        return {"name": token, "children": [self._state(c) for c in sp.children],
                "initial": self._token[sp.initial]}

    def _guard(self, expr):
        return lambda *_, **__: bool(expr.fn(self.env))

    def _actions(self, actions):
        def run(*_, **__):
            for a in actions:
                a.apply(self.env)
        return run

    def trigger(self, event: str) -> None:
        self.model.trigger(event)

    @property
    def state(self) -> str:
        """The active leaf, as a program path."""
        return self._path_of[self.model.state]
