"""Attractor behaviours. A new skill is one file here plus one line in REGISTRY."""

from .base import Param, Skill
from .circle import Circle
from .gear_hunt import GearHunt
from .hold import Hold
from .lissajous import Lissajous
from .press import Press
from .raster import Raster
from .rotational_search import RotationalSearch
from .screw_insert import ScrewInsert
from .search_moves import Goto, RectSearch, Sweep
from .spiral import Spiral
from .twist_spiral import TwistSpiral
from .wiggle import Wiggle

REGISTRY: dict[str, type[Skill]] = {cls.name: cls for cls in (
    Hold, Press, Spiral, Sweep, Goto, RectSearch,
    GearHunt, ScrewInsert,      # 004 §4.4, sun gear
    RotationalSearch,           # 004 §5.6, keyed maze
    TwistSpiral,                # 004 §4.3, forward clutch
    Raster, Lissajous, Circle,  # the industrial suites' search patterns
)}

# Added on top of any skill's attractor: a behaviour's key (``wiggle: {...}``) -> class
MODIFIERS: dict[str, type] = {cls.name: cls for cls in (Wiggle,)}

__all__ = ["Param", "Skill", "REGISTRY", "MODIFIERS"]
