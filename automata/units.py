"""Values with units: ``30 N``, ``11 mm``, ``5 deg``, ``2000 N/m``, ``60 s``, plain numbers.

Every value is converted to SI once, at load time, and carries a quantity *kind* so that
a value written in the wrong unit is an error ("x stiffness expects N/m, got mm").
Translational and rotational variants are distinct kinds (force/torque,
stiffness/rot_stiffness, ...): an axis name decides which one it expects (see
``axis_kind``).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

# unit text -> (factor to SI, kind). Spelling: products with '*', one '/' (or several).
UNITS: dict[str, tuple[float, str]] = {
    # length
    "m": (1.0, "length"), "cm": (1e-2, "length"), "mm": (1e-3, "length"), "um": (1e-6, "length"),
    # angle
    "rad": (1.0, "angle"), "deg": (math.pi / 180.0, "angle"),
    # time
    "s": (1.0, "time"), "ms": (1e-3, "time"), "us": (1e-6, "time"), "min": (60.0, "time"),
    # force and torque
    "N": (1.0, "force"), "kN": (1e3, "force"),
    "N*m": (1.0, "torque"), "N*mm": (1e-3, "torque"),
    # speed
    "m/s": (1.0, "speed"), "mm/s": (1e-3, "speed"), "cm/s": (1e-2, "speed"),
    "rad/s": (1.0, "angular_speed"), "deg/s": (math.pi / 180.0, "angular_speed"),
    # stiffness and damping
    "N/m": (1.0, "stiffness"), "N/mm": (1e3, "stiffness"),
    "N*m/rad": (1.0, "rot_stiffness"),
    "N*s/m": (1.0, "damping"),
    "N*m*s/rad": (1.0, "rot_damping"),
    # others
    "kg": (1.0, "mass"), "g": (1e-3, "mass"),
    "kg/m^3": (1.0, "density"), "g/cm^3": (1e3, "density"),
    "Hz": (1.0, "frequency"), "kHz": (1e3, "frequency"),
}

# kind -> dimension: exponents of (m, kg, s, rad). Angles keep their own exponent, so
# a torque (N*m) and a rotational stiffness (N*m/rad) stay apart. Each kind of UNITS has one;
# a product or quotient in an expression gets the kind of its dimension (see kind_of).
DIMENSIONS: dict[str, tuple[int, int, int, int]] = {
    "number": (0, 0, 0, 0), "length": (1, 0, 0, 0), "mass": (0, 1, 0, 0), "time": (0, 0, 1, 0),
    "angle": (0, 0, 0, 1), "force": (1, 1, -2, 0), "torque": (2, 1, -2, 0),
    "speed": (1, 0, -1, 0), "angular_speed": (0, 0, -1, 1), "frequency": (0, 0, -1, 0),
    "stiffness": (0, 1, -2, 0), "rot_stiffness": (2, 1, -2, -1),
    "damping": (0, 1, -1, 0), "rot_damping": (2, 1, -1, -1), "density": (-3, 1, 0, 0),
}
_NAMED = {d: k for k, d in DIMENSIONS.items()}
_DERIVED: dict[str, tuple[int, int, int, int]] = {}  # SI spelling -> dimension, as met


def _spell(dim) -> str:
    """The SI spelling of a dimension no kind names, in N, m, s, rad or, when shorter, in
    kg, m, s, rad: ``(3, 1, -2, 0)`` -> ``N*m^2``, ``(0, -1, 2, 0)`` -> ``m/N``,
    ``(0, -1, 0, 0)`` -> ``1/kg``."""
    m, kg, s, rad = dim
    factors = (("N", kg), ("m", m - kg), ("s", s + 2 * kg), ("rad", rad))
    base = (("kg", kg), ("m", m), ("s", s), ("rad", rad))
    if sum(abs(e) for _, e in base) < sum(abs(e) for _, e in factors):
        factors = base
    up = [u if e == 1 else f"{u}^{e}" for u, e in factors if e > 0]
    down = [u if e == -1 else f"{u}^{-e}" for u, e in factors if e < 0]
    text = "*".join(up) or "1"
    if down:
        text += "/" + (down[0] if len(down) == 1 else "(" + "*".join(down) + ")")
    return text


def dimension(kind: str) -> tuple[int, int, int, int]:
    """The dimension of a quantity kind, named (``"force"``) or derived (``"N*m^2"``)."""
    return DIMENSIONS[kind] if kind in DIMENSIONS else _DERIVED[kind]


def kind_of(dim) -> str:
    """The kind of a dimension: its name when it has one, else its SI spelling, a derived
    kind that fits only the same dimension."""
    dim = tuple(dim)
    if dim in _NAMED:
        return _NAMED[dim]
    text = _spell(dim)
    _DERIVED[text] = dim
    return text


# A compound unit: the table's single units (no '*', '/' or '^'), each with an optional
# power, joined by '*', with at most one '/' before one of them or a parenthesised
# product: the spelling ``_spell`` prints (``N*s``, ``N/s``, ``m/s^2``, ``N/(m*s)``,
# ``1/kg``), so a derived kind's value can be written as its messages name it. Its kind
# is its dimension's (``kind_of``): named (``kN*m`` a torque) or derived.
_ATOMS = {u: v for u, v in UNITS.items() if not set(u) & set("*/^")}
_FACTOR = "(?:{})(?:\\^[1-9])?".format("|".join(re.escape(u) for u in sorted(_ATOMS, key=len, reverse=True)))
_PER = rf"/(?:{_FACTOR}|\({_FACTOR}(?:\*{_FACTOR})+\))"
# in an expression no "1/kg": "11/kg" would read as 1 times 1/kg
COMPOUND = rf"{_FACTOR}(?:\*{_FACTOR})*(?:{_PER})?"
_VALUE_UNIT_RE = re.compile(rf"{COMPOUND}|1{_PER}")


def lookup_unit(text: str) -> tuple[float, str] | None:
    """``(factor to SI, kind)`` of a unit of the table or a compound of its single units
    (``"N*s"`` -> ``(1.0, "N*s")``, ``"kN*m"`` -> ``(1000.0, "torque")``); None when it is
    neither. A compound without a dimension (``m/mm``) is refused: write a plain number."""
    if text in UNITS:
        return UNITS[text]
    return _compound(text) if _VALUE_UNIT_RE.fullmatch(text) else None


def _compound(text: str) -> tuple[float, str]:
    """A compound's factor and kind from its single units (the table's compound units
    read the same, tests/test_units_values.py)."""
    factor, dim = 1.0, [0, 0, 0, 0]
    num, _, den = text.partition("/")
    for sign, part in ((1, num), (-1, den.strip("()"))):
        for f in filter(None, part.split("*")):
            atom, _, power = f.partition("^")
            if atom == "1":
                continue
            scale, kind = _ATOMS[atom]
            e = sign * int(power or 1)
            factor *= scale ** e
            dim = [a + e * b for a, b in zip(dim, DIMENSIONS[kind])]
    if not any(dim):
        raise UnitError(f"unit {text!r} has no dimension: write a plain number")
    return factor, kind_of(dim)


# the unit a message suggests for a kind
CANONICAL: dict[str, str] = {}
for _u, (_f, _k) in UNITS.items():
    if _f == 1.0 and _k not in CANONICAL:
        CANONICAL[_k] = _u
CANONICAL["number"] = "a plain number"

# Translational kind -> its rotational counterpart (for axes such as rz).
ROTATIONAL = {"length": "angle", "force": "torque", "speed": "angular_speed",
              "stiffness": "rot_stiffness", "damping": "rot_damping"}

# A number at the start of the (stripped) text; the unit is the rest. Matched without a
# trailing group, so the time is linear in the text's length whatever its spaces.
_NUMBER_RE = re.compile(r"[-+]?(?:(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?|(?:nan|inf(?:inity)?)(?![A-Za-z]))",
                        re.IGNORECASE)
MAX_VALUE_LEN = 100  # characters of a value with units ("30 N"): longer is not a value


class UnitError(ValueError):
    """A value that does not parse, or has a unit that does not fit its quantity."""


class NonFiniteValue(UnitError):
    """A value that parses but is not finite (``1e400 N/m``, ``.nan``): a value still,
    never text for an expression to read."""


class WrongUnit(UnitError):
    """A value whose unit is not of the quantity asked (``x stiffness expects N/m, got
    mm``): a value still, never text for an expression to read."""


@dataclass(frozen=True)
class Quantity:
    value: float  # SI
    kind: str     # "length", "force", ..., "number"
    unit: str     # as written ("" for a plain number)


def normalize_unit(unit: str) -> str:
    return unit.replace("·", "*").replace(" ", "").replace("\t", "").replace("µ", "u")


def parse_quantity(text, finite: bool = True) -> Quantity:
    """``"15 mm/s"`` -> Quantity(0.015, "speed", "mm/s"); ``3`` -> Quantity(3.0, "number", "").

    The value must be finite (``1e400 mm``, ``.nan`` are errors) unless ``finite`` is
    False: an injected sensor fault may be ``nan`` or ``inf``."""
    if isinstance(text, bool):
        raise UnitError(f"expected a number, got {text!r}")
    if isinstance(text, (int, float)):
        try:
            q = Quantity(float(text), "number", "")
        except OverflowError:
            raise NonFiniteValue("number too large") from None
        return _finite(q, text, finite)
    if not isinstance(text, str):
        raise UnitError(f"expected a value such as '30 N', got {type(text).__name__}")
    if len(text) > MAX_VALUE_LEN:
        raise UnitError(f"expected a value such as '30 N', got {len(text)} characters")
    stripped = text.strip()
    m = _NUMBER_RE.match(stripped)
    if not m:
        raise UnitError(f"expected a value such as '30 N', got {text!r}")
    number, unit = float(m.group()), normalize_unit(stripped[m.end():])
    if not unit:
        return _finite(Quantity(number, "number", ""), text, finite)
    known = lookup_unit(unit)
    if known is None:
        raise UnitError(f"unknown unit {unit!r} in {text!r}")
    factor, kind = known
    return _finite(Quantity(number * factor, kind, unit), text, finite)


def _finite(q: Quantity, text, finite: bool) -> Quantity:
    if finite and not math.isfinite(q.value):
        raise NonFiniteValue(f"expected a finite value, got {text!r}")
    return q


def axis_kind(kind: str, axis: str) -> str:
    """The kind a per-axis value has on ``axis``: rotational axes (rx, ry, rz) turn
    length into angle, force into torque, stiffness into N*m/rad, and so on."""
    if axis.startswith("r") and len(axis) == 2:
        return ROTATIONAL.get(kind, kind)
    return kind


def describe(kinds) -> str:
    if isinstance(kinds, str):
        kinds = (kinds,)
    return " or ".join(CANONICAL.get(k, k) for k in kinds)


def parse_value(text, expect, what: str = "value", finite: bool = True) -> float:
    """SI value of ``text``, checked against ``expect`` (a kind or a collection of kinds).

    A plain number is accepted only where ``"number"`` is expected, except 0, which
    fits any quantity. Raises UnitError with a message such as
    ``x stiffness expects N/m, got mm``.
    """
    q = parse_quantity(text, finite)
    kinds = (expect,) if isinstance(expect, str) else tuple(expect)
    if q.kind in kinds:
        return q.value
    if q.kind == "number" and q.value == 0.0:
        return 0.0
    got = q.unit if q.unit else "a plain number"
    raise WrongUnit(f"{what} expects {describe(kinds)}, got {got}")
