"""Load a task file into a typed ``Task``, with every error located at file:line:col.

The YAML is read by a SafeLoader subclass that keeps the start mark of every key and
value (``MDict.kloc``/``vloc``, ``MList.locs``), so each check below can point at the
exact line. It also reads YAML 1.1's ``on``/``off``/``yes``/``no`` as strings (``on:``
is a transition key here), and rejects duplicate keys.

Sections are parsed by one function each; states are parsed recursively (``states:``
and ``initial:`` inside a state make it a composite state), and names are resolved in a
second pass once every state is known.
"""

from __future__ import annotations

import difflib
import re
from pathlib import Path
from typing import Any

import yaml

from ..skills import REGISTRY as SKILLS
from . import detectors as det
from .errors import ExpressionError, TaskError
from .expressions import FUNCTIONS, compile_assignment, compile_expr
from .schema import (SEPARATOR, BehaviourSpec, ControllerSpec, DetectorSpec, Expect, Loc,
                     ScenarioSpec, SceneSpec, StateSpec, Task, TaskFrameSpec, TransitionSpec)
from .signals import ROBOT_AXES, signal_kinds
from .units import UnitError, axis_kind, parse_quantity, parse_value

TOP_KEYS = ("name", "robot", "controller", "scene", "task_frame", "start", "variables",
            "detectors", "initial", "states", "scenarios", "max_time")
DEFAULT_MAX_TIME = 120.0
CONTROLLER_TYPES = ("nac", "implicit", "stiffness", "impedance", "hybrid", "pd")
STATE_KEYS = ("behaviour", "transitions", "final", "states", "initial")
BEHAVIOUR_KEYS = ("skill", "params", "force", "stiffness", "damping")
TRANSITION_KEYS = ("on", "if", "do", "to", "resume")
SCENARIO_KEYS = ("name", "seed", "seeds", "params", "expect")
EXPECT_KEYS = ("outcome", "time_below", "peak_force_below", "visited", "events")
OUTCOMES = ("accept", "fault")
REQUIRED_FINALS = ("accept", "fault")
_IDENT = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
RESERVED = set(FUNCTIONS) | {"done", "and", "or", "not", "trigger", "state"}


# ----------------------------------------------------------------------------- YAML
class MDict(dict):
    """A mapping that remembers where its keys and values were written."""

    loc: Loc

    def __init__(self, loc: Loc):
        super().__init__()
        self.loc = loc
        self.kloc: dict[Any, Loc] = {}
        self.vloc: dict[Any, Loc] = {}


class MList(list):
    loc: Loc

    def __init__(self, loc: Loc):
        super().__init__()
        self.loc = loc
        self.locs: list[Loc] = []


