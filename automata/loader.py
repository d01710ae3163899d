"""Load a task file into a typed ``Task``, with every error located at file:line:col.

``source`` reads the YAML into a located tree (and applies ``include:`` and overrides);
each section below is parsed by one function; ``states`` parses the state tree and
resolves its names; ``determinism`` rejects transitions that could both fire.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from .. import laws, robots
from . import detectors as det
from .context import Ctx, show, suggest
from .determinism import check_determinism
from .scene import parse_scene
from .errors import TaskError
from .expressions import MAX_ITEMS, MAX_STR, kind_of_value
from .robot_values import ROBOT_VALUES
from .schema import (ControllerSpec, DetectorSpec, Expect, Injection, ScenarioSpec, SceneSpec, Task,
                     TaskFrameSpec)
from .signals import signal_kinds
from .source import MDict, MList, apply_includes, apply_overrides, parse_yaml, read_text
from .states import parse_behaviour, parse_states, resolve
from .units import UnitError, parse_quantity, parse_value

TOP_KEYS = ("name", "description", "robot", "controller", "scene", "task_frame", "start", "variables",
            "detectors", "behaviours", "initial", "states", "scenarios", "max_time", "include")
DEFAULT_MAX_TIME = 120.0
CONTROLLER_KEYS = ("type", "stiffness", "damping", "params")
SCENARIO_KEYS = ("name", "seed", "seeds", "trials", "params", "expect", "inject")
INJECT_KEYS = ("at", "for", "signal", "value", "add")
WRENCH_SIGNALS = ("fx", "fy", "fz", "tx", "ty", "tz")
EXPECT_KEYS = ("outcome", "time_below", "peak_force_below", "visited", "events", "exact", "paths")
STATISTICAL_KEYS = ("success_rate", "time_mean_below", "time_p95_below")  # with trials: N
RATE_KEYS = ("at_least", "confidence")
OUTCOMES = ("accept", "fault")
REQUIRED_FINALS = ("accept", "fault")


# ------------------------------------------------------------------------- sections
def _controller(ctx: Ctx, root: MDict) -> ControllerSpec:
    loc = ctx.val_loc(root, "controller")
    m = ctx.mapping(root.get("controller"), "controller", loc)
    for k in ("type", "stiffness", "damping"):
        ctx.require(m, k, "controller")
    ctype = ctx.string(m, "type", "controller type")
    try:
        ctype = laws.canonical(ctype)  # a name or an alias (ifc = implicit), as --controller
    except KeyError:
        raise ctx.val_loc(m, "type").error(
            f"unknown controller type {ctype!r} (known: {laws.known()}){suggest(ctype, [*laws.LAWS, *laws.ALIASES])}") from None
    st = ctx.axis_values(ctx.mapping(m["stiffness"], "controller stiffness", ctx.val_loc(m, "stiffness")),
                         "stiffness", "stiffness", require_all=True, positive=True)
    da = ctx.axis_values(ctx.mapping(m["damping"], "controller damping", ctx.val_loc(m, "damping")),
                         "damping", "damping", require_all=True, positive=True)
    # the law's parameters: under ``params:``, or beside ``type:`` (one namespace)
    params: dict[str, Any] = {}
    plocs = {}  # where each parameter was written
    given = [(m, k) for k in m if k not in CONTROLLER_KEYS]
    if "params" in m:
        pm = ctx.mapping(m["params"], "controller params", ctx.val_loc(m, "params"))
        given += [(pm, k) for k in pm]
    declared = laws.params_of(ctype)
    for where, k in given:
        ctx.ident(where, k, "controller parameter")
        if k not in declared:
            raise ctx.key_loc(where, k).error(
                f"unknown parameter {k!r} of controller {ctype!r} (known: {', '.join(declared)})"
                f"{suggest(k, [*declared, *CONTROLLER_KEYS])}")
        if k in params:
            raise ctx.key_loc(where, k).error(f"controller parameter {k!r} given twice")
        params[k] = _law_param(ctx, where, k, declared[k], ctype)
        plocs[k] = ctx.key_loc(where, k)
    locs = plocs | {f"{sect}.{a}": ctx.val_loc(m[sect], a) for sect in ("stiffness", "damping") for a in m[sect]}
    return ControllerSpec(ctype, st, da, m.loc, params, locs)


def _law_param(ctx: Ctx, m: MDict, k: str, p, law: str):
    """A law parameter's value, of its declared quantity (chamfer/laws.py)."""
    v, what = m[k], f"controller {law!r} parameter {k!r}"
    if p.quantity == "bool":
        if not isinstance(v, bool):
            raise ctx.val_loc(m, k).error(f"{what} must be true or false, got {show(v)}")
        return v
    if p.quantity == "choice":
        if v not in p.choices:
            raise ctx.val_loc(m, k).error(f"{what} must be one of {', '.join(p.choices)}, got {show(v)}"
                                          f"{suggest(v, p.choices)}")
        return v
    try:
        return parse_value(v, p.quantity, what)  # finite, or a UnitError
    except UnitError as e:
        msg = str(e)
        raise ctx.val_loc(m, k).error(msg if msg.startswith(what) else f"{what}: {msg}") from None


