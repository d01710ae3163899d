"""Compliant control laws behind one interface.

A new law is one file in this folder (its class declares its ``name``, its task-file
``params`` and its ``cite``) plus one line in ``LAWS`` below, ``"module:Class"``.
chamfer/laws.py reads the declarations through this table, without importing the laws
when they are not loaded (the loader validates ``controller:`` without pinocchio), so the
loader, the schema and the docs see a new law as soon as its line is here
(docs/extending.md).
"""

from importlib import import_module

from chamfer.laws import ALIASES, canonical

from .base import Controller
from .behaviour import Behaviour
from .kinematics import JointTarget, Kinematics, TaskFrame
from .switch import Switch

# one line per law: its module here and its class
LAWS = (
    "nac:NAC",                                 # 004 eq. 4.1-4.5
    "implicit:ImplicitForce",                  # 004 §4.3
    "stiffness:ActiveStiffness",               # 001 eq. 15.5-15.6
    "impedance:CartesianImpedance",            # 001 eq. 15.9
    "impedance_ff:ImpedanceForceFeedback",     # 001 eq. 15.13/15.16
    "opspace:OperationalSpaceImpedance",       # 002 eq. 3.11-3.14
    "current_impedance:CurrentImpedance",      # 002 eq. 3.11-3.16, rotations held (6-DOF, no F/T)
    "hybrid:HybridPositionForce",              # 001 eq. 15.21, 15.26
    "external:ExternalHybrid",                 # 001 eq. 15.28
    "position:PositionControl",                # computed torque baseline
)


def _law(entry: str) -> type[Controller]:
    module, cls = entry.split(":")
    return getattr(import_module(f"{__name__}.{module}"), cls)


# name -> class; a script may add its own law here (REGISTRY[MyLaw.name] = MyLaw)
REGISTRY: dict[str, type[Controller]] = {cls.name: cls for cls in map(_law, LAWS)}

__all__ = ["Behaviour", "Controller", "JointTarget", "Kinematics", "TaskFrame", "Switch",
           "ALIASES", "REGISTRY", "canonical"]
