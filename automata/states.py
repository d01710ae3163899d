"""The ``states:`` section: states (nested), their behaviours, transitions and actions.

States are parsed recursively (``states:`` and ``initial:`` inside a state make it a
composite state); names are resolved by ``resolve`` in a second pass, once every state
and detector is known. A behaviour may start from a named template of ``behaviours:``
(``use: name``): the template's keys come first, the state's own keys override them, and
``params``/``force``/``stiffness``/``damping`` merge key by key.
"""

from __future__ import annotations

from .. import laws
from ..skills import MODIFIERS
from ..skills import REGISTRY as SKILLS
from . import detectors as det
from .context import IDENT, Ctx, show, suggest
from .schema import SEPARATOR, BehaviourSpec, Loc, Reset, StateSpec, Task, TransitionSpec
from .source import MDict, MList
from .units import NonFiniteValue, UnitError, WrongUnit, axis_kind, parse_quantity, parse_value

STATE_KEYS = ("behaviour", "transitions", "final", "states", "initial", "entry", "exit", "controller")
BEHAVIOUR_KEYS = ("use", "skill", "params", "force", "stiffness", "damping", "max_spring_force", *MODIFIERS)
MERGED = ("params", "force", "stiffness", "damping", "max_spring_force", *MODIFIERS)
# the per-axis sections written as values or expressions (``_gains``), and the kind each
# expects on a translation (a rotation's: automata/units.py ``axis_kind``)
GAINS = {"stiffness": "stiffness", "damping": "damping", "max_spring_force": "force"}
TRANSITION_KEYS = ("on", "if", "do", "to", "resume", "history", "priority")
HISTORY = ("shallow", "deep")
DIRECTIONS = ("+x", "-x", "+y", "-y")


def expand_template(ctx: Ctx, m: MDict, templates: MDict | None, used: set, state: str) -> MDict:
    """``{use: name, ...}`` -> the template's mapping overridden by the state's keys."""
    if "use" not in m:
        return m
    name = m["use"]
    if not isinstance(name, str) or templates is None or name not in templates:
        known = list(templates or ())
        raise ctx.val_loc(m, "use").error(
            f"unknown behaviour template {name!r} in state {state!r} "
            f"(templates: {', '.join(known) or 'none'}){suggest(name, known)}")
    used.add(name)
    base = templates[name]  # a mapping without 'use': the loader's _templates checked each
    out = MDict(m.loc)
    for k in base:
        out.put(k, base[k], base.kloc[k], base.vloc[k])
    for k in m:
        if k == "use":
            continue
        if k in MERGED and isinstance(m[k], MDict) and isinstance(out.get(k), MDict):
            merged = MDict(m[k].loc)
            for src in (out[k], m[k]):
                for kk in src:
                    merged.put(kk, src[kk], src.kloc[kk], src.vloc[kk])
            out.put(k, merged, m.kloc[k], m.vloc[k])
        else:
            out.put(k, m[k], m.kloc[k], m.vloc[k])
    return out


def parse_behaviour(ctx: Ctx, m: MDict, state: str) -> BehaviourSpec:
    what = f"behaviour of state {state!r}" if state else "behaviour template"
    ctx.check_keys(m, BEHAVIOUR_KEYS, what)
    b = BehaviourSpec(loc=m.loc)
    if "skill" in m:
        b.skill = ctx.string(m, "skill", "skill")
        if b.skill not in SKILLS:
            raise ctx.val_loc(m, "skill").error(
                f"unknown skill {b.skill!r} (known: {', '.join(sorted(SKILLS))}){suggest(b.skill, SKILLS)}")
    elif "params" in m:
        raise ctx.key_loc(m, "params").error(f"{what}: params without a skill")
    if b.skill:
        pm = ctx.mapping(m.get("params"), f"params of skill {b.skill!r}", ctx.val_loc(m, "params"))
        b.params = _params(ctx, pm, SKILLS[b.skill].params, f"skill {b.skill!r}", b.skill, m.loc)
        b.locs.update({f"params.{k}": ctx.val_loc(pm, k) for k in pm})
    for mod, cls in MODIFIERS.items():  # wiggle: {...}, on top of the skill's attractor
        if mod in m:
            mm = ctx.mapping(m[mod], f"{mod} of {what}", ctx.val_loc(m, mod))
            b.modifiers[mod] = _params(ctx, mm, cls.params, mod, mod, mm.loc)
    for sect in ("force", *GAINS):
        if sect in m:
            sm = ctx.mapping(m[sect], f"{sect} of state {state!r}", ctx.val_loc(m, sect))
            values = _forces(ctx, sm) if sect == "force" else _gains(ctx, sm, sect)
            setattr(b, sect, values)
            b.locs.update({f"{sect}.{a}": ctx.val_loc(sm, a) for a in getattr(b, sect)})
    return b


