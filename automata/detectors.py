"""Detectors: read the tick's signals and raise named events.

One class per kind, one REGISTRY line each; the interface and the parts the kinds share
are in automata/detector_base.py, so a new kind is one file importing from there plus
its line in REGISTRY (docs/extending.md). A class declares the task-file keys it takes
(``keys``, or ``params`` with each key's quantity, default and description; ``marker``
picks the kind when ``kind:`` is not written), parses its options at load time
(``parse``, with units and expressions checked and located), and at run time is
instantiated once per state that uses it: ``reset(env)`` on entry of that state,
``update(env) -> bool`` every tick (True on the tick the event fires, once; it re-arms
when its condition goes false), ``on`` its level (the condition holds now; what
``all``/``any`` combine), ``values`` the signal values it saw when it fired.

Kinds (the task-file form, SI after loading):

  threshold  {signal: fz, above: 8 N, hold: 20 ms, hysteresis: 1 N, lowpass: 20 Hz}
             ``below:`` instead of ``above:``; ``signal`` and the threshold may be
             expressions (``z0 - z``, ``depth``); a torque threshold is the same on
             ``tz`` or ``norm(tx, ty)`` in N*m. Once on, hysteresis keeps it on until
             the signal is back past threshold - hysteresis (above; + for below).
             On a force, torque, speed or magnitude (``f_norm``, ``norm``, ``abs``)
             it must be smaller than a constant threshold: at or past zero the
             detector would never re-arm, or only on a reversed signal.
  edge       {edge: fz, falls_from: 8 N, to: 2 N, hold: 10 ms}: the signal was above
             ``falls_from`` (since the state was entered) and is now below ``to``: a
             force that drops after contact. ``rises_from``/``to`` the other way.
  change     {change: z, from: z0, by: -11 mm}: the signal moved from a recorded value
             (a variable, or ``entry``: its value when the state was entered) by at least
             ``by`` in that direction (``beyond:`` for either direction).
  stall      {stall: norm(vx, vy, vz), below: 1 mm/s, force: f_norm, above: 20 N,
             hold: 300 ms}: speed below v while force above f, for t (a jam).
  timeout    {after: 20 s}: the state that uses it has been active that long.
  all / any  {all: [contact, slow]}: the named detectors' conditions hold together
             (all) or one of them does (any); fires when the combination turns true.
             An edge is a moment (004 §5.5.2: the event is the force's transition),
             on for the one tick it fires: ``all: [drop, deep]`` is the drop while the
             peg is deep; the others are on while their condition holds (a timeout
             from its time on).

``lowpass:`` (a cutoff frequency) on threshold, edge, change and stall filters the
signal with a first-order low-pass before the test; the filter restarts on state entry.
"""

from __future__ import annotations

import ast

from .context import show, suggest
from .detector_base import EPS, Detector, Held, Signal, hold_time, lowpass, quantity_expr
from .source import MList

# signals whose zero is physical (no contact, at rest): a threshold on one re-arms on
# the threshold's side of zero; a length's or an angle's zero is the frame's, any band fits
ZERO_AT_REST = ("force", "torque", "speed", "angular_speed")


def _is_magnitude(tree) -> bool:
    """``f_norm``, ``norm(...)``, ``abs(...)``: a signal never below zero."""
    if isinstance(tree, ast.Name):
        return tree.id == "f_norm"
    return isinstance(tree, ast.Call) and isinstance(tree.func, ast.Name) and tree.func.id in ("norm", "abs")


