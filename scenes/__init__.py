"""Scenes: robot models (MJCF) and fixture builders.

``build_scene(fixture, params, seed, task_frame_origin)`` looks the fixture up in
``FIXTURES``; a new fixture is one module with a ``build_<name>`` function plus one line
here.
"""

from __future__ import annotations

from .base import Scene, robot_path
from .forward_clutch import build_forward_clutch
from .keyed_maze import build_keyed_maze
from .multi_tier import build_multi_tier
from .peg_in_hole import build_peg_in_hole
from .preflight import PreflightError
from .sun_gear import build_sun_gear

FIXTURES = {
    "peg_in_hole": build_peg_in_hole,
    "multi_tier": build_multi_tier,
    "sun_gear": build_sun_gear,
    "keyed_maze": build_keyed_maze,
    "forward_clutch": build_forward_clutch,
}


def build_scene(fixture: str, params: dict[str, float] | None, seed: int,
                task_frame_origin, robot: str = "adeptone") -> Scene:
    """Compile robot + tool + fixture + floor. Params are SI floats (m, kg, ...)."""
    try:
        builder = FIXTURES[fixture]
    except KeyError:
        raise KeyError(f"unknown fixture {fixture!r}; known: {sorted(FIXTURES)}") from None
    return builder(params, seed, task_frame_origin, robot=robot)


__all__ = ["FIXTURES", "PreflightError", "Scene", "build_scene", "robot_path"]
