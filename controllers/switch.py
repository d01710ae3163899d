"""Switching laws and gains between states without torque jumps.

``Switch`` is itself a Controller holding several laws. ``select(name, q, dq)`` starts
the new law from the robot's present state (its ``reset``: a NAC model placed on the
robot, an IK target on the joints, integrals cleared) and cross-fades the torques of the
old and the new law over ``blend_time`` (s) with a smooth step, computing both
meanwhile. A state's gain or force change (stiffness, damping, force setpoint) is
smoothed likewise: the behaviour's arrays pass through a first-order filter of time
constant ``gain_time`` (s; 0 disables), so a step in a setpoint is a ramp in torque.

Hook for the run loop / task language: build ``Switch(model, kin, dt, friction,
effort_limit, laws={"nac": {...params}, "hybrid": {...}}, initial="nac")`` in place of
the single law, and on a state's entry call ``select(state.controller, q, dq)``.
"""

from __future__ import annotations

import numpy as np

from .base import Controller
from .behaviour import Behaviour


class Switch(Controller):
    name = "switch"

    def __init__(self, model, kin, dt, friction, effort_limit, *, laws: dict,
                 initial: str, blend_time: float = 0.05, gain_time: float = 0.02,
                 registry: dict | None = None, **params):
        super().__init__(model, kin, dt, friction, effort_limit, **params)
        if registry is None:
            from . import REGISTRY as registry
        self.laws = {name: registry[name](model, kin, dt, friction, effort_limit, **(p or {}))
                     for name, p in laws.items()}
        self.active = self.laws[initial]
        self.active_name = initial
        self.previous: Controller | None = None
        self.blend_time = blend_time
        self._t = blend_time
        self._alpha = 1.0 - np.exp(-dt / gain_time) if gain_time > 0 else 1.0
        self._gains: list[np.ndarray] | None = None
        self._filtered: Behaviour | None = None

    def reset(self, q, dq):
        super().reset(q, dq)
        self.active.reset(q, dq)
        self.previous = None   # a blend under way ends: the active law alone
        self._gains = self._filtered = None   # the gain filter starts again from the behaviour's

    def select(self, name: str, q: np.ndarray, dq: np.ndarray) -> None:
        """Switch to law ``name`` (no-op if active), blending over blend_time."""
        if name == self.active_name:
            return
        new = self.laws[name]
        new.reset(q, dq)
        self.previous, self.active, self.active_name = self.active, new, name
        self._t = 0.0

    @property
    def model_pose(self):
        return self.active.model_pose

    def _smooth(self, b: Behaviour) -> Behaviour:
        if self._alpha >= 1.0:
            return b
        src = (b.stiffness, b.damping, b.force)
        if self._gains is None:
            self._gains = [a.astype(float, copy=True) for a in src]
        for g, a in zip(self._gains, src):
            g += self._alpha * (a - g)
        f = self._filtered
        if f is None:
            f = self._filtered = Behaviour(b.attractor, b.attractor_velocity, *self._gains,
                                           b.force_axis, b.attractor_acceleration)
        f.attractor, f.attractor_velocity = b.attractor, b.attractor_velocity
        f.force_axis, f.attractor_acceleration = b.force_axis, b.attractor_acceleration
        return f

    def compute(self, q, dq, wrench, behaviour, load=None):
        b = self._smooth(behaviour)
        tau = self.active.compute(q, dq, wrench, b, load).copy()
        if self.previous is not None:
            self._t += self.dt
            s = min(self._t / self.blend_time, 1.0)
            if s >= 1.0:
                self.previous = None
            else:
                s = s * s * (3.0 - 2.0 * s)  # smooth step: no jump in the torque rate either
                old = self.previous.compute(q, dq, wrench, b, load)
                tau = old + s * (tau - old)
        return self.clip(tau)
