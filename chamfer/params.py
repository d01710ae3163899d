"""A parameter as an extension point declares it (a skill, a control law): its quantity,
its default, what it does, and the sign a value must have. The loader checks task files
against these declarations, the schema and the docs are generated from them; nothing here
imports a robot model.

``quantity``: a unit kind of ``automata/units.py`` ("length", "frequency", ...),
"number" (a plain number, SI), "bool", "choice" (one of ``choices``), or a skill's own
("axis", "direction"). ``default=None``: required (skills) or "not set" (laws).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

NAMES = ("axis", "direction", "choice")  # quantities that are names, not numbers


@dataclass(frozen=True)
class Param:
    """One parameter as the task file writes it: its quantity, default and sign.

    Every numeric parameter must be finite; ``positive`` ones > 0 (a speed, a step: a
    zero or negative one would stall or run a search backwards without end),
    ``nonnegative`` ones >= 0 (a radius, a count). The loader checks a written value
    against this declaration, the skill checks it again when it is made (a value
    computed from an expression on entry)."""

    quantity: str  # "length", "speed", "angle", "time", "force", "number", "choice", ...
    default: float | str | None = None  # None: required
    doc: str = ""
    choices: tuple[str, ...] = ()  # a "choice" parameter: one of these names
    positive: bool = False
    nonnegative: bool = False

    def problem(self, value) -> str | None:
        """Why ``value`` does not fit this parameter, or None when it does."""
        if self.quantity in NAMES or self.choices:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return "must be a number"
        if not math.isfinite(value):
            return "must be finite"
        if self.positive and not value > 0:
            return "must be positive"
        if self.nonnegative and value < 0:
            return "must not be negative"
        return None