def _make_loader(file: str):
    class _Loader(yaml.SafeLoader):
        pass

    _Loader.yaml_implicit_resolvers = {
        k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
        for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
    _Loader.add_implicit_resolver(
        "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
        list("tTfF"))

    def loc(mark) -> Loc:
        return Loc(file, mark.line + 1, mark.column + 1)

    def construct_map(loader, node):
        loader.flatten_mapping(node)
        d = MDict(loc(node.start_mark))
        yield d
        for knode, vnode in node.value:
            k = loader.construct_object(knode, deep=True)
            try:
                hash(k)
            except TypeError:
                raise loc(knode.start_mark).error("a mapping key must be a plain name") from None
            if k in d:
                raise loc(knode.start_mark).error(
                    f"duplicate key {k!r} (first at line {d.kloc[k].line})")
            d[k] = loader.construct_object(vnode, deep=True)
            d.kloc[k] = loc(knode.start_mark)
            d.vloc[k] = loc(vnode.start_mark)

    def construct_seq(loader, node):
        lst = MList(loc(node.start_mark))
        yield lst
        for item in node.value:
            lst.append(loader.construct_object(item, deep=True))
            lst.locs.append(loc(item.start_mark))

    _Loader.add_constructor("tag:yaml.org,2002:map", construct_map)
    _Loader.add_constructor("tag:yaml.org,2002:seq", construct_seq)
    return _Loader


def parse_yaml(text: str, file: str):
    """YAML text -> MDict/MList tree; syntax errors become TaskError with their line."""
    try:
        return yaml.load(text, Loader=_make_loader(file))  # noqa: S506 (SafeLoader subclass)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        msg = " ".join(filter(None, [e.context, e.problem]))
        raise TaskError(file, line, col, f"YAML syntax error: {msg}") from None
    except yaml.YAMLError as e:
        raise TaskError(file, 1, 1, f"YAML error: {e}") from None


def _apply_overrides(root: MDict, overrides: dict[str, str], file: str) -> None:
    """``{"scene.seed": "3", "variables.depth": "8 mm"}``: replace values before checking."""
    for key, text in overrides.items():
        where = f"<override {key}>"
        node = root
        parts = key.split(".")
        for p in parts[:-1]:
            if isinstance(node, MList) and p.isdigit() and int(p) < len(node):
                node = node[int(p)]
            elif isinstance(node, MDict) and p in node:
                node = node[p]
            else:
                raise TaskError(where, 1, 1, f"override {key!r}: no {p!r} in the task file")
            if not isinstance(node, (MDict, MList)):
                raise TaskError(where, 1, 1, f"override {key!r}: {p!r} is not a section")
        value = parse_yaml(text, where) if isinstance(text, str) else text
        last = parts[-1]
        loc = Loc(where, 1, 1)
        if isinstance(node, MList):
            if not (last.isdigit() and int(last) < len(node)):
                raise TaskError(where, 1, 1, f"override {key!r}: bad index {last!r}")
            node[int(last)] = value
            node.locs[int(last)] = loc
        else:
            node.kloc.setdefault(last, loc)
            node[last] = value
            node.vloc[last] = loc


# --------------------------------------------------------------------------- checks
def _suggest(word, choices) -> str:
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


class Ctx:
    """Shared helpers for section parsers: located errors, units, expressions."""

    def __init__(self, file: str):
        self.file = file
        self.names: dict[str, str | None] = {}      # signals + variables -> kind
        self.variables: dict[str, str | None] = {}  # variable -> kind
        self.axes: tuple[str, ...] = ()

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
            raise loc.error(f"{what} must be a mapping (key: value), got {_show(node)}")
        return node

    def sequence(self, node, what: str, loc: Loc) -> MList:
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
                    f"unknown key {k!r} in {what} (allowed: {', '.join(allowed)}){_suggest(k, allowed)}")

    def require(self, m: MDict, key: str, what: str) -> None:
        if key not in m:
            raise m.loc.error(f"{what} needs {key!r}")

    def ident(self, m: MDict, key, what: str) -> str:
        if not isinstance(key, str) or not _IDENT.match(key):
            raise self.key_loc(m, key).error(
                f"{what} name {key!r} must be a name (letters, digits, '_', starting with a letter)")
        if key in RESERVED:
            raise self.key_loc(m, key).error(f"{what} name {key!r} is reserved")
        return key

    def string(self, m: MDict, key: str, what: str) -> str:
        v = m[key]
        if not isinstance(v, str) or not v:
            raise self.val_loc(m, key).error(f"{what} must be a name, got {_show(v)}")
        return v

    def value(self, m, key, kinds, what: str, any_kind: bool = False) -> float:
        try:
            if any_kind:
                return parse_quantity(m[key]).value
            return parse_value(m[key], kinds, what)
        except UnitError as e:
            raise self.val_loc(m, key).error(str(e)) from None

    def axis_values(self, m: MDict, kind: str, what: str, require_all: bool = False) -> dict[str, float]:
        out = {}
        for ax in m:
            if ax not in self.axes:
                raise self.key_loc(m, ax).error(
                    f"{what}: axis {ax!r} is not an axis of the robot ({', '.join(self.axes)})")
            out[ax] = self.value(m, ax, axis_kind(kind, ax), f"{ax} {what}")
        if require_all:
            missing = [a for a in self.axes if a not in out]
            if missing:
                raise m.loc.error(f"{what} needs every axis; missing {', '.join(missing)}")
        return out

    def expr(self, m, key, expect_kind=None, what: str | None = None):
        loc = self.val_loc(m, key)
        try:
            e = compile_expr(m[key], self.names)
        except ExpressionError as err:
            raise loc.error(str(err)) from None
        if expect_kind and e.kind and e.kind != expect_kind and e.const != 0:
            got = "a plain number" if e.kind == "number" else e.kind
            raise loc.error(f"{what or key} expects {expect_kind}, got {got}")
        return e