def _int(ctx, m, key, what) -> int:
    """A seed: an integer, not negative (numpy's generators take no negative seeds)."""
    v = m[key]
    if isinstance(v, bool) or not isinstance(v, int) or v < 0:
        raise ctx.val_loc(m, key).error(f"{what} must be an integer >= 0, got {show(v)}")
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


def _variables(ctx: Ctx, root: MDict, signals: dict[str, str], scene: SceneSpec):
    """Numbers with units, booleans, strings and lists (of plain values). A string that
    starts like a number is a quantity (so a unit typo is an error, not a string).

    ``{scene: name}`` starts a variable from a scene parameter: the part's nominal design
    (how many layers, how thick), which the program may know, stated once.
    ``{robot: name}`` starts one from what the robot has at the start pose
    (automata/robot_values.py): NaN here, set by the run from the robot it builds.
    Returns the values, their kinds and the scene and robot bindings."""
    values, kinds, bound, from_robot = {}, {}, {}, {}
    if "variables" not in root:
        return values, kinds, bound, from_robot
    m = ctx.mapping(root["variables"], "variables", ctx.val_loc(root, "variables"))
    for k in m:
        ctx.ident(m, k, "variable")
        if k in signals:
            raise ctx.key_loc(m, k).error(f"variable {k!r} has the name of a signal")
        if isinstance(m[k], MDict) and list(m[k]) == ["robot"]:
            from_robot[k] = _robot_binding(ctx, m, k)
            values[k], kinds[k] = math.nan, ROBOT_VALUES[from_robot[k]][0]
        elif isinstance(m[k], MDict):
            bound[k] = _scene_binding(ctx, m, k, scene)
            values[k], kinds[k] = scene.params[bound[k]], scene.param_kinds[bound[k]]
        else:
            values[k], kinds[k] = _variable_value(ctx, m, k)
    return values, kinds, bound, from_robot


def _robot_binding(ctx: Ctx, m, k) -> str:
    name = m[k]["robot"]
    if not isinstance(name, str) or name not in ROBOT_VALUES:
        raise ctx.val_loc(m[k], "robot").error(
            f"variable {k!r}: no robot value {show(name)} (robot values: "
            f"{', '.join(ROBOT_VALUES)}){suggest(str(name), ROBOT_VALUES)}")
    return name


def _scene_binding(ctx: Ctx, m, k, scene: SceneSpec) -> str:
    b = m[k]
    if list(b) != ["scene"] or not isinstance(b["scene"], str):
        raise ctx.val_loc(m, k).error(f"variable {k!r}: a mapping is not a value (use a number, "
                                      "a value with units, true/false, a string, a list, "
                                      "{scene: <scene parameter>} or {robot: <robot value>})")
    name = b["scene"]
    if name not in scene.params:
        raise ctx.val_loc(b, "scene").error(
            f"variable {k!r}: no scene parameter {name!r} (scene params: "
            f"{', '.join(scene.params) or 'none'}){suggest(name, scene.params)}")
    return name


