"""The ``entry:`` actions that clip a variable as written: ``v = min(v, ...)`` (or
``max``) where no other action sets ``v``. Read from the task alone (no robot, no numpy),
so `chamfer validate` builds a robot to judge them only for a file that has one; the
judgement is chamfer/feasibility.py's (``_clipped_as_written``)."""

from __future__ import annotations

import ast


def clip_entries(task) -> list:
    """(state, action) for each such entry, in the states' order."""
    states = task.all_states().values()
    actions = [a for st in states for a in st.entry + st.exit] + \
              [a for st in states for tr in st.transitions for a in tr.actions]
    setters = [getattr(a, "target", None) for a in actions if getattr(a, "expr", None) is not None]
    out = []
    for st in states:
        for a in st.entry:
            tree = getattr(getattr(a, "expr", None), "tree", None)
            if (isinstance(tree, ast.Call) and isinstance(tree.func, ast.Name) and tree.func.id in ("min", "max")
                    and any(isinstance(x, ast.Name) and x.id == a.target for x in tree.args)
                    and setters.count(a.target) == 1):
                out.append((st, a))
    return out
