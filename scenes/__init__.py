"""Scenes: robot models (MJCF) and fixture builders.

``build_scene(fixture, params, seed, task_frame_origin)`` looks the fixture up in
``FIXTURES``; a new fixture is one module with a ``Fixture`` subclass (scenes/fixture.py:
its geometry and its declared ``params``) plus one line here.
"""

from __future__ import annotations

from .base import Scene, robot_path
from .fixture import Fixture, Param
from .forward_clutch import ForwardClutch
from .keyed_maze import KeyedMaze
from .multi_tier import MultiTier
from .peg_in_hole import PegInHole
from .preflight import PreflightError
from .sun_gear import SunGear

FIXTURES: dict[str, type[Fixture]] = {f.name: f for f in (
    PegInHole, MultiTier, SunGear, KeyedMaze, ForwardClutch)}


def build_scene(fixture: str, params: dict[str, float] | None, seed: int,
                task_frame_origin, robot: str = "adeptone") -> Scene:
    """Compile robot + part + fixture + floor. Params are SI floats (m, kg, ...)."""
    try:
        builder = FIXTURES[fixture]
    except KeyError:
        raise KeyError(f"unknown fixture {fixture!r}; known: {sorted(FIXTURES)}") from None
    return builder(params, seed, task_frame_origin, robot=robot).build()


__all__ = ["FIXTURES", "Fixture", "Param", "PreflightError", "Scene", "build_scene", "robot_path"]