def _variable_value(ctx: Ctx, m, k, name=None):
    """The value at ``m[k]``: variable ``name``'s (default ``k``), or an item of its list."""
    v, name = m[k], k if name is None else name
    if isinstance(v, bool):
        return v, "bool"
    if isinstance(v, MList):
        if len(v) > MAX_ITEMS:
            raise ctx.val_loc(m, k).error(f"variable {name!r}: list longer than {MAX_ITEMS} items")
        return tuple(_variable_value(ctx, v, i, name)[0] for i in range(len(v))), "list"
    if isinstance(v, MDict):
        raise ctx.val_loc(m, k).error(f"variable {name!r}: a mapping is not a value (use a number, "
                                      "a value with units, true/false, a string or a list)")
    if isinstance(v, str) and not _looks_numeric(v):
        if len(v) > MAX_STR:
            raise ctx.val_loc(m, k).error(f"variable {name!r}: string longer than {MAX_STR} characters")
        return v, "str"
    try:
        q = parse_quantity(v)
    except UnitError as e:
        raise ctx.val_loc(m, k).error(f"variable {name!r}: {e}") from None  # a non-finite value too
    return q.value, q.kind


def _looks_numeric(text: str) -> bool:
    t = text.strip().lstrip("+-")
    # a number, if not a finite one; YAML's own spellings (.nan, .inf) with a unit too
    if t.lower().split(" ")[0].removeprefix(".") in ("nan", "inf", "infinity"):
        return True
    return bool(t) and (t[0].isdigit() or t[0] == "." and t[1:2].isdigit())


def _templates(ctx: Ctx, root: MDict) -> MDict | None:
    """``behaviours:``: named behaviour templates. Each is checked on its own here (so a
    mistake in an unused template is still reported); states expand them."""
    if "behaviours" not in root:
        return None
    m = ctx.mapping(root["behaviours"], "behaviours", ctx.val_loc(root, "behaviours"))
    for name in m:
        ctx.ident(m, name, "behaviour template")
        tm = ctx.mapping(m[name], f"behaviour template {name!r}", m.vloc[name])
        if "use" in tm:
            raise tm.kloc["use"].error(f"behaviour template {name!r}: templates cannot 'use' other templates")
        parse_behaviour(ctx, tm, "")
    return m


def _detectors(ctx: Ctx, root: MDict) -> dict[str, DetectorSpec]:
    out = {}
    if "detectors" not in root:
        return out
    m = ctx.mapping(root["detectors"], "detectors", ctx.val_loc(root, "detectors"))
    # combinations (all/any) name other detectors: parse them once the others are known
    for combos in (False, True):
        for name in m:
            spec, kind = _detector_kind(ctx, m, name)
            cls = det.REGISTRY[kind]
            if cls.combination != combos:
                continue
            body = MDict(spec.loc)
            for k in spec:
                if k != "kind":
                    body.put(k, spec[k], spec.kloc[k], spec.vloc[k])
            ctx.check_keys(body, cls.keys, f"{kind} detector {name!r}")
            out[name] = DetectorSpec(name, kind, cls.parse(name, body, ctx), ctx.key_loc(m, name))
            ctx.detectors[name] = out[name]
    return {name: out[name] for name in m}


def _detector_kind(ctx: Ctx, m: MDict, name):
    ctx.ident(m, name, "detector")
    if name in ctx.names:
        raise ctx.key_loc(m, name).error(f"detector {name!r} has the name of a signal or variable")
    spec = ctx.mapping(m[name], f"detector {name!r}", ctx.val_loc(m, name))
    if "kind" in spec:
        kind = ctx.string(spec, "kind", f"detector {name!r} kind")
        if kind not in det.REGISTRY:
            raise ctx.val_loc(spec, "kind").error(
                f"unknown detector kind {kind!r} (known: {', '.join(det.REGISTRY)}){suggest(kind, det.REGISTRY)}")
        return spec, kind
    kinds = [k for k, cls in det.REGISTRY.items() if cls.marker in spec]
    if len(kinds) != 1:
        markers = ", ".join(f"{cls.marker!r} ({k})" for k, cls in det.REGISTRY.items())
        raise spec.loc.error(f"detector {name!r}: cannot tell its kind; give 'kind:' or one of {markers}")
    return spec, kinds[0]


