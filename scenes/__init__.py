"""Scenes: robot models (MJCF) and fixture builders.

``build_scene(fixture, params, seed, task_frame_origin)`` looks the fixture up in
``FIXTURES``; a new fixture is one module with a ``Fixture`` subclass (scenes/fixture.py:
its geometry) plus its declared ``params`` in scenes/declared.py and one line here.

Importing the package loads no builder and no MuJoCo: ``catalog()`` (what the task-file
loader and ``chamfer validate`` check a scene against) reads scenes/declared.py alone, and
the builders' names below are imported when first used.
"""

from __future__ import annotations

import importlib

from .declared import Param, catalog

# a name of the package -> the module that defines it, imported on first use (PEP 562)
_LATER = {"Fixture": ".fixture", "FromFiles": ".parts", "PartError": ".base", "PreflightError": ".preflight",
          "Scene": ".base", "robot_path": ".base"}


_FIXTURES: dict = {}   # ``FIXTURES``: name -> builder class, filled on first use


def _fixtures() -> dict:
    if not _FIXTURES:
        from .forward_clutch import ForwardClutch
        from .keyed_maze import KeyedMaze
        from .multi_tier import MultiTier
        from .peg_in_hole import PegInHole
        from .sun_gear import SunGear

        _FIXTURES.update({f.name: f for f in (PegInHole, MultiTier, SunGear, KeyedMaze, ForwardClutch)})
    return _FIXTURES


def __getattr__(name: str):
    if name == "FIXTURES":
        return _fixtures()
    if name not in _LATER:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_LATER[name], __name__), name)
    globals()[name] = value   # looked up once: a later use is a plain attribute
    return value


def build_scene(fixture: str | None, params: dict[str, float] | None, seed: int,
                task_frame_origin, robot: str = "adeptone", part: dict | None = None,
                fixture_file: dict | None = None, task_frame_yaw: float = 0.0) -> "Scene":
    """Compile robot + part + fixture + floor. Params are SI floats (m, kg, ...).
    ``part`` and ``fixture_file`` (the task file's mappings, automata/scene.py) build a
    scene from the user's files instead of a named fixture, placed in the task frame
    (origin and yaw; the built-in fixtures take its origin)."""
    if fixture_file is not None:
        from .parts import FromFiles

        return FromFiles(params, seed, task_frame_origin, robot, part=part, fixture=fixture_file,
                         task_frame_yaw=task_frame_yaw).build()
    fixtures = _fixtures()
    try:
        builder = fixtures[fixture]
    except KeyError:
        raise KeyError(f"unknown fixture {fixture!r}; known: {sorted(fixtures)}") from None
    return builder(params, seed, task_frame_origin, robot=robot).build()


__all__ = ["FIXTURES", "Fixture", "FromFiles", "Param", "PartError", "PreflightError", "Scene", "build_scene",
           "catalog", "robot_path"]