def _check_rearm(ctx, spec, name, side, sig, thr, hyst) -> None:
    """A hysteresis as large as its constant threshold carries the re-arm level (``above:``
    threshold - hysteresis, ``below:`` threshold + hysteresis) to zero or past it: on a
    magnitude the detector never re-arms, on a force, torque or speed only once the signal
    reverses, which is another event than the one it detects (an ``edge`` detector's)."""
    t = thr.const
    if not isinstance(t, (int, float)) or not (t > 0 if side == "above" else t < 0) or hyst < abs(t):
        return
    magnitude = sig.tree is not None and _is_magnitude(sig.tree)
    if not (magnitude or sig.kind in ZERO_AT_REST):
        return
    after = ("never re-arms: a magnitude is never below zero" if magnitude and side == "above" else
             f"re-arms only once {sig.text.strip()} {'falls below' if side == 'above' else 'rises above'} "
             "zero, reversed")
    raise ctx.val_loc(spec, "hysteresis").error(
        f"detector {name!r} hysteresis {spec['hysteresis']} is not smaller than its threshold "
        f"{side} {spec[side]}: it {after}")


class Threshold(Held):
    kind = "threshold"
    marker = "signal"
    keys = ("signal", "above", "below", "hold", "hysteresis", "lowpass")

    @classmethod
    def parse(cls, name, spec, ctx):
        ctx.require(spec, "signal", f"detector {name!r}")
        side = ctx.one_of(spec, ("above", "below"), f"detector {name!r}")
        sig = quantity_expr(ctx, spec, "signal", name)
        thr = ctx.expr(spec, side, sig.kind, f"detector {name!r} {side}")
        hyst = 0.0
        if "hysteresis" in spec:
            hyst = ctx.value(spec, "hysteresis", sig.kind or "number",
                             f"detector {name!r} hysteresis", any_kind=sig.kind is None)
            if hyst < 0:
                raise ctx.val_loc(spec, "hysteresis").error("hysteresis must not be negative")
            _check_rearm(ctx, spec, name, side, sig, thr, hyst)
        return {"signal": sig, "threshold": thr, "above": side == "above", "hold": hold_time(ctx, spec, name),
                "hysteresis": hyst, "lowpass": lowpass(ctx, spec, name),
                "names": sig.names | thr.names}

    def __init__(self, name, options):
        super().__init__(name, options)
        self.sig = Signal(options["signal"], options["lowpass"])
        self.read = self.sig.read  # the expression itself when unfiltered: one call fewer
        thr = options["threshold"]
        self.thr_const = thr.const
        self.thr = thr.fn
        self.above = options["above"]
        self.hyst = options["hysteresis"]

    def reset(self, env):
        super().reset(env)
        self.sig.reset()

    def update(self, env):
        s = self.read(env)
        thr = self.thr_const if self.thr_const is not None else self.thr(env)
        if self.since is not None:  # on: hysteresis keeps it on
            cond = s > thr - self.hyst if self.above else s < thr + self.hyst
        else:
            cond = s > thr if self.above else s < thr
        if not cond:  # the quiet path: most ticks end here
            if self.since is not None:  # it was holding: released
                self._release()
            return False
        return self._step(env, True, {"signal": s, "threshold": thr})


class Edge(Held):
    kind = "edge"
    marker = "edge"
    keys = ("edge", "falls_from", "rises_from", "to", "hold", "lowpass")

    @classmethod
    def parse(cls, name, spec, ctx):
        side = ctx.one_of(spec, ("falls_from", "rises_from"), f"detector {name!r}")
        ctx.require(spec, "to", f"detector {name!r}")
        sig = quantity_expr(ctx, spec, "edge", name)
        frm = ctx.expr(spec, side, sig.kind, f"detector {name!r} {side}")
        to = ctx.expr(spec, "to", sig.kind, f"detector {name!r} to")
        falls = side == "falls_from"
        if frm.const is not None and to.const is not None and (frm.const < to.const if falls else frm.const > to.const):
            raise ctx.val_loc(spec, "to").error(
                f"detector {name!r}: 'to' must be {'below' if falls else 'above'} '{side}'")
        return {"signal": sig, "from": frm, "to": to, "falls": falls, "hold": hold_time(ctx, spec, name),
                "lowpass": lowpass(ctx, spec, name), "names": sig.names | frm.names | to.names}

    def __init__(self, name, options):
        super().__init__(name, options)
        self.sig = Signal(options["signal"], options["lowpass"])
        self.read = self.sig.read
        self.frm, self.to, self.falls = options["from"].fn, options["to"].fn, options["falls"]
        self.to_const = options["to"].const  # a number (``to: 3 N``): read once
        self.armed = False
        self.peak = 0.0

    def reset(self, env):
        super().reset(env)
        self.sig.reset()
        self.armed = False

    def update(self, env):
        s = self.read(env)
        if not self.armed:
            # an edge is a moment (004 §5.5.2: the force's transition is the event): its
            # level, what all/any read, is on only on the tick it fires
            self.on = False
            if s > self.frm(env) if self.falls else s < self.frm(env):
                # a new edge (thesis 5.5.2: found hole is the force's fall from contact to zero):
                # its hold starts afresh, or a fall on the very next tick finds it still fired
                self.armed, self.peak = True, s
                self._release()
            return False
        if self.falls and s > self.peak or not self.falls and s < self.peak:
            self.peak = s
        to = self.to_const
        if to is None:
            to = self.to(env)
        cond = s < to if self.falls else s > to
        if not cond:  # the quiet path: most ticks end here
            if self.since is not None:  # it was holding: released
                self._release()
            return False
        fired = self._step(env, True, {"signal": s, "peak": self.peak})
        if fired:
            self.armed = False  # re-arms on the next crossing of falls_from/rises_from
        return fired