def _injections(ctx: Ctx, m: MDict, scenario: str) -> list[Injection]:
    """``inject: [{at: 5 s, for: 60 ms, signal: fz, value: 0 N}, ...]``: sensor faults."""
    lst = m["inject"]
    if not isinstance(lst, MList):
        raise ctx.val_loc(m, "inject").error(f"scenario {scenario!r}: inject must be a list")
    out = []
    for i, node in enumerate(lst):
        im = ctx.mapping(node, "injection", lst.locs[i])
        ctx.check_keys(im, INJECT_KEYS, "injection")
        for k in ("at", "signal"):
            ctx.require(im, k, "injection")
        sig = ctx.string(im, "signal", "injection signal")
        if sig not in WRENCH_SIGNALS:
            raise ctx.val_loc(im, "signal").error(
                f"injection signal must be one of {', '.join(WRENCH_SIGNALS)}, got {sig!r}"
                f"{suggest(sig, WRENCH_SIGNALS)}")
        kind = "force" if sig[0] == "f" else "torque"
        mode = ctx.one_of(im, ("value", "add"), "injection")
        if mode == "value" and _non_finite_number(im["value"]):  # a dead sensor channel: nan
            amount = parse_quantity(im["value"], finite=False).value
        else:  # a reading may be non-finite (a fault to simulate), an offset may not
            amount = ctx.value(im, mode, kind, f"injection {mode}", finite=mode == "add")
        at = ctx.value(im, "at", "time", "injection at", nonnegative=True)
        duration = ctx.value(im, "for", "time", "injection for", nonnegative=True) if "for" in im else 0.0
        out.append(Injection(at, duration, sig, **{mode: amount}))
    return out


def _trials(ctx: Ctx, m: MDict, sc: ScenarioSpec, task: Task) -> None:
    """``trials: N`` (with ``seed: S``, default the scene's): a statistical scenario over
    the seeds S .. S+N-1, judged by its success rate rather than seed by seed."""
    if "seeds" in m:
        raise ctx.key_loc(m, "seeds").error("give 'trials' (with 'seed', the first) or 'seeds', not both")
    sc.trials = _int(ctx, m, "trials", "trials")
    if sc.trials < 1:
        raise ctx.val_loc(m, "trials").error(f"trials must be at least 1, got {sc.trials}")
    first = _int(ctx, m, "seed", "seed") if "seed" in m else (task.scene.seed or 0)
    sc.seeds = list(range(first, first + sc.trials))


def _statistical(ctx: Ctx, em: MDict, ex: Expect, task_robot: str) -> None:
    """``success_rate: {at_least: 0.95, confidence: 0.95}``, ``time_mean_below``,
    ``time_p95_below``: what a statistical scenario asks of its trials together."""
    if "success_rate" in em:
        rm = ctx.mapping(em["success_rate"], "success_rate", ctx.val_loc(em, "success_rate"))
        ctx.check_keys(rm, RATE_KEYS, "success_rate")
        ctx.require(rm, "at_least", "success_rate")
        rate = {}
        for k, default in (("at_least", None), ("confidence", 0.95)):
            v = ctx.value(rm, k, "number", f"success_rate {k}") if k in rm else default
            lo_open = k == "confidence"
            if not (0.0 < v < 1.0 if lo_open else 0.0 <= v <= 1.0):
                raise ctx.val_loc(rm, k).error(
                    f"success_rate {k} must be " + ("between 0 and 1 (exclusive)" if lo_open else "between 0 and 1")
                    + f", got {v:g}")
            rate[k] = v
        ex.success_rate = (rate["at_least"], rate["confidence"])
    for key in ("time_mean_below", "time_p95_below"):
        if key in em:
            _per_robot(ctx, em, key, _reader(ctx, "time"), ex, task_robot)


def _reader(ctx: Ctx, kind: str):
    """Reads a bound of ``kind`` (``time``, ``force``) in SI."""
    return lambda m, k, what: ctx.value(m, k, kind, what)


def _outcome_reader(ctx: Ctx):
    """Reads an outcome (accept, fault)."""
    def read(m, k, what):
        if m[k] not in OUTCOMES:
            raise ctx.val_loc(m, k).error(f"{what} must be one of {', '.join(OUTCOMES)}, got {show(m[k])}")
        return m[k]
    return read


