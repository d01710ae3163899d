"""The skill interface: an attractor behaviour that can start, suspend and resume.

A skill moves the attractor (004 §4.3: "search trajectories were invoked through the use
of virtual attractors"). It knows nothing of robots or physics: it sees the task-frame
pose when it starts or resumes, and the clock. Its progress (how far a spiral has
wound) lives in the instance, so a suspended skill resumes where it was (004 Fig. 5.8).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar

import numpy as np

from chamfer.params import NAMES, Param  # noqa: F401 - skills declare their parameters with it


class Skill(ABC):
    """Base of all skills: an attractor behaviour a state names (``skill: NAME``).

    A subclass declares ``name`` and ``params`` (name -> ``Param``: quantity, default,
    description, sign), implements ``attractor()`` -> (pose, velocity) in task axes (m,
    rad; m/s, rad/s) after ``self.elapsed`` seconds active, and may implement
    ``_begin()`` (a fresh start; ``self.origin`` is the pose it starts from, an array,
    ``self.at`` the same as Python floats, for scalar arithmetic) and
    ``axis_forces()`` (force setpoints it imposes). ``self.p`` holds the parameters'
    values (SI); ``self.done = True`` raises the event ``done``. Register it with
    ``chamfer.skills.REGISTRY[MySkill.name] = MySkill`` (docs/extending.md).

    Raises (when made): TypeError for an unknown or missing parameter, ValueError for
    a value its declaration refuses (not finite, wrong sign).

    Example::

        class Hold(Skill):
            name = "hold"
            params = {}

            def attractor(self):
                return self.origin, self.still
    """

    name: ClassVar[str]
    params: ClassVar[dict[str, Param]] = {}
    # the compiled kernels (chamfer/jit.py) its tick calls: resolved when a run is built,
    # never at a state's entry inside the loop
    kernels: ClassVar[tuple] = ()

    def __init__(self, **values: float):
        unknown = set(values) - set(self.params)
        if unknown:
            raise TypeError(f"skill {self.name!r} has no parameter {sorted(unknown)[0]!r}")
        for k, v in values.items():
            why = self.params[k].problem(v)
            if why:
                raise ValueError(f"skill {self.name!r} parameter {k!r} {why}, got {v!r}")
        self.p = {k: (values[k] if k in values else spec.default) for k, spec in self.params.items()}
        missing = [k for k, v in self.p.items() if v is None]
        if missing:
            raise TypeError(f"skill {self.name!r} needs parameter {missing[0]!r}")
        self.origin: np.ndarray | None = None
        self.elapsed = 0.0  # active time: does not run while suspended
        self._t_last: float | None = None
        self.done = False  # set by a skill that has run its course (a search exhausted)

    @property
    def started(self) -> bool:
        return self.origin is not None

    def start(self, pose: np.ndarray, t: float) -> None:
        """Begin afresh with the attractor at ``pose`` (the robot's pose on entry)."""
        self.origin = np.array(pose, dtype=float)
        # its values as Python floats: a skill's per-tick scalar arithmetic on numpy
        # scalars costs about four times as much, with the same IEEE results
        self.at = self.origin.tolist()
        self.still = np.zeros_like(self.origin)  # a zero attractor velocity, allocated once
        self.elapsed = 0.0
        self._t_last = t
        self.done = False
        self._begin()

    def suspend(self, t: float) -> None:
        self._advance(t)
        self._t_last = None

    def resume(self, t: float) -> None:
        """Continue from where the skill was suspended; its clock skips the pause."""
        self._t_last = t

    def update(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Attractor pose and velocity at time ``t``."""
        if self._t_last is not None:  # ``_advance``, inlined: every tick of every skill
            self.elapsed += t - self._t_last
            self._t_last = t
        return self.attractor()

    def _advance(self, t: float) -> None:
        if self._t_last is not None:
            self.elapsed += t - self._t_last
            self._t_last = t

    def axis_forces(self) -> dict[str, float]:
        """Force setpoints this skill imposes, by task-axis name (press uses it). Read
        when the skill's state becomes active and held while it stays so."""
        return {}

    def _begin(self) -> None:  # hook for skills with state beyond elapsed time
        pass

    @abstractmethod
    def attractor(self) -> tuple[np.ndarray, np.ndarray]:
        """Pose and velocity of the attractor after ``self.elapsed`` seconds active."""