class Change(Held):
    kind = "change"
    marker = "change"
    keys = ("change", "from", "by", "beyond", "hold", "lowpass")

    @classmethod
    def parse(cls, name, spec, ctx):
        ctx.require(spec, "from", f"detector {name!r}")
        side = ctx.one_of(spec, ("by", "beyond"), f"detector {name!r}",
                          "'by' (signed) or 'beyond' (either way)")
        sig = quantity_expr(ctx, spec, "change", name)
        ref = None
        if spec["from"] != "entry":
            ref = ctx.expr(spec, "from", sig.kind, f"detector {name!r} from")
        amount = ctx.expr(spec, side, sig.kind, f"detector {name!r} {side}")
        names = sig.names | amount.names | (ref.names if ref else frozenset())
        return {"signal": sig, "from": ref, "amount": amount, "signed": side == "by",
                "hold": hold_time(ctx, spec, name), "lowpass": lowpass(ctx, spec, name), "names": names}

    def __init__(self, name, options):
        super().__init__(name, options)
        self.sig = Signal(options["signal"], options["lowpass"])
        self.read = self.sig.read
        self.ref = options["from"].fn if options["from"] is not None else None
        self.amount = options["amount"].fn
        self.amount_const = options["amount"].const  # a number (``by: -3 mm``): read once
        self.signed = options["signed"]
        self.entry = 0.0

    def reset(self, env):
        super().reset(env)
        self.sig.reset()
        self.entry = self.sig.fn(env)

    def update(self, env):
        s = self.read(env)
        ref = self.entry if self.ref is None else self.ref(env)
        a = self.amount_const
        if a is None:
            a = self.amount(env)
        d = s - ref
        if self.signed:
            cond = d >= a if a >= 0 else d <= a
        else:
            cond = abs(d) >= abs(a)
        if not cond:  # the quiet path: most ticks end here
            if self.since is not None:  # it was holding: released
                self._release()
            return False
        return self._step(env, True, {"signal": s, "from": ref, "change": d})


