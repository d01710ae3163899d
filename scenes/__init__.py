"""Scenes: robot models (MJCF) and fixture builders.

``build_scene(fixture, params, seed, task_frame_origin)`` looks the fixture up in
``FIXTURES``; a new fixture is one module with a ``Fixture`` subclass (scenes/fixture.py:
its geometry and its declared ``params``) plus one line here.
"""

from __future__ import annotations

from .base import PartError, Scene, robot_path
from .fixture import Fixture, Param
from .forward_clutch import ForwardClutch
from .keyed_maze import KeyedMaze
from .multi_tier import MultiTier
from .parts import FromFiles
from .peg_in_hole import PegInHole
from .preflight import PreflightError
from .sun_gear import SunGear

FIXTURES: dict[str, type[Fixture]] = {f.name: f for f in (
    PegInHole, MultiTier, SunGear, KeyedMaze, ForwardClutch)}


def catalog() -> dict[str, dict[str, Param]]:
    """Each fixture's declared parameters, by name ("files": a scene from the user's
    files): what the task-file loader checks ``scene:`` against."""
    return {name: f.params for name, f in FIXTURES.items()} | {"files": FromFiles.params}


def build_scene(fixture: str | None, params: dict[str, float] | None, seed: int,
                task_frame_origin, robot: str = "adeptone", part: dict | None = None,
                fixture_file: dict | None = None, task_frame_yaw: float = 0.0) -> Scene:
    """Compile robot + part + fixture + floor. Params are SI floats (m, kg, ...).
    ``part`` and ``fixture_file`` (the task file's mappings, automata/scene.py) build a
    scene from the user's files instead of a named fixture, placed in the task frame
    (origin and yaw; the built-in fixtures take its origin)."""
    if fixture_file is not None:
        return FromFiles(params, seed, task_frame_origin, robot, part=part, fixture=fixture_file,
                         task_frame_yaw=task_frame_yaw).build()
    try:
        builder = FIXTURES[fixture]
    except KeyError:
        raise KeyError(f"unknown fixture {fixture!r}; known: {sorted(FIXTURES)}") from None
    return builder(params, seed, task_frame_origin, robot=robot).build()


__all__ = ["FIXTURES", "Fixture", "FromFiles", "Param", "PartError", "PreflightError", "Scene", "build_scene",
           "catalog", "robot_path"]
