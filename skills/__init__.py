"""Attractor behaviours. A new skill is one file here plus one line in REGISTRY."""

from .base import Param, Skill
from .hold import Hold
from .press import Press
from .search_moves import Goto, RectSearch, Sweep
from .spiral import Spiral

REGISTRY: dict[str, type[Skill]] = {cls.name: cls for cls in (Hold, Press, Spiral, Sweep, Goto, RectSearch)}

__all__ = ["Param", "Skill", "REGISTRY"]