class Stall(Held):
    kind = "stall"
    marker = "stall"
    keys = ("stall", "below", "force", "above", "hold", "lowpass")

    @classmethod
    def parse(cls, name, spec, ctx):
        for k in ("below", "force", "above"):
            ctx.require(spec, k, f"stall detector {name!r}")
        speed = quantity_expr(ctx, spec, "stall", name)
        if speed.kind not in (None, "speed", "angular_speed"):
            raise ctx.val_loc(spec, "stall").error(
                f"detector {name!r}: stall needs a speed (such as norm(vx, vy, vz)), got {speed.kind}")
        below = ctx.expr(spec, "below", speed.kind, f"detector {name!r} below")
        force = quantity_expr(ctx, spec, "force", name)
        above = ctx.expr(spec, "above", force.kind, f"detector {name!r} above")
        return {"speed": speed, "below": below, "force": force, "above": above,
                "hold": hold_time(ctx, spec, name), "lowpass": lowpass(ctx, spec, name),
                "names": speed.names | below.names | force.names | above.names}

    def __init__(self, name, options):
        super().__init__(name, options)
        self.speed = Signal(options["speed"], options["lowpass"])
        self.force = Signal(options["force"], options["lowpass"])
        self.below, self.above = options["below"].fn, options["above"].fn

    def reset(self, env):
        super().reset(env)
        self.speed.reset()
        self.force.reset()

    def update(self, env):
        v, f = self.speed.read(env), self.force.read(env)
        if not (v < self.below(env) and f > self.above(env)):  # the quiet path: most ticks end here
            if self.since is not None:  # it was holding: released
                self._release()
            return False
        return self._step(env, True, {"speed": v, "force": f})


class Timeout(Detector):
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
        self.after = options["after"] - EPS
        self.t0 = 0.0
        self.fired = False

    def reset(self, env):
        self.t0 = env["t"]
        self.fired = self.on = False

    def update(self, env):
        if self.fired:
            return False
        dt = env["t"] - self.t0
        if dt >= self.after:
            self.fired = self.on = True
            self.values = {"t_in_state": dt}
            return True
        return False


class _Combination(Detector):
    combination = True

    @classmethod
    def parse(cls, name, spec, ctx):
        seq, where = spec[cls.marker], ctx.val_loc(spec, cls.marker)
        if not isinstance(seq, MList):  # a name, a number, a mapping: not the list it combines
            raise where.error(f"detector {name!r}: '{cls.marker}' must be a list of two or more "
                              f"detectors ([a, b]), got {show(seq)}")
        if len(seq) < 2:
            raise where.error(f"detector {name!r}: '{cls.marker}' needs two or more detectors")
        parts = []
        for i, sub in enumerate(seq):
            if sub == name:
                raise seq.locs[i].error(f"detector {name!r} cannot combine itself")
            if not isinstance(sub, str) or sub not in ctx.detectors:
                known = list(ctx.detectors)
                raise seq.locs[i].error(f"detector {name!r}: unknown detector {sub!r} in "
                                        f"'{cls.marker}'{suggest(sub, known)}")
            if sub in seq[:i]:  # a detector combined with itself says nothing more: a slip
                raise seq.locs[i].error(f"detector {name!r} names {sub!r} twice in '{cls.marker}'")
            spec_ = ctx.detectors[sub]
            if REGISTRY[spec_.kind].combination:
                raise seq.locs[i].error(f"detector {name!r}: combinations cannot nest ({sub!r} is one)")
            parts.append(spec_)
        return {"parts": parts}

    def __init__(self, name, options):
        super().__init__(name, options)
        self.parts = [REGISTRY[s.kind](s.name, s.options) for s in options["parts"]]
        self.fired = False
        self._need = self._needs(len(self.parts))  # parts on for the combination to be on

    def reset(self, env):
        self.on = self.fired = False
        for p in self.parts:
            p.reset(env)

    def update(self, env):
        n = 0  # parts on, each after its own update (they are separate instances)
        for p in self.parts:
            p.update(env)
            if p.on:
                n += 1
        self.on = n >= self._need
        if not self.on:
            self.fired = False
            return False
        if self.fired:
            return False
        self.fired = True
        self.values = {f"{p.name}.{k}": v for p in self.parts for k, v in p.values.items()}
        return True


class All(_Combination):
    kind = "all"
    marker = "all"
    keys = ("all",)
    _needs = staticmethod(lambda n: n)  # every part


class Any_(_Combination):
    kind = "any"
    marker = "any"
    keys = ("any",)
    _needs = staticmethod(lambda n: 1)  # one part


REGISTRY: dict[str, type[Detector]] = {cls.kind: cls for cls in (
    Threshold, Edge, Change, Stall, Timeout, All, Any_)}

BUILTIN_EVENTS = ("done",)  # raised by the executor, not by a detector