def _exact_reader(ctx: Ctx):
    """Reads ``exact`` (true: ``visited`` is the whole path), where it is written."""
    def read(m, k, what):
        if not isinstance(m[k], bool):
            raise ctx.val_loc(m, k).error(f"{what} must be true or false, got {show(m[k])}")
        return m[k]
    return read


def _names_reader(ctx: Ctx, known: set[str], kind: str):
    """Reads a list of ``kind`` names (states for ``visited``, events), each one known."""
    def read(m, k, what):
        seq = ctx.sequence(m[k], ctx.val_loc(m, k))
        for j, v in enumerate(seq):
            if not isinstance(v, str):
                raise seq.locs[j].error(f"expect {what}: a {kind} is named by a string, got {show(v)}")
            if v not in known:
                raise seq.locs[j].error(f"expect {what}: unknown {kind} {v!r}{suggest(v, known)}")
        return list(seq)
    return read


def _paths_reader(ctx: Ctx, known: set[str], seeds: list[int]):
    """Reads ``paths`` (seed -> the whole path that seed takes), a path for every one of
    the scenario's seeds and for no other seed."""
    names = _names_reader(ctx, known, "state")

    def read(m, k, what):
        pm = ctx.mapping(m[k], what, ctx.val_loc(m, k))
        out = {}
        for seed in pm:
            if seed not in seeds or isinstance(seed, bool):
                raise ctx.key_loc(pm, seed).error(
                    f"{what}: {show(seed)} is not one of the scenario's seeds {seeds}")
            out[seed] = names(pm, seed, f"{what} of seed {seed}")
            if not out[seed]:
                raise ctx.val_loc(pm, seed).error(f"{what} of seed {seed}: a path names at least one state")
        missing = [s for s in seeds if s not in out]
        if missing:
            raise ctx.val_loc(m, k).error(f"{what}: no path for seed {missing[0]} (every seed's whole path)")
        return out
    return read


def _seed_keyed(node) -> bool:
    """``paths: {1: [...], 2: [...]}``: a mapping of seeds, one value for every robot."""
    return isinstance(node, MDict) and all(isinstance(k, int) and not isinstance(k, bool) for k in node)


def _per_robot(ctx: Ctx, em: MDict, key: str, read, ex: Expect, task_robot: str,
               one_value=lambda node: not isinstance(node, MDict)) -> None:
    """One expectation, for every robot or per robot: ``time_below: 19 s`` or
    ``time_below: {adeptone: 19 s, kinova: 40 s}`` (likewise ``outcome``, ``visited``,
    ``events``: a mapping of robot names is per robot, anything else is one value;
    ``one_value(node)`` says which for a field whose own value is a mapping, ``paths``).
    The mapping names the file's robot too: its value is the field's. ``read(node, k,
    what)`` reads one value where it is written; a robot the mapping leaves out is not
    held to that expectation (``Expect.on``). The one place a per-robot expectation is
    resolved."""
    node = em[key]
    if one_value(node):
        setattr(ex, key, read(em, key, key))
        return
    per = {}
    for name in node:
        try:
            spec = robots.resolve(name)
        except robots.UnknownRobot as e:
            raise ctx.key_loc(node, name).error(f"{key}: {e}") from None
        if spec.name in per:
            raise ctx.key_loc(node, name).error(f"{key}: {spec.name} given twice ({name!r} is its alias)")
        per[spec.name] = read(node, name, f"{key} on {spec.name}")
    own = robots.resolve(task_robot).name
    if own not in per:
        raise ctx.val_loc(em, key).error(
            f"{key}: no value for the file's robot {own!r} (a mapping per robot names it too)")
    setattr(ex, key, per[own])
    ex.per_robot[key] = per


def _non_finite_number(v) -> bool:
    """``nan``, ``inf``, ``.nan``: a plain non-finite number (no unit to check)."""
    try:
        q = parse_quantity(v, finite=False)
    except UnitError:
        return False
    return q.kind == "number" and not math.isfinite(q.value)


