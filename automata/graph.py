"""Draw a task's statechart: ``mermaid`` (stateDiagram-v2, renders on GitHub and in the
Mermaid live editor, no system package) or ``dot`` (Graphviz).

Composite states are drawn as nested boxes with their initial substate; each transition
is labelled ``event [guard] / actions``, with ``(H*)`` for deep and ``(H)`` for shallow
history; entry/exit actions and the behaviour's skill are notes on the state. A
conditional initial choice is a choice pseudo-state with its guards.
"""

from __future__ import annotations

from .schema import Reset, StateSpec, Task

FORMATS = ("mermaid", "dot")


def _actions(actions) -> str:
    return "; ".join(a.text.strip() if not isinstance(a, Reset) else f"reset({a.state})" for a in actions)


def label(tr) -> str:
    text = tr.on
    if tr.guard is not None:
        text += f" [{tr.guard.text}]"
    if tr.actions:
        text += f" / {_actions(tr.actions)}"
    if tr.history:
        text += " (H*)" if tr.history == "deep" else " (H)"
    if tr.priority:
        text += f" #{tr.priority}"
    return text


def _describe(s: StateSpec) -> list[str]:
    out = []
    if s.behaviour and s.behaviour.skill:
        out.append(f"do {s.behaviour.skill}")
    if s.behaviour and s.behaviour.force:
        out.append("force " + ", ".join(f"{a} {v:g} N" if isinstance(v, float) else f"{a} {v.text}"
                                        for a, v in s.behaviour.force.items()))
    if s.entry:
        out.append(f"entry / {_actions(s.entry)}")
    if s.exit:
        out.append(f"exit / {_actions(s.exit)}")
    return out


def _mermaid_text(text: str) -> str:
    # ':' ends a mermaid label and ';' a statement; '#' starts an entity code
    return text.replace(":", "∶").replace(";", ",").replace("#", "no.")


def to_mermaid(task: Task) -> str:
    lines = ["stateDiagram-v2"]

    def block(states: dict[str, StateSpec], initial_choices, owner: str, indent: str) -> None:
        if len(initial_choices) > 1:
            choice = f"{owner}_initial"
            lines.append(f"{indent}state {choice} <<choice>>")
            lines.append(f"{indent}[*] --> {choice}")
            for guard, child, _ in initial_choices:
                g = f"[{guard.text}]" if guard is not None else "[else]"
                lines.append(f"{indent}{choice} --> {child} : {_mermaid_text(g)}")
        else:
            lines.append(f"{indent}[*] --> {initial_choices[0][1]}")
        for s in states.values():
            if s.states:
                lines.append(f"{indent}state {s.name} {{")
                block(s.states, s.initial_choices, s.name, indent + "    ")
                lines.append(f"{indent}}}")
            for d in _describe(s):
                lines.append(f"{indent}{s.name} : {_mermaid_text(d)}")
            if s.final:
                lines.append(f"{indent}{s.name} --> [*]")

    block(task.states, [(None, task.initial, None)], "top", "    ")
    for s in task.all_states().values():
        for tr in s.transitions:
            lines.append(f"    {s.name} --> {tr.to} : {_mermaid_text(label(tr))}")
    lines.append("    classDef final fill:#dfd,stroke:#393")
    lines.append("    classDef fault fill:#fdd,stroke:#933")
    lines.append("    class accept final")
    lines.append("    class fault fault")
    return "\n".join(lines) + "\n"


def _dot_str(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def to_dot(task: Task) -> str:
    lines = [f"digraph {_dot_str(task.name)} {{", "    compound=true; rankdir=TB;",
             '    node [shape=box, style=rounded, fontname="Helvetica"];',
             '    edge [fontname="Helvetica", fontsize=10];']
    anchor: dict[str, str] = {}  # composite -> a node inside it (edges need a node)

    def block(states, initial_choices, owner, indent):
        start = f"init_{owner}"
        lines.append(f'{indent}{start} [shape=point, label=""];')
        if len(initial_choices) > 1:
            lines.append(f'{indent}choice_{owner} [shape=diamond, label=""];')
            lines.append(f"{indent}{start} -> choice_{owner};")
            for guard, child, _ in initial_choices:
                g = f"[{guard.text}]" if guard is not None else "[else]"
                lines.append(f"{indent}choice_{owner} -> {_node(child, states)} [label={_dot_str(g)}];")
        else:
            lines.append(f"{indent}{start} -> {_node(initial_choices[0][1], states)};")
        for s in states.values():
            if s.states:
                lines.append(f"{indent}subgraph cluster_{s.name} {{")
                notes = "\\n".join([s.name] + _describe(s))
                lines.append(f"{indent}    label={_dot_str(notes)}; style=rounded;")
                block(s.states, s.initial_choices, s.name, indent + "    ")
                anchor[s.name] = f"init_{s.name}"
                lines.append(f"{indent}}}")
            else:
                text = "\\n".join([s.name] + _describe(s))
                shape = ", peripheries=2" if s.final else ""
                lines.append(f"{indent}{s.name} [label={_dot_str(text)}{shape}];")

    def _node(name, states):
        s = task.all_states()[name]
        return f"init_{name}" if s.states else name

    block(task.states, [(None, task.initial, None)], "top", "    ")
    for s in task.all_states().values():
        for tr in s.transitions:
            src = anchor.get(s.name, s.name)
            dst = anchor.get(tr.to, tr.to)
            extra = []
            if s.name in anchor:
                extra.append(f"ltail=cluster_{s.name}")
            if tr.to in anchor:
                extra.append(f"lhead=cluster_{tr.to}")
            attrs = ", ".join([f"label={_dot_str(label(tr))}"] + extra)
            lines.append(f"    {src} -> {dst} [{attrs}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def render(task: Task, fmt: str) -> str:
    return {"mermaid": to_mermaid, "dot": to_dot}[fmt](task)