def _forces(ctx: Ctx, sm: MDict) -> dict:
    """A behaviour's force setpoints per axis: a value with units (N; N*m on a rotation),
    or an expression over the variables, robot values among them (``z: -press`` with
    ``press`` set from ``max_force``), its unit checked here and its value taken when the
    state is entered. A constant is held to the supervisor's force limit here."""
    out = _axis_values(ctx, sm, "force", "force", positive=False)
    for ax, v in out.items():
        if isinstance(v, float):
            ctx.within_force_limit(sm, ax, v, f"{ax} force", axis_kind("force", ax))
    return out


def _gains(ctx: Ctx, sm: MDict, sect: str) -> dict:
    """A behaviour's stiffness, damping or spring cap (``max_spring_force``) per axis: a
    positive value with units, or an expression over the variables, robot values among
    them (``x: min(4000 N/m, 0.8 * push_x / 14 mm)``, ``x: 0.8 * push_x``), its unit
    checked here and its value when the state is entered."""
    return _axis_values(ctx, sm, sect, GAINS[sect], positive=True)


def _axis_values(ctx: Ctx, sm: MDict, sect: str, quantity: str, positive: bool) -> dict:
    """Per axis of ``sm``: an SI float for a plain value or a constant expression, else
    the compiled expression, evaluated on entry; each of ``quantity``'s kind on its axis."""
    out = {}
    for ax in sm:
        if ax not in ctx.axes:
            raise ctx.key_loc(sm, ax).error(
                f"{sect}: axis {ax!r} is not an axis of the robot ({', '.join(ctx.axes)})")
        kind, what = axis_kind(quantity, ax), f"{ax} {sect}"
        try:  # a plain value: the unit message names units ("expects N/m, got mm")
            parse_quantity(sm[ax])
        except NonFiniteValue as err:
            raise ctx.val_loc(sm, ax).error(f"{what}: {err}") from None
        except UnitError:  # not a value: an expression
            e = ctx.expr(sm, ax, kind, what)
            if not isinstance(e.const, float):
                out[ax] = e
                continue
            if positive and not e.const > 0:  # finite: the evaluator refuses one that is not
                raise ctx.val_loc(sm, ax).error(f"{what} must be positive, got {show(sm[ax])}")
            out[ax] = e.const
        else:
            out[ax] = ctx.value(sm, ax, kind, what, positive=positive)
    return out


def _params(ctx: Ctx, pm: MDict, specs: dict, owner: str, short: str, loc: Loc) -> dict:
    """The values of a parameter table (a skill's, a modifier's), each checked against its
    declaration; every required one present."""
    out = {}
    for k in pm:
        if k not in specs:
            raise ctx.key_loc(pm, k).error(
                f"{owner} has no parameter {k!r} (parameters: {', '.join(specs) or 'none'}){suggest(k, specs)}")
        spec = specs[k]
        if spec.choices:
            if pm[k] not in spec.choices:
                raise ctx.val_loc(pm, k).error(
                    f"{short} {k}: {show(pm[k])} is not one of {', '.join(spec.choices)}{suggest(str(pm[k]), spec.choices)}")
            out[k] = pm[k]
            continue
        quantity = spec.quantity
        if quantity.startswith("axis_"):  # on the skill's axis, written or its default:
            # an angle (a torque) about a rotational one, a length (a force) along the others
            axis = pm["axis"] if "axis" in pm else specs["axis"].default
            quantity = (axis_kind(quantity[len("axis_"):], str(axis)),)
        out[k] = _param(ctx, pm, k, spec, quantity, f"{short} {k}")
    missing = [k for k, p in specs.items() if p.default is None and k not in pm]
    if missing:
        raise (pm.loc if pm else loc).error(f"{owner} needs parameter {missing[0]!r}")
    return out


def _param(ctx: Ctx, pm: MDict, k: str, spec, quantity: str | tuple, what: str):
    """A skill parameter: an axis name, a value with units, or an expression over the
    variables and signals (evaluated when the state is entered: ``x: (xmin + xmax) / 2``).
    A value known at load time is checked against the skill's declaration (``Param``:
    finite, sign) and a force against the safety limit."""
    v = pm[k]
    if quantity == "axis":
        if v not in ctx.axes:
            raise ctx.val_loc(pm, k).error(
                f"{what}: {v!r} is not an axis of the robot ({', '.join(ctx.axes)})")
        return v
    if quantity == "direction":
        if v not in DIRECTIONS:
            raise ctx.val_loc(pm, k).error(f"{what}: {v!r} is not a direction ({', '.join(DIRECTIONS)})")
        return v
    # a tuple: the one kind its axis gives; a plain force (a detector's): force or torque
    kinds = quantity if isinstance(quantity, tuple) else ("force", "torque") if quantity == "force" else (quantity,)
    try:  # a plain value: the unit message names units ("expects m/s, got mm")
        value, kind = parse_value(v, kinds, what), parse_quantity(v).kind
    except WrongUnit as err:
        raise ctx.val_loc(pm, k).error(str(err)) from None
    except NonFiniteValue as err:
        raise ctx.val_loc(pm, k).error(f"{what}: {err}") from None
    except UnitError:  # not a value: an expression
        e = ctx.expr(pm, k, kinds, what)
        if not isinstance(e.const, float):
            return e
        value, kind = e.const, e.kind
    why = spec.problem(value)
    if why:
        raise ctx.val_loc(pm, k).error(f"{what} {why}, got {show(v)}")
    if kind in ("force", "torque"):
        ctx.within_force_limit(pm, k, value, what, kind)
    return value