def _scenarios(ctx: Ctx, root: MDict, task: Task) -> list[ScenarioSpec]:
    if "scenarios" not in root:
        return []
    lst = root["scenarios"]
    if not isinstance(lst, MList):
        raise ctx.val_loc(root, "scenarios").error("scenarios must be a list")
    out, names = [], set()
    states = {p for s in task.all_states().values() for p in (s.name, s.path)}  # visited: paths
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
        if "trials" in m:
            _trials(ctx, m, sc, task)
        elif "seed" in m:
            sc.seeds = [_int(ctx, m, "seed", "seed")]
        elif "seeds" in m:
            seeds = m["seeds"]
            if not isinstance(seeds, MList) or not seeds:
                raise ctx.val_loc(m, "seeds").error("seeds must be a list of integers"
                                                    + (", at least one" if isinstance(seeds, MList) else ""))
            sc.seeds = [_int(ctx, seeds, j, "seed") for j in range(len(seeds))]
        elif task.scene.seed is not None:
            sc.seeds = [task.scene.seed]
        if "params" in m:
            pm = ctx.mapping(m["params"], "scenario params", ctx.val_loc(m, "params"))
            for k in pm:
                if k not in task.scene.params:
                    why = suggest(k, task.scene.params) if task.scene.params else \
                        " (this scene has no parameters; a variable is set with --set)"
                    raise ctx.key_loc(pm, k).error(f"scenario {sc.name!r}: unknown scene parameter {k!r}{why}")
                sc.params[k] = ctx.value(pm, k, task.scene.param_kinds[k], f"scene parameter {k}")
        if "inject" in m:
            sc.inject = _injections(ctx, m, sc.name)
        if "expect" in m:
            em = ctx.mapping(m["expect"], "expect", ctx.val_loc(m, "expect"))
            ctx.check_keys(em, EXPECT_KEYS + (STATISTICAL_KEYS if sc.trials else ()),
                           "expect" if sc.trials else "expect (the rate keys need 'trials: N')")
            ex = Expect()
            if sc.trials:
                _statistical(ctx, em, ex, task.robot)
            readers = {"outcome": _outcome_reader(ctx), "time_below": _reader(ctx, "time"),
                       "peak_force_below": _reader(ctx, "force"),
                       "visited": _names_reader(ctx, states, "state"),
                       "events": _names_reader(ctx, events, "event")}
            for key, read in readers.items():
                if key in em:
                    _per_robot(ctx, em, key, read, ex, task.robot)
            if "exact" in em:
                _per_robot(ctx, em, "exact", _exact_reader(ctx), ex, task.robot)
                visited = ex.per_robot.get("visited", {})
                if any(on and not (visited.get(r, []) if visited and r else ex.visited)
                       for r, on in ex.per_robot.get("exact", {None: ex.exact}).items()):
                    raise ctx.key_loc(em, "exact").error("exact: true needs the visited list it makes exact")
            if "paths" in em:
                _per_robot(ctx, em, "paths", _paths_reader(ctx, states, sc.seeds), ex, task.robot,
                           one_value=lambda node: not isinstance(node, MDict) or _seed_keyed(node))
                both = [r for r in robots.ROBOTS if ex.on(r).exact and ex.on(r).paths]
                if both:
                    raise ctx.key_loc(em, "paths").error(
                        f"paths: {both[0]} is held to exact already (give exact or paths, not both)")
            sc.expect = ex
        out.append(sc)
    return out


# ----------------------------------------------------------------------------- main
def load_task(path, overrides: dict[str, str] | None = None,
              axes: tuple[str, ...] | None = None, fixtures=None) -> Task:
    """Read, check and type a task file: every value converted to SI, every name,
    unit, sign and expression checked where it is written.

    Parameters:
        path: the task file (YAML, at most 1 MB; read as a regular file only).
        overrides: values replaced before checking, written as in a task file: a bare
            name is a variable (``{"depth": "8 mm"}``), a dotted path any value
            (``{"scene.seed": "3"}``, ``{"controller.type": "implicit"}``).
        axes: the task axes, overriding those of the robot the file names (default: its
            declared axes, chamfer/robots.py).
        fixtures: name -> declared parameters (e.g. ``chamfer.scenes.catalog()``): also
            check the scene's fixture and parameter names (``chamfer validate`` does).

    Returns:
        The typed ``Task`` (states, detectors, controller, scene, scenarios), for ``Run``.

    Raises:
        TaskError: the first problem, as ``file:line:col: message`` (``.file``,
            ``.line``, ``.col``); the file is not run.

    Example::

        from chamfer.automata import load_task
        from chamfer.run import Run

        task = load_task("first_task.yaml", {"scene.seed": "7"})
        result = Run(task, seed=7).execute()
        print(result.outcome, result.sim_time)
    """
    file = str(path)
    return load_task_text(read_text(path, file), file, overrides, axes, fixtures)


