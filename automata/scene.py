"""The task file's ``scene:`` section.

``fixture`` is a built-in builder's name (``peg_in_hole``, with ``params:``) or, like
``part``, a mapping naming the user's own file (``mesh: parts/peg.stl`` or ``mjcf:``).
The fixture names and parameters are checked against the builders' declared table,
which the caller passes in (``fixtures``: name -> {param: object with ``quantity``}):
this package knows nothing of how scenes are built. Paths are resolved against the file
that wrote them; every value is SI. docs/parts.md describes the mappings.
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any, Mapping

from .context import Ctx, show, suggest
from .schema import SceneSpec
from .source import MDict, MList
from .units import UnitError, describe, parse_quantity

SCENE_KEYS = ("fixture", "part", "seed", "params")
SOURCES = ("mesh", "mjcf")
MESH_SUFFIXES = (".stl", ".obj", ".ply")
UNITS = {"m": 1.0, "cm": 1e-2, "mm": 1e-3}
COLLISIONS = ("sectors", "coacd", "hull")   # scenes/convex.py
PART_KEYS = ("mesh", "mjcf", "units", "mass", "density", "friction", "collision", "sectors", "threshold",
             "color")
FIXTURE_KEYS = ("mesh", "mjcf", "units", "at", "uncertainty", "friction", "collision", "sectors",
                "threshold", "color", "depth")
UNCERTAINTY = {"x": "length", "y": "length", "rz": "angle"}
# what only a mesh takes: an MJCF is in metres (its <mesh scale=...> scales a mesh), brings
# its own colours and collides its geoms as written (scenes/mjcf.py)
MESH_ONLY = {"units": "an MJCF is in metres (scale a mesh with <mesh scale=\"0.001 0.001 0.001\">)",
             "density": "an MJCF's masses come from the file (or give mass:)",
             "collision": "an MJCF's geoms collide as the file writes them",
             "sectors": "an MJCF's geoms collide as the file writes them",
             "threshold": "an MJCF's geoms collide as the file writes them",
             "color": "an MJCF brings its own colours (rgba, materials)"}


def parse_scene(ctx: Ctx, root: MDict, fixtures: Mapping[str, Mapping[str, Any]] | None) -> SceneSpec:
    if "scene" not in root:
        return SceneSpec()
    m = ctx.mapping(root["scene"], "scene", ctx.val_loc(root, "scene"))
    ctx.check_keys(m, SCENE_KEYS, "scene")
    sc = SceneSpec()
    sc.locs["scene"] = m.loc
    if "fixture" in m:
        if isinstance(m["fixture"], MDict):
            sc.fixture_file = _file(ctx, m, "fixture", FIXTURE_KEYS, sc)
        else:
            sc.fixture = ctx.string(m, "fixture", "scene fixture")
            sc.locs["fixture"] = ctx.val_loc(m, "fixture")
            if fixtures is not None and sc.fixture not in fixtures:
                close = difflib.get_close_matches(sc.fixture, list(fixtures), n=1)
                hint = (f" (did you mean {close[0]!r}?)" if close else
                        f" (known: {', '.join(sorted(fixtures))}; or a mapping: {{mesh: FILE}})")
                raise sc.locs["fixture"].error(f"unknown fixture {sc.fixture!r}{hint}")
    if "part" in m:
        if not isinstance(m["part"], MDict):
            raise ctx.val_loc(m, "part").error(
                f"scene part must be a mapping such as {{mesh: parts/peg.stl, units: mm, mass: 0.2 kg}}, "
                f"got {show(m['part'])}")
        if sc.fixture_file is None:
            raise ctx.val_loc(m, "part").error(
                "a part from a file goes with a fixture from a file (fixture: {mesh: ...} or {mjcf: ...}); "
                "a built-in fixture brings its own part")
        sc.part = _file(ctx, m, "part", PART_KEYS, sc)
    elif sc.fixture_file is not None:
        raise m.loc.error("scene with a fixture from a file needs its part: {mesh: FILE, units: mm, mass: 0.2 kg}")
    if "seed" in m:
        v = m["seed"]
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise ctx.val_loc(m, "seed").error(f"scene seed must be an integer >= 0, got {show(v)}")
        sc.seed = v
    declared = None
    if fixtures is not None:
        declared = fixtures.get(sc.fixture) if sc.fixture else fixtures.get("files")
    if "params" in m:
        pm = ctx.mapping(m["params"], "scene params", ctx.val_loc(m, "params"))
        for k in pm:
            ctx.ident(pm, k, "scene parameter")
            if declared is not None and k not in declared:
                owner = f"fixture {sc.fixture!r}" if sc.fixture else "a scene from files"
                raise ctx.key_loc(pm, k).error(
                    f"unknown scene parameter {k!r} for {owner}{suggest(k, declared)} "
                    f"(known: {', '.join(sorted(declared))})")
            try:
                q = parse_quantity(pm[k])
            except UnitError as e:
                raise ctx.val_loc(pm, k).error(f"scene parameter {k!r}: {e}") from None
            want = getattr(declared.get(k), "quantity", None) if declared is not None else None
            if want and q.kind != want and not (q.kind == "number" and q.value == 0.0):
                raise ctx.val_loc(pm, k).error(  # a plain 0 fits any quantity
                    f"scene parameter {k!r} expects {describe(want)}, got {q.unit or 'a plain number'}")
            sc.params[k], sc.param_kinds[k] = q.value, q.kind
            sc.locs[f"params.{k}"] = ctx.val_loc(pm, k)
    return sc


def _file(ctx: Ctx, scene: MDict, which: str, keys, sc: SceneSpec) -> dict:
    """``part:`` or ``fixture:`` as a mapping, SI values and absolute paths."""
    m: MDict = scene[which]
    ctx.check_keys(m, keys, f"scene {which}")
    sc.locs[which] = m.loc
    src = ctx.one_of(m, SOURCES, f"scene {which}", "'mesh' (STL, OBJ, PLY) or 'mjcf'")
    out: dict[str, Any] = {"source": src}
    loc = ctx.val_loc(m, src)
    sc.locs[f"{which}.{src}"] = loc
    name = m[src]
    if not isinstance(name, str) or not name.strip():
        raise loc.error(f"scene {which} {src} must be a file name, got {show(name)}")
    path = Path(name)
    if not path.is_absolute():
        path = Path(loc.file).resolve().parent / path
    suffixes = MESH_SUFFIXES if src == "mesh" else (".xml",)
    if path.suffix.lower() not in suffixes:
        raise loc.error(f"scene {which} {src} {name!r}: expected a {' or '.join(suffixes)} file")
    if not path.is_file():
        raise loc.error(f"scene {which} {src} {name!r}: no such file ({path})")
    out["path"] = str(path)
    if src == "mjcf":
        for k in m:
            if k in MESH_ONLY:
                raise ctx.key_loc(m, k).error(f"scene {which} {k!r} applies to a mesh: {MESH_ONLY[k]}")
    units = m.get("units", "m")
    if not isinstance(units, str) or units not in UNITS:
        raise ctx.val_loc(m, "units").error(
            f"scene {which} units must be one of {', '.join(UNITS)}, got {show(units)}{suggest(units, UNITS)}")
    out["scale"] = UNITS[units]
    for key, kind in (("mass", "mass"), ("density", "density"), ("friction", "number"),
                      ("threshold", "number"), ("depth", "length")):
        if key in m:
            v = ctx.value(m, key, kind, f"scene {which} {key}")
            if not v > 0:
                raise ctx.val_loc(m, key).error(f"scene {which} {key} must be positive")
            out[key] = v
            sc.locs[f"{which}.{key}"] = ctx.val_loc(m, key)
    if "mass" in out and "density" in out:
        raise m.loc.error(f"scene {which}: give 'mass' or 'density', not both")
    if "friction" in out and out["friction"] > 5:
        raise ctx.val_loc(m, "friction").error(f"scene {which} friction {out['friction']:g}: expected 0-5")
    if "threshold" in out and out["threshold"] >= 1:
        raise ctx.val_loc(m, "threshold").error(
            f"scene {which} threshold (CoACD concavity, e.g. 0.02) must be below 1, got {out['threshold']:g}")
    if "sectors" in m:
        n = m["sectors"]
        if isinstance(n, bool) or not isinstance(n, int) or not 3 <= n <= 720:
            raise ctx.val_loc(m, "sectors").error(f"scene {which} sectors must be an integer 3-720, got {show(n)}")
        out["sectors"] = n
    if "collision" in m:
        out["collision"] = m["collision"]
    if out.get("collision", COLLISIONS[0]) not in COLLISIONS:
        raise ctx.val_loc(m, "collision").error(
            f"scene {which} collision must be one of {', '.join(COLLISIONS)}, got {show(m['collision'])}")
    if "color" in m:
        out["color"] = _color(ctx, m)
    if "at" in m:
        at = m["at"]
        if not isinstance(at, MList) or len(at) != 3:
            raise ctx.val_loc(m, "at").error(f"scene {which} at must be [x, y, z] lengths, got {show(at)}")
        out["at"] = [ctx.value(at, i, "length", f"scene {which} at") for i in range(3)]
    if "uncertainty" in m:
        um = ctx.mapping(m["uncertainty"], f"scene {which} uncertainty", ctx.val_loc(m, "uncertainty"))
        ctx.check_keys(um, tuple(UNCERTAINTY), f"scene {which} uncertainty")
        out["uncertainty"] = {}
        for k in um:
            v = ctx.value(um, k, UNCERTAINTY[k], f"scene {which} uncertainty {k}")
            if v < 0:
                raise ctx.val_loc(um, k).error(f"scene {which} uncertainty {k} must not be negative")
            out["uncertainty"][k] = v
    return out


def _color(ctx: Ctx, m: MDict) -> list[float]:
    c = m["color"]
    if not isinstance(c, MList) or len(c) not in (3, 4) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v <= 1 for v in c):
        raise ctx.val_loc(m, "color").error(f"color must be [r, g, b] (or with alpha), each 0-1, got {show(c)}")
    return [float(v) for v in c] + ([1.0] if len(c) == 3 else [])