def _show(v) -> str:
    if isinstance(v, MDict):
        return "a mapping"
    if isinstance(v, MList):
        return "a list"
    return repr(v)


# ------------------------------------------------------------------------- sections
def _controller(ctx: Ctx, root: MDict) -> ControllerSpec:
    loc = ctx.val_loc(root, "controller")
    m = ctx.mapping(root.get("controller"), "controller", loc)
    ctx.check_keys(m, ("type", "stiffness", "damping", "params"), "controller")
    for k in ("type", "stiffness", "damping"):
        ctx.require(m, k, "controller")
    ctype = ctx.string(m, "type", "controller type")
    if ctype not in CONTROLLER_TYPES:
        raise ctx.val_loc(m, "type").error(
            f"unknown controller type {ctype!r} (known: {', '.join(CONTROLLER_TYPES)}){_suggest(ctype, CONTROLLER_TYPES)}")
    st = ctx.axis_values(ctx.mapping(m["stiffness"], "controller stiffness", ctx.val_loc(m, "stiffness")),
                         "stiffness", "stiffness", require_all=True)
    da = ctx.axis_values(ctx.mapping(m["damping"], "controller damping", ctx.val_loc(m, "damping")),
                         "damping", "damping", require_all=True)
    params: dict[str, Any] = {}
    if "params" in m:
        pm = ctx.mapping(m["params"], "controller params", ctx.val_loc(m, "params"))
        for k in pm:
            ctx.ident(pm, k, "controller parameter")
            v = pm[k]
            if isinstance(v, str) and _IDENT.match(v):
                params[k] = v  # a name, e.g. springs: model
            elif isinstance(v, bool):
                params[k] = v
            else:
                try:
                    params[k] = parse_quantity(v).value
                except UnitError as e:
                    raise ctx.val_loc(pm, k).error(f"controller parameter {k!r}: {e}") from None
    return ControllerSpec(ctype, st, da, m.loc, params)


def _scene(ctx: Ctx, root: MDict) -> SceneSpec:
    if "scene" not in root:
        return SceneSpec()
    m = ctx.mapping(root["scene"], "scene", ctx.val_loc(root, "scene"))
    ctx.check_keys(m, ("fixture", "seed", "params"), "scene")
    sc = SceneSpec()
    if "fixture" in m:
        sc.fixture = ctx.string(m, "fixture", "scene fixture")
    if "seed" in m:
        sc.seed = _int(ctx, m, "seed", "scene seed")
    if "params" in m:
        pm = ctx.mapping(m["params"], "scene params", ctx.val_loc(m, "params"))
        for k in pm:
            ctx.ident(pm, k, "scene parameter")
            try:
                q = parse_quantity(pm[k])
            except UnitError as e:
                raise ctx.val_loc(pm, k).error(f"scene parameter {k!r}: {e}") from None
            sc.params[k], sc.param_kinds[k] = q.value, q.kind
    return sc


def _int(ctx, m, key, what) -> int:
    v = m[key]
    if isinstance(v, bool) or not isinstance(v, int):
        raise ctx.val_loc(m, key).error(f"{what} must be an integer, got {_show(v)}")
    return v


