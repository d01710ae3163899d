"""Extensions installed as packages: skills, detector kinds and control laws from another
distribution, registered when Chamfer's commands start (docs/extending.md).

A package declares a module in its ``pyproject.toml``::

    [project.entry-points."chamfer.extensions"]
    my_cell = "my_cell.chamfer_ext"

and that module's registry lines (``skills.REGISTRY[MySkill.name] = MySkill``, …) run
when it is imported. ``chamfer`` imports every such module before it reads a task file;
so do the worker processes of ``sweep``, ``test`` and ``tune`` (chamfer/pool.py, on Ray
too) and the pytest plugin. Nothing here is imported by the task program itself.
"""

from __future__ import annotations

from importlib.metadata import entry_points

GROUP = "chamfer.extensions"
_loaded: list[str] | None = None


class ExtensionError(RuntimeError):
    """An installed extension that cannot be imported (its message names it)."""


def load() -> list[str]:
    """Import every installed extension, once per process; the names loaded."""
    global _loaded
    if _loaded is None:
        names = []
        for ep in sorted(entry_points(group=GROUP), key=lambda ep: ep.name):
            try:
                ep.load()
            except Exception as e:  # noqa: BLE001 - any failure of a user's module, named
                raise ExtensionError(f"extension {ep.name!r} ({ep.value}) failed to load: "
                                     f"{type(e).__name__}: {e}") from None
            names.append(ep.name)
        _loaded = names
    return _loaded