def _transition(ctx: Ctx, node, loc: Loc, state: str) -> TransitionSpec:
    m = ctx.mapping(node, f"transition of state {state!r}", loc)
    ctx.check_keys(m, TRANSITION_KEYS, f"transition of state {state!r}")
    ctx.require(m, "on", f"transition of state {state!r}")
    ctx.require(m, "to", f"transition of state {state!r}")
    tr = TransitionSpec(on=m["on"], to=m["to"], loc=m.loc,
                        on_loc=ctx.val_loc(m, "on"), to_loc=ctx.val_loc(m, "to"))
    if not isinstance(tr.on, str):
        raise tr.on_loc.error(f"'on' must name an event, got {show(tr.on)}")
    if not isinstance(tr.to, str):
        raise tr.to_loc.error(f"'to' must name a state, got {show(tr.to)}")
    if "if" in m:
        tr.guard = ctx.expr(m, "if", "bool", "guard 'if'")
    if "do" in m:
        tr.actions = ctx.actions(m["do"], ctx.val_loc(m, "do"))
    if "resume" in m:
        if not isinstance(m["resume"], bool):
            raise ctx.val_loc(m, "resume").error(f"resume must be true or false, got {show(m['resume'])}")
        tr.resume = m["resume"]
    if "history" in m:
        if m["history"] not in HISTORY:
            raise ctx.val_loc(m, "history").error(
                f"history must be shallow or deep, got {show(m['history'])}")
        if tr.resume:
            raise ctx.key_loc(m, "history").error("give 'resume: true' or 'history:', not both")
        tr.history = m["history"]
    elif tr.resume:
        tr.history = "deep"
    if "priority" in m:
        p = m["priority"]
        if isinstance(p, bool) or not isinstance(p, int):
            raise ctx.val_loc(m, "priority").error(f"priority must be an integer, got {show(p)}")
        tr.priority = p
    return tr


def _initial(ctx: Ctx, sm: MDict, st: StateSpec) -> None:
    """``initial: child`` or ``initial: [{if: guard, to: child}, ..., {to: child}]``
    (the condition connector of 004 Fig. 5.5: ``(P)? boundary location``)."""
    node = sm["initial"]
    if isinstance(node, str):
        st.initial = node
        st.initial_choices = [(None, node, ctx.val_loc(sm, "initial"))]
        return
    if not isinstance(node, MList) or not node:
        raise ctx.val_loc(sm, "initial").error(
            f"initial of {st.name!r} must name a substate or list choices [{{if: ..., to: ...}}, {{to: ...}}]")
    for i, item in enumerate(node):
        cm = ctx.mapping(item, "initial choice", node.locs[i])
        ctx.check_keys(cm, ("if", "to"), "initial choice")
        ctx.require(cm, "to", "initial choice")
        to = ctx.string(cm, "to", "initial choice 'to'")
        guard = ctx.expr(cm, "if", "bool", "guard 'if'") if "if" in cm else None
        if guard is None and i != len(node) - 1:
            raise cm.loc.error("only the last initial choice may be without 'if'")
        st.initial_choices.append((guard, to, ctx.val_loc(cm, "to")))
    if st.initial_choices[-1][0] is not None:
        raise node.locs[-1].error(f"the last initial choice of {st.name!r} needs no 'if': it is the default")
    st.initial = st.initial_choices[-1][1]


