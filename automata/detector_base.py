"""What a detector kind is made of: the ``Detector`` interface, the hold-time core
(``Held``), the optionally filtered signal (``Signal``) and the helpers the built-in kinds
share to parse their keys (automata/detectors.py).

A kind either parses its keys itself (``parse``, as the built-in kinds do) or declares
them: ``params`` maps each key beside the marker to a ``Param`` (quantity, default,
description), and the inherited ``parse`` reads the marker as a signal expression and
each declared key as a value of its quantity, or an expression over the variables and
signals, checked against its declaration where it is written. The loader, the schema
and the generated reference all read the same declaration (docs/extending.md).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

from chamfer.params import Param

from .expressions import is_quantity, kind_name

EPS = 1e-9  # float slack on hold times


class Detector:
    """Base of the detector kinds: reads the tick's signals, raises the event it is named
    after.

    Instantiated once per state that listens to it: ``reset(env)`` when that state is
    entered, ``update(env) -> bool`` every tick while it is active (True on the one tick
    the event fires; it re-arms when its condition goes false). ``env`` maps the signal
    and variable names to their values (SI) and ``t`` to the time (s). ``on`` is its
    level (what ``all``/``any`` combine), ``values`` the signal values it saw when it
    fired (they go into the event log).

    Class attributes: ``kind`` (its name, for ``kind:``), ``marker`` (the key that tells
    the kind when ``kind:`` is not written), ``keys`` (every key it accepts; derived from
    ``params`` for a declared kind), ``params`` (a declared kind's keys beside the
    marker), ``combination`` (it names other detectors).

    Example, a declared kind (docs/examples/extending/settle.py)::

        class Settle(Held):
            kind = marker = "settle"
            params = {"at": Param("force", None, "the force it settles at"),
                      "within": Param("force", 1.0, "half-width of the band", positive=True),
                      "hold": Param("time", 0.1, "how long it stays in the band", nonnegative=True)}

            def update(self, env):
                s = self.signal(env)
                return self._step(env, abs(s - self.arg("at", env)) <= self.arg("within", env),
                                  {"signal": s})
    """

    kind: ClassVar[str]
    marker: ClassVar[str]            # a key that identifies this kind in a task file
    keys: ClassVar[tuple[str, ...]]  # all keys it accepts
    params: ClassVar[dict[str, Param]] = {}  # a declared kind's keys beside the marker
    combination: ClassVar[bool] = False  # names other detectors (parsed after them)

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.__dict__.get("params") and "keys" not in cls.__dict__:
            cls.keys = (cls.marker, *cls.params)

    def __init__(self, name: str, options: dict[str, Any]):
        self.name = name
        self.o = options
        self.values: dict[str, float] = {}
        self.on = False
        if "signal" in options and self.params:  # a declared kind: its marker's signal
            self.signal = Signal(options["signal"], options.get("lowpass"))

    @classmethod
    def parse(cls, name: str, spec, ctx) -> dict[str, Any]:
        """A declared kind's options: ``signal``, the marker's expression; each declared
        key's value (a number in SI, or an expression evaluated every tick) or its
        default; ``names``, the signals and variables they read."""
        if not cls.params:  # pragma: no cover - every built-in kind parses its own keys
            raise NotImplementedError(f"detector kind {cls.kind!r} declares no params and has no parse")
        from .states import _param  # a skill parameter's reading: value, unit, sign, expression

        signal = quantity_expr(ctx, spec, cls.marker, name)
        options: dict[str, Any] = {"signal": signal}
        names = set(signal.names)
        for key, p in cls.params.items():
            if key in spec:
                options[key] = _param(ctx, spec, key, p, p.quantity, f"detector {name!r} {key}")
                names |= getattr(options[key], "names", frozenset())
            elif p.default is None:
                raise spec.loc.error(f"detector {name!r} needs {key!r} ({p.doc})")
            else:
                options[key] = p.default
        options["names"] = frozenset(names)
        return options

    def arg(self, key: str, env: dict) -> float:
        """A declared key's value now: its number, or its expression evaluated on ``env``."""
        v = self.o[key]
        return v.fn(env) if hasattr(v, "fn") else v

    def reset(self, env: dict) -> None:
        self.on = False
        if hasattr(self, "signal"):
            self.signal.reset()

    def update(self, env: dict) -> bool:  # pragma: no cover
        raise NotImplementedError


def hold_time(ctx, spec, name) -> float:
    hold = ctx.value(spec, "hold", "time", f"detector {name!r} hold") if "hold" in spec else 0.0
    if hold < 0:
        raise ctx.val_loc(spec, "hold").error("hold must not be negative")
    return hold


def lowpass(ctx, spec, name) -> float | None:
    if "lowpass" not in spec:
        return None
    fc = ctx.value(spec, "lowpass", "frequency", f"detector {name!r} lowpass")
    if fc <= 0:
        raise ctx.val_loc(spec, "lowpass").error("lowpass must be a positive frequency")
    return fc


class Signal:
    """A signal expression, optionally low-pass filtered (first order, cutoff ``fc``)."""

    def __init__(self, expr, fc: float | None):
        self.fn = expr.fn
        self.fc = fc
        self.y: float | None = None
        self.t: float | None = None
        # what a detector calls each tick: the expression itself when unfiltered
        self.read = self.fn if fc is None else self

    def reset(self):
        self.y = self.t = None

    def __call__(self, env) -> float:
        x = self.fn(env)
        if self.fc is None:
            return x
        t = env["t"]
        if self.y is None:
            self.y = x
        else:
            self.y += (1.0 - math.exp(-2 * math.pi * self.fc * (t - self.t))) * (x - self.y)
        self.t = t
        return self.y


class Held(Detector):
    """Common core: a level condition that must hold for ``hold`` (s) before firing.
    ``_step(env, condition, values)`` each tick: True on the tick it has held long
    enough, once, with ``values`` (and ``held``) recorded for the event log."""

    def __init__(self, name, options):
        super().__init__(name, options)
        self.hold = options.get("hold", 0.0) - EPS
        self.names = tuple(sorted(options["names"]))
        self.since: float | None = None  # None: neither on nor fired (the kinds' quiet paths rely on it)
        self.fired = False

    def reset(self, env):
        super().reset(env)
        self.since = None
        self.fired = False

    def _record(self, env, extra) -> None:
        v = {n: env[n] for n in self.names if isinstance(env.get(n), (int, float))}
        v.update(extra)
        self.values = v

    def _release(self) -> None:
        """Its hold starts afresh: the next tick its condition holds is the first."""
        self.since = None
        self.fired = self.on = False

    def _step(self, env, cond: bool, extra) -> bool:
        if not cond:
            self._release()
            return False
        t = env["t"]
        if self.since is None:
            self.since = t
        if t - self.since < self.hold:
            return False
        self.on = True
        if self.fired:
            return False
        self.fired = True
        self._record(env, dict(extra, held=t - self.since))
        return True


def quantity_expr(ctx, spec, key, name):
    e = ctx.expr(spec, key)
    if not is_quantity(e.kind):
        raise ctx.val_loc(spec, key).error(f"detector {name!r} {key} must be a quantity, got {kind_name(e.kind)}")
    return e


