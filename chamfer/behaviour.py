"""The controller's input for one tick: what the active state asks of the robot.

A behaviour is the continuous half of a hybrid-automaton state (004 ch. 5): an attractor
(pose and velocity in the task frame, moved by a skill) and, per task axis, either a
virtual spring-damper to that attractor or a force setpoint. Axes on a force setpoint are
Mason's artificial force constraints; the others are position constraints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class Behaviour:
    """Per-axis targets in task coordinates (SI: m, rad, N, N·m).

    All arrays have one entry per task axis (for the AdeptOne: x, y, z, rz).
    On an axis where ``force_axis`` is true the controller applies ``force`` and
    ignores the spring on that axis (damping still acts, to bound the speed).
    """

    attractor: np.ndarray
    attractor_velocity: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    force: np.ndarray
    force_axis: np.ndarray = field(default=None)  # bool mask
    # optional: the laws with inertia feed-forward (opspace, impedance_ff) use it
    attractor_acceleration: np.ndarray = field(default=None)
    # optional: (stiffness, damping, force, force_axis) per axis as plain values, from
    # whoever holds them fixed for a while (the executor, once per state), so that the
    # tick does not convert them again; None: read from the arrays
    gains: list | None = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        if self.force_axis is None:
            self.force_axis = np.zeros(len(self.attractor), dtype=bool)
        if self.attractor_acceleration is None:
            self.attractor_acceleration = np.zeros(len(self.attractor))

    @classmethod
    def hold(cls, pose: np.ndarray, stiffness: np.ndarray, damping: np.ndarray) -> "Behaviour":
        """Spring every axis to a fixed pose: what the safety supervisor falls back to."""
        n = len(pose)
        return cls(np.array(pose, float), np.zeros(n), np.array(stiffness, float),
                   np.array(damping, float), np.zeros(n), np.zeros(n, dtype=bool))

    def virtual_force(self, pose: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """f_vir of 004 eq. 4.1 / 4.5: spring-dampers from ``pose`` to the attractor.

        On a force axis the spring is replaced by the setpoint; its damper then acts on
        the absolute velocity, so an axis pushing into free space reaches a terminal
        speed (force / damping) instead of accelerating without bound.
        """
        return np.array(self.virtual_force_values(np.asarray(pose, float).tolist(),
                                                  np.asarray(velocity, float).tolist()))

    def virtual_force_values(self, pose: list, velocity: list) -> list:
        """``virtual_force`` of plain lists, as a list (for a law that stays in floats)."""
        # axis by axis in plain floats: the array form's arithmetic in the same order, at a
        # third of its cost on a handful of axes
        if self.gains is not None:
            return [f - d * v if m else k * (a - p) + d * (av - v)
                    for a, p, av, v, (k, d, f, m) in zip(
                        self.attractor.tolist(), pose, self.attractor_velocity.tolist(), velocity, self.gains)]
        return [f - d * v if m else k * (a - p) + d * (av - v)
                for a, p, av, v, k, d, f, m in zip(
                    self.attractor.tolist(), pose, self.attractor_velocity.tolist(), velocity,
                    self.stiffness.tolist(), self.damping.tolist(), self.force.tolist(),
                    self.force_axis.tolist())]


def held_attractor(attractor: np.ndarray, pose: list, stiffness: list, cap: list) -> np.ndarray:
    """The attractor a spring capped at ``cap`` pulls towards: on each axis where
    stiffness x (attractor - pose) would exceed ±cap, the attractor is brought to
    cap / stiffness from the pose, so the spring asks the cap and no more (a behaviour's
    ``max_spring_force``: what the arm can hold). Elsewhere it is the attractor itself,
    to the bit (an axis with an infinite cap, or one whose spring stays within it).

    The cap moves the attractor the law sees, not the skill's path: where the parts stop
    the tool (004 §5.6: the holes above hold the peg) the spring pulls with the cap while
    the path runs on, and once the tool is free it follows again from where it is."""
    out = None
    for i, (a, p, k, c) in enumerate(zip(attractor.tolist(), pose, stiffness, cap)):
        e = a - p
        if k * abs(e) > c:   # c = inf: never; NaN anywhere: left for the guard to refuse
            if out is None:
                out = attractor.copy()
            out[i] = p + math.copysign(c / k, e)
    return attractor if out is None else out
