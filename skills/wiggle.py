"""Wiggle: a small sinusoid added to another skill's attractor on one axis, for a jammed
or tight insertion (Flexiv's PihSpiral adds one; 004 §4.3's forward clutch turns the
flange while it searches for the same reason: a part that sticks at one phase slips at
another).

A task file writes it next to ``skill:`` in any behaviour::

    behaviour:
      skill: press
      params: {axis: z, force: -20 N}
      wiggle: {axis: rz, amplitude: 2 deg, frequency: 3 Hz}

offset = amplitude · sin(2π · frequency · t) on ``axis`` (added to the pose, its
derivative to the velocity), t the wrapped skill's active time: it starts at zero (no
jump), pauses while the state is suspended and resumes in phase. Everything else (done,
force setpoints, suspend and resume) is the wrapped skill's. A behaviour with a wiggle
but no skill wiggles about where its state was entered (``hold``). On a force axis the
controller ignores the attractor, so a wiggle there does nothing: wiggle a spring axis.

The amplitude is an angle on a rotational axis (rx, ry, rz), a length on the others;
its peak speed is 2π·frequency·amplitude, which the compliant arm follows only below its
own bandwidth (a few hertz on a soft spring: the motion then shrinks).
"""

from __future__ import annotations

import math
from typing import ClassVar

from .base import Param, Skill


class Wiggle:
    # a skill with the wiggle added: the interface of Skill, by delegation

    name: ClassVar[str] = "wiggle"
    params: ClassVar[dict[str, Param]] = {
        "axis": Param("axis", "rz", "task axis the oscillation is added on"),
        "amplitude": Param("axis_length", None, "peak offset: an angle on rx, ry, rz, a length on x, y, z"),
        "frequency": Param("frequency", None, "oscillations per second", positive=True),
    }

    def __init__(self, inner: Skill, axes: tuple[str, ...], **values: float):
        unknown = set(values) - set(self.params)
        if unknown:
            raise TypeError(f"wiggle has no parameter {sorted(unknown)[0]!r}")
        p = {k: values.get(k, spec.default) for k, spec in self.params.items()}
        if p["axis"] not in axes:
            raise ValueError(f"wiggle axis {p['axis']!r} is not a task axis ({', '.join(axes)})")
        for k in ("amplitude", "frequency"):
            if p[k] is None or not math.isfinite(p[k]) or p[k] < 0:
                raise ValueError(f"wiggle {k} must be finite and not negative, got {p[k]}")
        self.inner, self.p = inner, p
        self.row = axes.index(p["axis"])
        self.w = 2 * math.pi * p["frequency"]

    # the Skill interface, delegated
    @property
    def done(self) -> bool:
        return self.inner.done

    @property
    def started(self) -> bool:
        return self.inner.started

    def start(self, pose, t: float) -> None:
        self.inner.start(pose, t)

    def suspend(self, t: float) -> None:
        self.inner.suspend(t)

    def resume(self, t: float) -> None:
        self.inner.resume(t)

    def axis_forces(self) -> dict[str, float]:
        return self.inner.axis_forces()

    def update(self, t: float):
        pose, vel = self.inner.update(t)
        pose, vel = pose.copy(), vel.copy()  # the inner skill may hand out its own arrays
        phase = self.w * self.inner.elapsed
        a = self.p["amplitude"]
        pose[self.row] += a * math.sin(phase)
        vel[self.row] += a * self.w * math.cos(phase)
        return pose, vel
