"""Detectors: read the tick's signals and raise named events.

One class per kind, one REGISTRY line each. A class declares the task-file keys it
takes (``keys``; ``marker`` picks the kind when ``kind:`` is not written), parses its
options at load time (``parse``, with units and expressions checked and located), and at
run time is instantiated once per state that uses it: ``reset(t)`` on entry of that
state, ``update(env) -> bool`` every tick (True on the tick the event fires, once; it
re-arms when its condition goes false), ``values`` the signal values it saw when it fired.
"""

from __future__ import annotations

from typing import Any, ClassVar

_EPS = 1e-9  # float slack on hold times


class Detector:
    kind: ClassVar[str]
    marker: ClassVar[str]            # a key that identifies this kind in a task file
    keys: ClassVar[tuple[str, ...]]  # all keys it accepts

    def __init__(self, name: str, options: dict[str, Any]):
        self.name = name
        self.o = options
        self.values: dict[str, float] = {}

    @classmethod
    def parse(cls, name: str, spec, ctx) -> dict[str, Any]:  # pragma: no cover
        raise NotImplementedError

    def reset(self, t: float) -> None:
        pass

    def update(self, env: dict) -> bool:  # pragma: no cover
        raise NotImplementedError


class Threshold(Detector):
    """``{signal: fz, above: 8 N, hold: 20 ms, hysteresis: 1 N}`` (or ``below:``).

    ``signal`` is a signal name or an expression (``z0 - z``); the threshold a value with
    units or an expression over variables (``depth``). True once the condition has held
    continuously for ``hold``; with hysteresis it stays on until the signal falls back
    past threshold ∓ hysteresis."""

    kind = "threshold"
    marker = "signal"
    keys = ("signal", "above", "below", "hold", "hysteresis")

    @classmethod
    def parse(cls, name, spec, ctx):
        ctx.require(spec, "signal", f"detector {name!r}")
        sides = [k for k in ("above", "below") if k in spec]
        if len(sides) != 1:
            raise ctx.loc_of(spec).error(
                f"detector {name!r}: give exactly one of 'above' or 'below'")
        side = sides[0]
        sig = ctx.expr(spec, "signal")
        thr = ctx.expr(spec, side, expect_kind=sig.kind, what=f"detector {name!r} {side}")
        hold = ctx.value(spec, "hold", "time", f"detector {name!r} hold") if "hold" in spec else 0.0
        hyst = 0.0
        if "hysteresis" in spec:
            hyst = ctx.value(spec, "hysteresis", sig.kind or "number",
                             f"detector {name!r} hysteresis", any_kind=sig.kind is None)
            if hyst < 0:
                raise ctx.val_loc(spec, "hysteresis").error("hysteresis must not be negative")
        if hold < 0:
            raise ctx.val_loc(spec, "hold").error("hold must not be negative")
        return {"signal": sig, "threshold": thr, "above": side == "above", "hold": hold,
                "hysteresis": hyst}

    def __init__(self, name, options):
        super().__init__(name, options)
        self.sig = options["signal"].fn
        thr = options["threshold"]
        self.thr_const = thr.const
        self.thr = thr.fn
        self.above = options["above"]
        self.hold = options["hold"] - _EPS
        self.hyst = options["hysteresis"]
        self.names = tuple(sorted(options["signal"].names | thr.names))
        self.since: float | None = None
        self.fired = False

    def reset(self, t):
        self.since = None
        self.fired = False

    def update(self, env):
        s = self.sig(env)
        thr = self.thr_const if self.thr_const is not None else self.thr(env)
        if self.since is not None:  # on: hysteresis keeps it on
            on = s > thr - self.hyst if self.above else s < thr + self.hyst
        else:
            on = s > thr if self.above else s < thr
        if not on:
            self.since = None
            self.fired = False
            return False
        t = env["t"]
        if self.since is None:
            self.since = t
        if not self.fired and t - self.since >= self.hold:
            self.fired = True
            v = {n: env[n] for n in self.names}
            v.update(signal=s, threshold=thr, held=t - self.since)
            self.values = v
            return True
        return False


class Timeout(Detector):
    """``{after: 60 s}``: fires once when the state that uses it has been active that long."""

    kind = "timeout"
    marker = "after"
    keys = ("after",)

    @classmethod
    def parse(cls, name, spec, ctx):
        after = ctx.value(spec, "after", "time", f"detector {name!r} after")
        if after < 0:
            raise ctx.val_loc(spec, "after").error("after must not be negative")
        return {"after": after}

    def __init__(self, name, options):
        super().__init__(name, options)
        self.after = options["after"] - _EPS
        self.t0 = 0.0
        self.fired = False

    def reset(self, t):
        self.t0 = t
        self.fired = False

    def update(self, env):
        if self.fired:
            return False
        dt = env["t"] - self.t0
        if dt >= self.after:
            self.fired = True
            self.values = {"t_in_state": dt}
            return True
        return False


REGISTRY: dict[str, type[Detector]] = {
    Threshold.kind: Threshold,
    Timeout.kind: Timeout,
}

BUILTIN_EVENTS = ("done",)  # raised by the executor, not by a detector