def _task_frame(ctx: Ctx, root: MDict) -> TaskFrameSpec:
    tf = TaskFrameSpec()
    if "task_frame" not in root:
        return tf
    m = ctx.mapping(root["task_frame"], "task_frame", ctx.val_loc(root, "task_frame"))
    ctx.check_keys(m, ("origin", "yaw"), "task_frame")
    if "origin" in m:
        o = m["origin"]
        if not isinstance(o, MList) or len(o) != 3:
            raise ctx.val_loc(m, "origin").error("task_frame origin must be a list of 3 lengths [x, y, z]")
        tf.origin = tuple(ctx.value(o, i, "length", f"task_frame origin[{i}]") for i in range(3))
    if "yaw" in m:
        tf.yaw = ctx.value(m, "yaw", "angle", "task_frame yaw")
    return tf


def _variables(ctx: Ctx, root: MDict, signals: dict[str, str]):
    values, kinds = {}, {}
    if "variables" not in root:
        return values, kinds
    m = ctx.mapping(root["variables"], "variables", ctx.val_loc(root, "variables"))
    for k in m:
        ctx.ident(m, k, "variable")
        if k in signals:
            raise ctx.key_loc(m, k).error(f"variable {k!r} has the name of a signal")
        try:
            q = parse_quantity(m[k])
        except UnitError as e:
            raise ctx.val_loc(m, k).error(f"variable {k!r}: {e}") from None
        values[k], kinds[k] = q.value, q.kind
    return values, kinds


def _detectors(ctx: Ctx, root: MDict) -> dict[str, DetectorSpec]:
    out = {}
    if "detectors" not in root:
        return out
    m = ctx.mapping(root["detectors"], "detectors", ctx.val_loc(root, "detectors"))
    for name in m:
        ctx.ident(m, name, "detector")
        if name in ctx.names:
            raise ctx.key_loc(m, name).error(f"detector {name!r} has the name of a signal or variable")
        spec = ctx.mapping(m[name], f"detector {name!r}", ctx.val_loc(m, name))
        if "kind" in spec:
            kind = ctx.string(spec, "kind", f"detector {name!r} kind")
            if kind not in det.REGISTRY:
                raise ctx.val_loc(spec, "kind").error(
                    f"unknown detector kind {kind!r} (known: {', '.join(det.REGISTRY)}){_suggest(kind, det.REGISTRY)}")
        else:
            kinds = [k for k, cls in det.REGISTRY.items() if cls.marker in spec]
            if len(kinds) != 1:
                markers = ", ".join(f"{cls.marker!r} ({k})" for k, cls in det.REGISTRY.items())
                raise spec.loc.error(f"detector {name!r}: cannot tell its kind; give 'kind:' or one of {markers}")
            kind = kinds[0]
        cls = det.REGISTRY[kind]
        body = MDict(spec.loc)
        for k in spec:
            if k != "kind":
                body[k], body.kloc[k], body.vloc[k] = spec[k], spec.kloc[k], spec.vloc[k]
        ctx.check_keys(body, cls.keys, f"{kind} detector {name!r}")
        out[name] = DetectorSpec(name, kind, cls.parse(name, body, ctx), ctx.key_loc(m, name))
    return out


def _behaviour(ctx: Ctx, node, loc: Loc, state: str) -> BehaviourSpec:
    m = ctx.mapping(node, f"behaviour of state {state!r}", loc)
    ctx.check_keys(m, BEHAVIOUR_KEYS, f"behaviour of state {state!r}")
    b = BehaviourSpec(loc=m.loc)
    if "skill" in m:
        b.skill = ctx.string(m, "skill", "skill")
        if b.skill not in SKILLS:
            raise ctx.val_loc(m, "skill").error(
                f"unknown skill {b.skill!r} (known: {', '.join(sorted(SKILLS))}){_suggest(b.skill, SKILLS)}")
    elif "params" in m:
        raise ctx.key_loc(m, "params").error(f"state {state!r}: params without a skill")
    if b.skill:
        specs = SKILLS[b.skill].params
        pm = ctx.mapping(m.get("params"), f"params of skill {b.skill!r}", ctx.val_loc(m, "params"))
        for k in pm:
            if k not in specs:
                raise ctx.key_loc(pm, k).error(
                    f"skill {b.skill!r} has no parameter {k!r} (parameters: {', '.join(specs) or 'none'}){_suggest(k, specs)}")
            q = specs[k].quantity
            what = f"{b.skill} {k}"
            if q == "axis":
                v = pm[k]
                if v not in ctx.axes:
                    raise ctx.val_loc(pm, k).error(
                        f"{what}: {v!r} is not an axis of the robot ({', '.join(ctx.axes)})")
                b.params[k] = v
            elif q == "force":
                b.params[k] = ctx.value(pm, k, ("force", "torque"), what)
            else:
                b.params[k] = ctx.value(pm, k, q, what)
        missing = [k for k, p in specs.items() if p.default is None and k not in pm]
        if missing:
            raise (pm.loc if pm else m.loc).error(f"skill {b.skill!r} needs parameter {missing[0]!r}")
    for sect in ("force", "stiffness", "damping"):
        if sect in m:
            sm = ctx.mapping(m[sect], f"{sect} of state {state!r}", ctx.val_loc(m, sect))
            setattr(b, sect, ctx.axis_values(sm, sect, sect))
    return b


