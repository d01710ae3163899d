"""Shared helpers of the section parsers: located errors, keys, units, expressions.

``Ctx`` carries what every parser needs (the file, the robot's axes, the names that
expressions may read) and turns every problem into a ``TaskError`` located at the key or
value that caused it.
"""

from __future__ import annotations

import difflib
import keyword
import math
import re

from .errors import ExpressionError
from .expressions import FUNCTIONS, compile_assignment, compile_expr, kind_name
from .schema import Loc
from .source import MDict, MList
from .units import UnitError, axis_kind, parse_quantity, parse_value

IDENT = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
# Python keywords would not parse inside an expression; the rest are words of the language.
RESERVED = set(FUNCTIONS) | set(keyword.kwlist) | {"done", "true", "false", "reset", "fault_event"}
RESET_RE = re.compile(r"^\s*reset\s*\(\s*([A-Za-z][A-Za-z0-9_]*)\s*\)\s*$")
# The safety supervisor's limit on the sensed force (chamfer/safety.py, Limits.max_force;
# a test keeps the two equal). A force setpoint above it could only end in a fault.
FORCE_LIMIT = 200.0  # N


def suggest(word, choices) -> str:
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


class Ctx:
    """Shared helpers for section parsers: located errors, units, expressions."""

    def __init__(self, file: str):
        self.file = file
        self.names: dict[str, str | None] = {}      # signals + variables -> kind
        self.variables: dict[str, str | None] = {}  # variable -> kind
        self.axes: tuple[str, ...] = ()
        self.detectors: dict = {}                   # name -> DetectorSpec, as parsed
        self.robot: str = "robot"
        self.max_torque = math.inf                  # N·m, the robot's wrist (robots.py)

    def loc_of(self, node, default: Loc | None = None) -> Loc:
        return getattr(node, "loc", None) or default or Loc(self.file, 1, 1)

    def key_loc(self, m, key) -> Loc:
        return m.kloc.get(key, m.loc) if isinstance(m, MDict) else self.loc_of(m)

    def val_loc(self, m, key) -> Loc:
        if isinstance(m, MList):
            return m.locs[key]
        return m.vloc.get(key, m.loc) if isinstance(m, MDict) else self.loc_of(m)

    def mapping(self, node, what: str, loc: Loc) -> MDict:
        if node is None:
            return MDict(loc)
        if not isinstance(node, MDict):
            raise loc.error(f"{what} must be a mapping (key: value), got {show(node)}")
        return node

    def sequence(self, node, loc: Loc) -> MList:
        if isinstance(node, MList):
            return node
        if node is None:
            return MList(loc)
        lst = MList(loc)  # a single item stands for a one-item list
        lst.append(node)
        lst.locs.append(loc)
        return lst

    def check_keys(self, m: MDict, allowed, what: str) -> None:
        for k in m:
            if k not in allowed:
                raise self.key_loc(m, k).error(
                    f"unknown key {k!r} in {what} (allowed: {', '.join(allowed)}){suggest(k, allowed)}")

    def one_of(self, m: MDict, keys: tuple[str, str], what: str, alternatives: str | None = None) -> str:
        """The one of ``keys`` that ``m`` gives; an error naming them if it gives none or both."""
        given = [k for k in keys if k in m]
        if len(given) != 1:
            alternatives = alternatives or f"'{keys[0]}' or '{keys[1]}'"
            raise m.loc.error(f"{what}: give exactly one of {alternatives}")
        return given[0]

    def require(self, m: MDict, key: str, what: str) -> None:
        if key not in m:
            raise m.loc.error(f"{what} needs {key!r}")

    def ident(self, m: MDict, key, what: str) -> str:
        if not isinstance(key, str) or not IDENT.match(key):
            raise self.key_loc(m, key).error(
                f"{what} name {key!r} must be a name (letters, digits, '_', starting with a letter)")
        if key in RESERVED:
            raise self.key_loc(m, key).error(f"{what} name {key!r} is reserved")
        return key

    def string(self, m: MDict, key: str, what: str) -> str:
        v = m[key]
        if not isinstance(v, str) or not v:
            raise self.val_loc(m, key).error(f"{what} must be a name, got {show(v)}")
        return v

    def value(self, m, key, kinds, what: str, any_kind: bool = False, finite: bool = True,
              positive: bool = False, nonnegative: bool = False) -> float:
        """The SI value at ``m[key]``, of one of ``kinds``; finite unless told otherwise
        (an injected sensor fault), and of the sign asked for."""
        try:
            if any_kind:
                v = parse_quantity(m[key], finite).value
            else:
                v = parse_value(m[key], kinds, what, finite)
        except UnitError as e:
            msg = str(e)
            raise self.val_loc(m, key).error(msg if msg.startswith(what) else f"{what}: {msg}") from None
        if positive and not v > 0:
            raise self.val_loc(m, key).error(f"{what} must be positive, got {show(m[key])}")
        if nonnegative and v < 0:
            raise self.val_loc(m, key).error(f"{what} must not be negative, got {show(m[key])}")
        return v

    def axis_values(self, m: MDict, kind: str, what: str, require_all: bool = False,
                    positive: bool = False) -> dict[str, float]:
        out = {}
        for ax in m:
            if ax not in self.axes:
                raise self.key_loc(m, ax).error(
                    f"{what}: axis {ax!r} is not an axis of the robot ({', '.join(self.axes)})")
            k = axis_kind(kind, ax)
            out[ax] = self.value(m, ax, k, f"{ax} {what}", positive=positive)
            if k in ("force", "torque"):
                self.within_force_limit(m, ax, out[ax], f"{ax} {what}", k)
        if require_all:
            missing = [a for a in self.axes if a not in out]
            if missing:
                raise m.loc.error(f"{what} needs every axis; missing {', '.join(missing)}")
        return out

    def within_force_limit(self, m, key, value: float, what: str, kind: str) -> None:
        """A force above the supervisor's limit, a torque above the robot's wrist: refused."""
        if kind == "torque":
            if abs(value) > self.max_torque:
                raise self.val_loc(m, key).error(
                    f"{what} {value:g} N·m: {abs(value):g} N·m is above the {self.max_torque:g} N·m "
                    f"the {self.robot}'s wrist can exert")
        elif abs(value) > FORCE_LIMIT:
            raise self.val_loc(m, key).error(
                f"{what} {value:g} N: {abs(value):g} N is above the safety limit of {FORCE_LIMIT:g} N")

    def expr(self, m, key, expect_kind=None, what: str | None = None):
        """Compile the expression at ``m[key]``; ``expect_kind`` (a kind or a tuple of
        kinds) is checked when the result's kind is known."""
        loc = self.val_loc(m, key)
        try:
            e = compile_expr(m[key], self.names)
        except ExpressionError as err:
            raise loc.at(err.offset).error(str(err)) from None
        kinds = (expect_kind,) if isinstance(expect_kind, str) else expect_kind
        if kinds and e.kind not in kinds and not (e.kind is None and is_quantity_any(kinds)) \
                and not (isinstance(e.const, float) and e.const == 0 and is_quantity_any(kinds)):
            raise loc.error(f"{what or key} expects {' or '.join(kind_name(k) for k in kinds)}, "
                            f"got {kind_name(e.kind)}")
        return e

    def actions(self, node, loc: Loc) -> list:
        """A ``do:``/``entry:``/``exit:`` list: assignments and ``reset(state)`` items."""
        from .schema import Reset

        out = []
        seq = self.sequence(node, loc)
        for i, text in enumerate(seq):
            m = RESET_RE.match(text) if isinstance(text, str) else None
            if m:
                out.append(Reset(text, m.group(1), seq.locs[i]))
                continue
            try:
                out.append(compile_assignment(text, self.variables, self.names))
            except ExpressionError as e:
                raise seq.locs[i].at(e.offset).error(str(e)) from None
        return out


def is_quantity_any(kinds) -> bool:
    return any(k not in ("bool", "str", "list") for k in kinds)


def show(v) -> str:
    if isinstance(v, MDict):
        return "a mapping"
    if isinstance(v, MList):
        return "a list"
    return repr(v)
