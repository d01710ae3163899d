"""The controller interface: joint state, sensed wrench and behaviour in, torques out.

Controllers know a pinocchio model of the robot, never a backend. Every law sees the
same inputs each tick, so a task file (and a state) can switch laws without touching
anything else. A new law is one file plus one line in ``controllers.REGISTRY``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np
import pinocchio as pin

from .behaviour import Behaviour
from .kinematics import Kinematics


class Controller(ABC):
    """Base of the compliant control laws.

    ``kin`` is the robot's kinematics, already updated for this tick by the run loop
    (the same pose feeds the detectors, so it is computed once). ``wrench`` is the
    environment's force on the tool in task axes (the task-axis components only).
    """

    name: ClassVar[str]

    def __init__(self, model: pin.Model, kin: Kinematics, dt: float,
                 friction: np.ndarray, effort_limit: np.ndarray, **params: float):
        self.model = model
        self.kin = kin
        self.dt = dt
        self.friction = np.asarray(friction, dtype=float)
        self.effort_limit = np.asarray(effort_limit, dtype=float)
        self.data = model.createData()
        self.params = params

    def reset(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Start from the robot's present state (at t = 0 and when switching laws)."""

    @abstractmethod
    def compute(self, q: np.ndarray, dq: np.ndarray, wrench: np.ndarray,
                behaviour: Behaviour) -> np.ndarray:
        """Joint torques for this tick."""

    @property
    def model_pose(self) -> np.ndarray | None:
        """Pose of the controller's internal model, for laws that have one (NAC)."""
        return None

    def gravity(self, q: np.ndarray) -> np.ndarray:
        return pin.computeGeneralizedGravity(self.model, self.data, q)

    def clip(self, tau: np.ndarray) -> np.ndarray:
        """Saturate at the effort limits (np.minimum/maximum: np.clip is slower here)."""
        return np.minimum(np.maximum(tau, -self.effort_limit, out=tau), self.effort_limit, out=tau)