def parse_states(ctx: Ctx, node, loc: Loc, prefix: str, seen: dict[str, Loc],
                 templates: MDict | None, used: set, depth: int = 0) -> dict[str, StateSpec]:
    m = ctx.mapping(node, "states", loc)
    if not m:
        raise loc.error("states must not be empty")
    if depth > 16:
        raise loc.error("states nested deeper than 16 levels")
    out = {}
    for name in m:
        if isinstance(name, str) and SEPARATOR in name:
            raise ctx.key_loc(m, name).error(f"state name {name!r} must not contain {SEPARATOR!r}")
        ctx.ident(m, name, "state")
        if name in seen:
            raise ctx.key_loc(m, name).error(
                f"state {name!r} is defined twice (first at line {seen[name].line}); names are unique across levels")
        seen[name] = ctx.key_loc(m, name)
        path = prefix + name
        sm = ctx.mapping(m[name], f"state {name!r}", ctx.val_loc(m, name))
        ctx.check_keys(sm, STATE_KEYS, f"state {name!r}")
        st = StateSpec(name, path, loc=ctx.key_loc(m, name))
        if "final" in sm:
            if not isinstance(sm["final"], bool):
                raise ctx.val_loc(sm, "final").error(f"final must be true or false, got {show(sm['final'])}")
            st.final = sm["final"]
        if "controller" in sm:  # the law while this state (or a substate) is active
            law = ctx.string(sm, "controller", f"controller of state {name!r}")
            try:
                st.controller = laws.canonical(law)  # a name or an alias, as --controller
            except KeyError:
                raise ctx.val_loc(sm, "controller").error(
                    f"state {name!r}: unknown controller {law!r} (known: {laws.known()})"
                    f"{suggest(law, [*laws.LAWS, *laws.ALIASES])}") from None
        if "behaviour" in sm:
            bnode = sm["behaviour"]
            bloc = ctx.val_loc(sm, "behaviour")
            if isinstance(bnode, str):  # ``behaviour: template_name``
                shorthand = MDict(bloc)
                shorthand.put("use", bnode, bloc, bloc)
                bnode = shorthand
            bm = ctx.mapping(bnode, f"behaviour of state {name!r}", bloc)
            st.behaviour = parse_behaviour(ctx, expand_template(ctx, bm, templates, used, name), name)
        for key in ("entry", "exit"):
            if key in sm:
                setattr(st, key, ctx.actions(sm[key], ctx.val_loc(sm, key)))
        if "transitions" in sm:
            trs = sm["transitions"]
            if not isinstance(trs, MList):
                raise ctx.val_loc(sm, "transitions").error(f"transitions of state {name!r} must be a list")
            st.transitions = [_transition(ctx, t, trs.locs[i], name) for i, t in enumerate(trs)]
        if "states" in sm:
            st.states = parse_states(ctx, sm["states"], ctx.val_loc(sm, "states"), path + SEPARATOR,
                                     seen, templates, used, depth + 1)
            if "initial" not in sm:
                raise ctx.key_loc(sm, "states").error(f"state {name!r} has substates but no 'initial'")
            _initial(ctx, sm, st)
            for _, child, cloc in st.initial_choices:
                if child not in st.states:
                    raise cloc.error(
                        f"initial {child!r} is not a substate of {name!r} ({', '.join(st.states)}){suggest(child, st.states)}")
        elif "initial" in sm:
            raise ctx.key_loc(sm, "initial").error(f"state {name!r}: 'initial' without 'states'")
        if st.final and (st.transitions or st.states):
            raise st.loc.error(f"final state {name!r} cannot have transitions or substates")
        out[name] = st
    return out


def _has_skill(st: StateSpec) -> bool:
    return bool(st.behaviour and st.behaviour.skill)


def resolve(task: Task) -> None:
    """Second pass: events, destinations and reset targets of every transition; reset
    targets of entry/exit actions."""
    states = task.all_states()
    events = set(task.detectors) | set(det.BUILTIN_EVENTS)
    for st in states.values():
        for tr in st.transitions:
            if tr.on not in events:
                raise tr.on_loc.error(
                    f"unknown event {tr.on!r} in 'on' (detectors: {', '.join(sorted(task.detectors))}; built-in: done){suggest(tr.on, events)}")
            if tr.to not in states:
                raise tr.to_loc.error(
                    f"unknown state {tr.to!r} in 'to' (states: {', '.join(states)}){suggest(tr.to, states)}")
            if tr.on == "done" and not _has_skill(st):
                raise tr.on_loc.error(f"state {st.name!r} has no skill to be 'done'")
            if tr.history and not states[tr.to].states and not _has_skill(states[tr.to]):
                raise tr.to_loc.error(
                    f"state {tr.to!r} has neither substates nor a skill: nothing to resume")
        for action in (a for tr in st.transitions for a in tr.actions) :
            _check_reset(action, states)
        for action in st.entry + st.exit:
            _check_reset(action, states)


def _check_reset(action, states) -> None:
    if isinstance(action, Reset) and action.state not in states:
        raise action.loc.error(
            f"reset of unknown state {action.state!r} (states: {', '.join(states)}){suggest(action.state, states)}")


__all__ = ["parse_states", "parse_behaviour", "resolve", "IDENT"]