def load_task_text(text: str, file: str = "<task>", overrides: dict[str, str] | None = None,
                   axes: tuple[str, ...] | None = None, fixtures=None) -> Task:
    """``load_task`` on a task file's text; ``file`` is the name its errors carry."""
    try:
        return _load(text, file, overrides, axes, fixtures)
    except RecursionError:  # a pathological nesting that slipped past the depth limits
        raise TaskError(file, 1, 1, "task file nested too deeply") from None


def _load(text, file, overrides, axes, fixtures) -> Task:
    root = parse_yaml(text, file)
    if root is None:
        raise TaskError(file, 1, 1, "empty task file")
    if not isinstance(root, MDict):
        raise TaskError(file, 1, 1, "a task file must be a mapping of sections (name, robot, states, ...)")
    includes = apply_includes(root, file)
    if overrides:
        apply_overrides(root, overrides)
    ctx = Ctx(file)
    ctx.check_keys(root, TOP_KEYS, "task file")
    for k in ("robot", "initial", "states", "controller"):
        if k not in root:
            raise TaskError(file, 1, 1, f"task file needs {k!r}")
    name = root["name"] if "name" in root else Path(file).stem
    if not isinstance(name, str):
        raise ctx.val_loc(root, "name").error("name must be a string")
    if "description" in root and not isinstance(root["description"], str):
        raise ctx.val_loc(root, "description").error("description must be a string (one line)")
    robot = ctx.string(root, "robot", "robot")
    try:
        spec = robots.resolve(robot)  # a name or an alias, as --robot
    except robots.UnknownRobot as e:
        raise ctx.val_loc(root, "robot").error(str(e)) from None
    robot = spec.name
    ctx.robot, ctx.max_torque = robot, spec.max_torque
    if axes is None:
        axes = spec.axes
    ctx.axes = tuple(axes)
    signals = signal_kinds(ctx.axes)
    controller = _controller(ctx, root)
    scene = parse_scene(ctx, root, fixtures)
    origin = _task_frame(ctx, root)
    start = {}
    if "start" in root:
        sm = ctx.mapping(root["start"], "start", ctx.val_loc(root, "start"))
        start = ctx.axis_values(sm, "length", "start")
    variables, vkinds, scene_variables, robot_variables = _variables(ctx, root, signals, scene)
    ctx.variables = dict(vkinds)
    ctx.names = {**signals, **vkinds}
    detectors = _detectors(ctx, root)
    templates = _templates(ctx, root)
    used: set[str] = set()
    states = parse_states(ctx, root["states"], ctx.val_loc(root, "states"), "", {}, templates, used)
    initial = ctx.string(root, "initial", "initial")
    if initial not in states:
        raise ctx.val_loc(root, "initial").error(
            f"initial state {initial!r} is not a top-level state ({', '.join(states)}){suggest(initial, states)}")
    for fin in REQUIRED_FINALS:
        if fin not in states or not states[fin].final:
            where = ctx.key_loc(root["states"], fin) if fin in states else ctx.key_loc(root, "states")
            raise where.error(f"missing final state {fin!r} (every task needs top-level "
                              f"'accept: {{final: true}}' and 'fault: {{final: true}}')")
    task = Task(name=name, robot=robot, axes=ctx.axes, controller=controller, scene=scene,
                task_frame=origin, start=start, variables=variables,
                variable_kinds=vkinds, detectors=detectors, initial=initial, states=states,
                scenarios=[], path=file, locs={k: root.kloc[k] for k in root},
                behaviours={k: templates.kloc[k] for k in templates} if templates else {},
                used_templates=used, includes=includes, scene_variables=scene_variables,
                robot_variables=robot_variables)
    resolve(task)
    check_determinism(task)
    task.scenarios = _scenarios(ctx, root, task)
    if "max_time" in root:
        task.max_time = ctx.value(root, "max_time", "time", "max_time", positive=True)
    return task
