"""Compliant control laws behind one interface. A new law: one file + one registry line."""

from .base import Controller
from .behaviour import Behaviour
from .implicit import ImplicitForce
from .kinematics import Kinematics, TaskFrame
from .nac import NAC

REGISTRY: dict[str, type[Controller]] = {cls.name: cls for cls in (NAC, ImplicitForce)}

__all__ = ["Behaviour", "Controller", "Kinematics", "TaskFrame", "REGISTRY"]