def _transition(ctx: Ctx, node, loc: Loc, state: str, path: str) -> TransitionSpec:
    m = ctx.mapping(node, f"transition of state {state!r}", loc)
    ctx.check_keys(m, TRANSITION_KEYS, f"transition of state {state!r}")
    ctx.require(m, "on", f"transition of state {state!r}")
    ctx.require(m, "to", f"transition of state {state!r}")
    tr = TransitionSpec(on=m["on"], to=m["to"], loc=m.loc, source=path,
                        on_loc=ctx.val_loc(m, "on"), to_loc=ctx.val_loc(m, "to"))
    if not isinstance(tr.on, str):
        raise tr.on_loc.error(f"'on' must name an event, got {_show(tr.on)}")
    if not isinstance(tr.to, str):
        raise tr.to_loc.error(f"'to' must name a state, got {_show(tr.to)}")
    if "if" in m:
        tr.guard = ctx.expr(m, "if")
    if "do" in m:
        do = ctx.sequence(m["do"], "do", ctx.val_loc(m, "do"))
        for i, text in enumerate(do):
            try:
                tr.actions.append(compile_assignment(text, ctx.variables, ctx.names))
            except ExpressionError as e:
                raise do.locs[i].error(str(e)) from None
    if "resume" in m:
        if not isinstance(m["resume"], bool):
            raise ctx.val_loc(m, "resume").error(f"resume must be true or false, got {_show(m['resume'])}")
        tr.resume = m["resume"]
    return tr


def _states(ctx: Ctx, node, loc: Loc, prefix: str, seen: dict[str, Loc]) -> dict[str, StateSpec]:
    m = ctx.mapping(node, "states", loc)
    if not m:
        raise loc.error("states must not be empty")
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
                raise ctx.val_loc(sm, "final").error(f"final must be true or false, got {_show(sm['final'])}")
            st.final = sm["final"]
        if "behaviour" in sm:
            st.behaviour = _behaviour(ctx, sm["behaviour"], ctx.val_loc(sm, "behaviour"), name)
        if "transitions" in sm:
            trs = sm["transitions"]
            if not isinstance(trs, MList):
                raise ctx.val_loc(sm, "transitions").error(f"transitions of state {name!r} must be a list")
            st.transitions = [_transition(ctx, t, trs.locs[i], name, path) for i, t in enumerate(trs)]
        if "states" in sm:
            st.states = _states(ctx, sm["states"], ctx.val_loc(sm, "states"), path + SEPARATOR, seen)
            if "initial" not in sm:
                raise ctx.key_loc(sm, "states").error(f"state {name!r} has substates but no 'initial'")
            st.initial = ctx.string(sm, "initial", "initial")
            if st.initial not in st.states:
                raise ctx.val_loc(sm, "initial").error(
                    f"initial {st.initial!r} is not a substate of {name!r} ({', '.join(st.states)}){_suggest(st.initial, st.states)}")
        elif "initial" in sm:
            raise ctx.key_loc(sm, "initial").error(f"state {name!r}: 'initial' without 'states'")
        if st.final and (st.transitions or st.states):
            raise st.loc.error(f"final state {name!r} cannot have transitions or substates")
        out[name] = st
    return out


