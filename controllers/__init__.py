"""Compliant control laws behind one interface. A new law: one file, one registry line
here, and its declaration (name, parameters) in ``chamfer/laws.py``."""

from chamfer.laws import ALIASES, LAWS, canonical

from .base import Controller
from .current_impedance import CurrentImpedance
from .behaviour import Behaviour
from .external import ExternalHybrid
from .hybrid import HybridPositionForce
from .impedance import CartesianImpedance
from .impedance_ff import ImpedanceForceFeedback
from .implicit import ImplicitForce
from .kinematics import JointTarget, Kinematics, TaskFrame
from .nac import NAC
from .opspace import OperationalSpaceImpedance
from .position import PositionControl
from .stiffness import ActiveStiffness
from .switch import Switch

REGISTRY: dict[str, type[Controller]] = {cls.name: cls for cls in (
    NAC,                        # 004 eq. 4.1-4.5
    ImplicitForce,              # 004 §4.3
    ActiveStiffness,            # 001 eq. 15.5-15.6
    CartesianImpedance,         # 001 eq. 15.9
    ImpedanceForceFeedback,     # 001 eq. 15.13/15.16
    OperationalSpaceImpedance,  # 002 eq. 3.11-3.14
    CurrentImpedance,           # 002 eq. 3.11-3.16, rotations held (6-DOF, no F/T)
    HybridPositionForce,        # 001 eq. 15.21, 15.26
    ExternalHybrid,             # 001 eq. 15.28
    PositionControl,            # computed torque baseline
)}

if set(REGISTRY) != set(LAWS):  # chamfer/laws.py declares every law of the registry
    raise ImportError(f"controllers.REGISTRY {sorted(REGISTRY)} and chamfer.laws {sorted(LAWS)} differ")

__all__ = ["Behaviour", "Controller", "JointTarget", "Kinematics", "TaskFrame", "Switch",
           "ALIASES", "REGISTRY", "canonical"]