def _resolve(ctx: Ctx, task: Task) -> None:
    """Second pass: events and destinations of every transition."""
    states = task.all_states()
    events = set(task.detectors) | set(det.BUILTIN_EVENTS)
    for st in states.values():
        for tr in st.transitions:
            if tr.on not in events:
                raise tr.on_loc.error(
                    f"unknown event {tr.on!r} in 'on' (detectors: {', '.join(sorted(task.detectors))}; built-in: done){_suggest(tr.on, events)}")
            if tr.to not in states:
                raise tr.to_loc.error(
                    f"unknown state {tr.to!r} in 'to' (states: {', '.join(states)}){_suggest(tr.to, states)}")
            if tr.on == "done" and not _has_skill(st):
                raise tr.on_loc.error(f"state {st.name!r} has no skill to be 'done'")


def _has_skill(st: StateSpec) -> bool:
    return bool(st.behaviour and st.behaviour.skill)


def _scenarios(ctx: Ctx, root: MDict, task: Task) -> list[ScenarioSpec]:
    if "scenarios" not in root:
        return []
    lst = root["scenarios"]
    if not isinstance(lst, MList):
        raise ctx.val_loc(root, "scenarios").error("scenarios must be a list")
    out, names = [], set()
    states = task.all_states()
    events = set(task.detectors) | set(det.BUILTIN_EVENTS) | {"fault"}
    for i, node in enumerate(lst):
        m = ctx.mapping(node, "scenario", lst.locs[i])
        ctx.check_keys(m, SCENARIO_KEYS, "scenario")
        ctx.require(m, "name", "scenario")
        sc = ScenarioSpec(ctx.string(m, "name", "scenario name"), loc=m.loc)
        if sc.name in names:
            raise ctx.val_loc(m, "name").error(f"scenario {sc.name!r} defined twice")
        names.add(sc.name)
        if "seed" in m and "seeds" in m:
            raise ctx.key_loc(m, "seeds").error("give 'seed' or 'seeds', not both")
        if "seed" in m:
            sc.seeds = [_int(ctx, m, "seed", "seed")]
        elif "seeds" in m:
            seeds = m["seeds"]
            if not isinstance(seeds, MList) or not seeds:
                raise ctx.val_loc(m, "seeds").error("seeds must be a list of integers")
            sc.seeds = [_int(ctx, seeds, j, "seed") for j in range(len(seeds))]
        elif task.scene.seed is not None:
            sc.seeds = [task.scene.seed]
        if "params" in m:
            pm = ctx.mapping(m["params"], "scenario params", ctx.val_loc(m, "params"))
            for k in pm:
                if k not in task.scene.params:
                    raise ctx.key_loc(pm, k).error(
                        f"scenario {sc.name!r}: unknown scene parameter {k!r}{_suggest(k, task.scene.params)}")
                sc.params[k] = ctx.value(pm, k, task.scene.param_kinds[k], f"scene parameter {k}")
        if "expect" in m:
            em = ctx.mapping(m["expect"], "expect", ctx.val_loc(m, "expect"))
            ctx.check_keys(em, EXPECT_KEYS, "expect")
            ex = Expect()
            if "outcome" in em:
                ex.outcome = em["outcome"]
                if ex.outcome not in OUTCOMES:
                    raise ctx.val_loc(em, "outcome").error(
                        f"outcome must be one of {', '.join(OUTCOMES)}, got {_show(ex.outcome)}")
            if "time_below" in em:
                ex.time_below = ctx.value(em, "time_below", "time", "time_below")
            if "peak_force_below" in em:
                ex.peak_force_below = ctx.value(em, "peak_force_below", "force", "peak_force_below")
            for key, known, what in (("visited", states, "state"), ("events", events, "event")):
                if key in em:
                    seq = ctx.sequence(em[key], key, ctx.val_loc(em, key))
                    for j, v in enumerate(seq):
                        if v not in known:
                            raise seq.locs[j].error(f"expect {key}: unknown {what} {v!r}{_suggest(v, known)}")
                    setattr(ex, key, list(seq))
            sc.expect = ex
        out.append(sc)
    return out


# ----------------------------------------------------------------------------- main
def load_task(path, overrides: dict[str, str] | None = None,
              axes: tuple[str, ...] | None = None) -> Task:
    """Read, check and type a task file. Raises TaskError (``file:line:col: message``).

    ``overrides`` replace values by dotted path before checking, e.g.
    ``{"scene.seed": "3", "variables.depth": "8 mm"}``. ``axes`` overrides the task axes
    of the robot named in the file (default: ``signals.ROBOT_AXES``)."""
    file = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise TaskError(file, 1, 1, f"cannot read task file: {e.strerror or e}") from None
    return load_task_text(text, file, overrides, axes)


def load_task_text(text: str, file: str = "<task>", overrides: dict[str, str] | None = None,
                   axes: tuple[str, ...] | None = None) -> Task:
    root = parse_yaml(text, file)
    if root is None:
        raise TaskError(file, 1, 1, "empty task file")
    if not isinstance(root, MDict):
        raise TaskError(file, 1, 1, "a task file must be a mapping of sections (name, robot, states, ...)")
    if overrides:
        _apply_overrides(root, overrides, file)
    ctx = Ctx(file)
    ctx.check_keys(root, TOP_KEYS, "task file")
    for k in ("robot", "initial", "states", "controller"):
        if k not in root:
            raise TaskError(file, 1, 1, f"task file needs {k!r}")
    name = root["name"] if "name" in root else Path(file).stem
    if not isinstance(name, str):
        raise ctx.val_loc(root, "name").error("name must be a string")
    robot = ctx.string(root, "robot", "robot")
    if axes is None:
        if robot not in ROBOT_AXES:
            raise ctx.val_loc(root, "robot").error(
                f"unknown robot {robot!r} (known: {', '.join(ROBOT_AXES)}){_suggest(robot, ROBOT_AXES)}")
        axes = ROBOT_AXES[robot]
    ctx.axes = tuple(axes)
    signals = signal_kinds(ctx.axes)
    controller = _controller(ctx, root)
    scene = _scene(ctx, root)
    origin = _task_frame(ctx, root)
    start = {}
    if "start" in root:
        sm = ctx.mapping(root["start"], "start", ctx.val_loc(root, "start"))
        start = ctx.axis_values(sm, "length", "start")
    variables, vkinds = _variables(ctx, root, signals)
    ctx.variables = dict(vkinds)
    ctx.names = {**signals, **vkinds}
    detectors = _detectors(ctx, root)
    states = _states(ctx, root["states"], ctx.val_loc(root, "states"), "", {})
    initial = ctx.string(root, "initial", "initial")
    if initial not in states:
        raise ctx.val_loc(root, "initial").error(
            f"initial state {initial!r} is not a top-level state ({', '.join(states)}){_suggest(initial, states)}")
    for fin in REQUIRED_FINALS:
        if fin not in states or not states[fin].final:
            where = ctx.key_loc(root["states"], fin) if fin in states else ctx.key_loc(root, "states")
            raise where.error(f"missing final state {fin!r} (every task needs top-level "
                              f"'accept: {{final: true}}' and 'fault: {{final: true}}')")
    task = Task(name=name, robot=robot, axes=ctx.axes, controller=controller, scene=scene,
                task_frame=origin, start=start, variables=variables,
                variable_kinds=vkinds, detectors=detectors, initial=initial, states=states,
                scenarios=[], path=file, locs={k: root.kloc[k] for k in root})
    _resolve(ctx, task)
    task.scenarios = _scenarios(ctx, root, task)
    if "max_time" in root:
        task.max_time = ctx.value(root, "max_time", "time", "max_time")
        if task.max_time <= 0:
            raise ctx.val_loc(root, "max_time").error("max_time must be positive")
    return task
