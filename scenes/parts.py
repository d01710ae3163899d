"""The user's own part and fixture, from mesh files (STL, OBJ, PLY) or MJCF.

``FromFiles`` is a fixture builder (scenes/fixture.py) whose part and fixture come from
the task file's ``scene.part`` and ``scene.fixture`` mappings (automata/scene.py):

  part     its origin is the tool point, +z from the tip toward the flange; its highest
           point is put on the robot's mount. A mesh's mass from ``mass`` (inertia from
           the mesh at uniform density) or ``density`` (default aluminium); an MJCF's
           from the file, or ``mass`` (the file's distribution, scaled).
  fixture  its origin is the centre of its opening on its top face; it goes to the task
           frame's origin + ``at`` + an offset drawn uniformly from ``uncertainty``
           {x, y, rz} with the scene's seed (the scene's truth: the program never sees
           it), ``at`` and the offset in the task frame, turned with its yaw. A mesh is
           welded to the world; an MJCF's bodies are welded or free as the file says.

A source is a ``MeshSource`` (here) or an MJCF (scenes/mjcf.py), each with its shape as
drawn and as MuJoCo collides it (``drawn``, ``built``, in its own frame). MuJoCo collides
each mesh geom as its convex hull, so a mesh is decomposed into convex pieces
(scenes/convex.py) that collide, hidden in group 3, while the original mesh is shown
(visual only); an MJCF's geoms collide as the file wrote them. The fidelity pre-flight
(scenes/fidelity.py) then measures the clearance along the insertion path as drawn and
as built.

Bad input raises ``PartError`` naming the mapping key it comes from ("fixture.mesh"),
so the caller can point at the line of the task file.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from . import convex, display, fidelity, preflight
from .base import (ALUMINIUM_DENSITY, FIXTURE_BODY, MAX_SIZE, MIN_SIZE, PART_BIT, TOOL_SITE, PartError, _g6,
                   contact_class, tool_mount)
from .fixture import Fixture, Param
from .mjcf import MjcfSource

if TYPE_CHECKING:  # trimesh (and the scipy it imports) load when a mesh is made
    import trimesh

PART_RGBA = [0.75, 0.75, 0.80, 1.0]
FIXTURE_RGBA = [0.55, 0.45, 0.35, 1.0]


def load_mesh(spec: dict, which: str) -> trimesh.Trimesh:
    """The mesh of a part or fixture mapping, scaled to metres and checked."""
    import trimesh

    path, key = Path(spec["path"]), f"{which}.mesh"
    try:
        mesh = trimesh.load(path, force="mesh", process=True)
    except Exception as e:  # noqa: BLE001 - trimesh raises many types for a bad file
        raise PartError(key, f"{path.name}: cannot read the mesh ({type(e).__name__}: {e})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise PartError(key, f"{path.name}: the mesh is empty")
    mesh.apply_scale(spec["scale"])
    size = float(np.max(mesh.extents))
    unit = "mm" if spec["scale"] == 1e-3 else "m" if spec["scale"] == 1.0 else "cm"
    if size > MAX_SIZE:
        raise PartError(key, f"{path.name}: {size:.3g} m across in units: {unit}, larger than the "
                             f"robot's reach (is it in mm? units: mm)")
    if size < MIN_SIZE:
        raise PartError(key, f"{path.name}: {size * 1e3:.3g} mm across in units: {unit} "
                             f"(is it in metres? units: m)")
    if not mesh.is_watertight or not mesh.is_winding_consistent:
        raise PartError(key, f"{path.name}: the mesh is not a closed manifold (open edges or "
                             f"inconsistent faces): export a solid, or repair it (e.g. trimesh.repair)")
    if mesh.volume <= 0:
        mesh.invert()  # inside-out: the faces wound the other way
    return mesh


def settings(spec: dict, sectors: int = convex.DEFAULT_SECTORS, method: str = "sectors") -> convex.Settings:
    return convex.Settings(method=spec.get("collision", method),
                           sectors=int(spec.get("sectors", sectors)),
                           threshold=spec.get("threshold", convex.DEFAULT_THRESHOLD))


def add_mesh_geoms(spec: mujoco.MjSpec, body: mujoco.MjsBody, name: str, mesh: trimesh.Trimesh,
                   pieces: list[trimesh.Trimesh], rgba, contype: int, conaffinity: int,
                   friction: float | None) -> None:
    """The original mesh (shown) and its convex pieces (colliding, hidden)."""
    cls = contact_class(spec)
    for k, piece in enumerate(pieces):
        mname = f"{name}_c{k}"
        spec.add_mesh(name=mname, uservert=np.asarray(piece.vertices, float).ravel().tolist(),
                      userface=np.asarray(piece.faces, int).ravel().tolist())
        geom = body.add_geom(cls, name=mname, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mname,
                             contype=contype, conaffinity=conaffinity, rgba=list(rgba), mass=0.0)
        if friction is not None:
            geom.friction = [friction, geom.friction[1], geom.friction[2]]
        display.hide(geom)
    display.attach(spec, body, f"{name}_mesh", mesh, rgba)


def mesh_inertia(mesh: trimesh.Trimesh, mass: float):
    """Centre of mass and inertia tensor about it of ``mesh`` at uniform density."""
    m = mesh.copy()
    m.density = mass / m.volume
    return np.asarray(m.center_mass, float), np.asarray(m.moment_inertia, float)


def inertia(mass: float, com, tensor, extra_mass: float = 0.0, extra_at=(0.0, 0.0, 0.0),
            extra_radius: float = 0.03):
    """COM and principal inertia (diagonal, with its frame as a quaternion w x y z) of a
    part (``mass``, ``com``, ``tensor`` about its com) plus a ball of ``extra_mass`` at
    ``extra_at`` (the gripper)."""
    c_p, c_g = np.asarray(com, float), np.asarray(extra_at, float)
    c = (mass * c_p + extra_mass * c_g) / (mass + extra_mass)

    def shift(mm, d):  # parallel axis
        d = np.asarray(d, float)
        return mm * (d @ d * np.eye(3) - np.outer(d, d))

    total = (np.asarray(tensor, float) + shift(mass, c_p - c)
             + 0.4 * extra_mass * extra_radius ** 2 * np.eye(3) + shift(extra_mass, c_g - c))
    values, vectors = np.linalg.eigh(total)
    if np.linalg.det(vectors) < 0:
        vectors[:, 0] *= -1
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, vectors.ravel())
    return c, np.maximum(values, 1e-12), quat


class MeshSource:
    """A part or fixture from a mesh file: read, checked, and made of convex pieces
    (``drawn`` the mesh, ``built`` its pieces; both in its own frame)."""

    def __init__(self, spec: dict, which: str):
        self.spec, self.which, self.free = spec, which, []
        self.key = f"{which}.mesh"

    @property
    def label(self) -> str:
        return Path(self.spec["path"]).name

    def load(self, part=None, max_narrowing: float = 0.2) -> "MeshSource":
        """The mesh and its pieces. A fixture's wedges, unless the task file gives
        ``sectors``, are as few as keep the opening (around ``part``, the held part's
        source) within three quarters of ``max_narrowing`` (each piece in contact costs a
        contact to solve, every tick); if the pieces narrow it more than
        ``max_narrowing`` (a corner inside a wedge: its hull cuts a chord across it),
        the next multiple of 8 (wedge edges on the axes and diagonals, where a square
        hole's corners and a keyway lie), then twice as many, up to 128."""
        s = self.spec
        self.drawn = load_mesh(s, self.which)
        self.report = None
        if self.which == "part":
            # a held part is convex or nearly (a peg, a keyed shaft): CoACD finds its few pieces
            self.settings = settings(s, method="coacd")
            self.mass = s.get("mass", s.get("density", ALUMINIUM_DENSITY) * self.drawn.volume)
            self.com, self.tensor = mesh_inertia(self.drawn, self.mass)
            self.built = convex.pieces(self.drawn, self.settings, self.label)
            return self
        depth = s.get("depth")
        alone = fidelity.clearance(part.drawn, [], self.drawn, [], depth) if part is not None else None
        drawn = alone.drawn if alone is not None else 0
        n0 = fidelity.sectors_for(part.drawn, drawn, 0.75 * max_narrowing) if drawn > 0 else convex.DEFAULT_SECTORS
        chosen = drawn > 0 and "sectors" not in s and s.get("collision", "sectors") == "sectors"
        for n in _sector_counts(n0) if chosen else [n0]:
            self.settings = settings(s, n)
            self.built = convex.pieces(self.drawn, self.settings, self.label)
            if chosen:
                self.report = fidelity.clearance(part.drawn, part.built, self.drawn, self.built, depth,
                                                 alone.path)
                if self.report.built > 0 and 1.0 - self.report.built / self.report.drawn <= max_narrowing:
                    break
        return self

    def attach(self, spec, body, world_frame, contact) -> list:
        contype, conaffinity = (1 | PART_BIT, 1) if self.which == "part" else (0, PART_BIT)
        rgba = self.spec.get("color", PART_RGBA if self.which == "part" else FIXTURE_RGBA)
        add_mesh_geoms(spec, body, self.which, self.drawn, self.built, rgba, contype, conaffinity,
                       self.spec.get("friction"))
        return []

    def fix(self) -> str:
        """How to keep the clearance (for the pre-flight's refusal)."""
        s = self.settings
        return {"sectors": f"more sectors ({self.which} sectors: {2 * s.sectors}; now {s.sectors})",
                "coacd": f"collision: sectors, or a smaller CoACD threshold (now {s.threshold:g})",
                "hull": "collision: sectors (one convex hull fills the opening)"}[s.method]

    def describe(self) -> str:
        return f"{self.settings.method}, {len(self.built)} pieces"


def _body(m, name: str) -> int:
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)


def _sector_counts(n0: int, most: int = 128) -> list[int]:
    """n0, then the next multiple of 8, then doublings of it up to ``most``."""
    out, n = [n0], -(-n0 // 8) * 8
    while n <= most:
        if n != n0:
            out.append(n)
        n *= 2
    return out


class _Mjcf(MjcfSource):
    """An MJCF part or fixture with MeshSource's interface (scenes/mjcf.py)."""

    @classmethod
    def of(cls, spec: dict, which: str) -> "_Mjcf":
        return cls(Path(spec["path"]), which, spec.get("friction"))

    @property
    def label(self) -> str:
        return self.path.name

    def load(self, part=None, max_narrowing: float = 0.2) -> "_Mjcf":
        return super().load()

    def fix(self) -> str:
        return ("convex collision geoms that keep the opening (MuJoCo collides a mesh geom as its convex "
                f"hull: split it into convex pieces, or give the mesh as {self.which}: {{mesh: FILE}} and "
                "Chamfer splits it)")

    def describe(self) -> str:
        return f"the MJCF's {len(self.built)} colliding geoms"


def source(spec: dict, which: str):
    return MeshSource(spec, which) if spec.get("source") == "mesh" else _Mjcf.of(spec, which)


# The loaded part and fixture of each (part mapping, fixture mapping, max_narrowing), with
# the files they were read from and those files' (size, mtime): a sweep or a test worker
# builds one scene per seed, and only the fixture's placement depends on the seed. The
# least recently used go beyond a few: a tuning study that varies a part's mapping makes a new
# key per candidate, each holding its meshes and convex pieces.
_LOADED: dict[str, tuple] = {}
_LOADED_MAX = 8


def _stamps(paths) -> tuple:
    out = []
    for f in paths:
        try:
            st = os.stat(f)
        except OSError:
            return ()   # a file gone: never a hit (the load reports it)
        out.append((str(f), st.st_size, st.st_mtime_ns))
    return tuple(out)


def _files(src) -> list[str]:
    """The files a loaded source was read from: its own, and an MJCF's meshes and textures."""
    spec = getattr(src, "spec", None)
    own = [str(src.path if isinstance(spec, mujoco.MjSpec) else Path(src.spec["path"]))]
    if isinstance(spec, mujoco.MjSpec):
        own += [a.file for a in (*spec.meshes, *spec.textures, *spec.hfields) if getattr(a, "file", "")]
    return own


def loaded(part_spec: dict, fixture_spec: dict, max_narrowing: float):
    """(part, fixture): the two sources loaded (read, checked, split into convex pieces,
    the fixture's sectors chosen), once per process while their files are unchanged.
    Nothing after the load changes a source (``attach`` copies an MJCF's spec), so the
    scenes of every seed share them."""
    key = json.dumps([part_spec, fixture_spec, max_narrowing], sort_keys=True, default=str)
    hit = _LOADED.get(key)
    if hit is not None and hit[2] and _stamps(f for f, _, _ in hit[2]) == hit[2]:
        _LOADED[key] = _LOADED.pop(key)   # the newest again
        return hit[0], hit[1]
    part = source(part_spec, "part").load()
    fixture = source(fixture_spec, "fixture").load(part, max_narrowing)
    _LOADED.pop(key, None)   # a stale entry: re-inserted as the newest
    while len(_LOADED) >= _LOADED_MAX:
        del _LOADED[next(iter(_LOADED))]
    _LOADED[key] = (part, fixture, _stamps([*_files(part), *_files(fixture)]))
    return part, fixture


class FromFiles(Fixture):
    """A scene whose part and fixture come from the user's files."""

    name = "files"
    part_body = "part"
    params = {
        "max_narrowing": Param("number", 0.2, "largest fraction by which the collision geometry may "
                                              "narrow the drawn clearance (fidelity pre-flight)"),
        # What the passive compliance carries below its springs besides the part: the
        # gripper and its fingers, a ball at the part's top. It matters to the contact: a
        # 24 g peg alone sinks 0.5 mm into a 1 mm rim at under 3 N (MuJoCo's soft
        # constraint scales with the mass it acts on) and never reads as contact.
        "gripper_mass": Param("mass", 0.2, "mass the wrist compliance carries besides the part (gripper, fingers)"),
    }

    def __init__(self, params, seed, task_frame_origin, robot="adeptone", *, part: dict, fixture: dict,
                 task_frame_yaw: float = 0.0):
        super().__init__(params, seed, task_frame_origin, robot)
        self.part_spec, self.fixture_spec = part, fixture
        self.frame_yaw = float(task_frame_yaw)

    def rebuilder(self):
        return lambda robot: FromFiles(self.p, self.seed, self.origin, robot, part=self.part_spec,
                                       fixture=self.fixture_spec, task_frame_yaw=self.frame_yaw).build()

    def prepare(self, rng):
        fs = self.fixture_spec
        self.part, self.fixture = loaded(self.part_spec, fs, self.p["max_narrowing"])
        u = fs.get("uncertainty", {})
        x, y, rz = u.get("x", 0.0), u.get("y", 0.0), u.get("rz", 0.0)
        d = rng.uniform(-1.0, 1.0, size=3) * np.array([x, y, rz])  # x, y, rz: always three draws
        self.offset, self.yaw = d[:2], float(d[2])
        # at and the offset are in the task frame: turned with it about z
        c, s = math.cos(self.frame_yaw), math.sin(self.frame_yaw)
        local = np.asarray(fs.get("at", [0.0, 0.0, 0.0]), float) + np.r_[self.offset, 0.0]
        self.fixture_pos = self.origin + np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ local

    def add_part(self, spec):
        part = self.part
        mount_body, mount_pos = tool_mount(spec)
        top = float(part.drawn.bounds[1][2])
        if top <= 0:
            raise PartError(part.key, f"{part.label}: the part lies below its origin "
                                      "(the tool point is the tip; +z points to the flange)")
        body = mount_body.add_body(name=self.part_body, pos=(mount_pos - [0.0, 0.0, top]).tolist())
        part_mass = self.part_spec.get("mass", part.mass)
        if not part_mass > 0:
            raise PartError(part.key, f"{part.label}: the part has no mass (give mass: in its mapping)")
        tensor = part.tensor * (part_mass / part.mass)   # a given mass: the same distribution
        grip = self.p["gripper_mass"]
        com, diag, quat = inertia(part_mass, part.com, tensor, grip, (0.0, 0.0, top))
        body.explicitinertial = True
        body.mass = _g6(part_mass + grip)
        body.ipos = [_g6(v) for v in com]
        body.iquat = [_g6(v) for v in quat]
        body.inertia = [_g6(v) for v in diag]
        for b in part.attach(spec, body, None, contact_class(spec)):
            # the part body carries the whole part's inertia (pinocchio reads explicit
            # inertials only): the file's own bodies are welded to it, massless
            b.explicitinertial = True
            b.mass, b.ipos, b.inertia = 0.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        body.add_site(name=TOOL_SITE, pos=[0.0, 0.0, 0.0], size=[0.004, 0, 0])
        return body.mass

    def add_fixture(self, spec):
        yaw = self.frame_yaw + self.yaw
        quat = [math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)]
        pos = self.fixture_pos.tolist()
        body = spec.worldbody.add_body(name=FIXTURE_BODY, pos=pos, quat=quat)
        body.explicitinertial = True
        body.mass, body.inertia = 1.0, [0.01, 0.01, 0.01]
        loose = spec.worldbody.add_frame(pos=pos, quat=quat) if self.fixture.free else None
        # a mesh fixture: contype 0, only the part tests it (scenes/base.py: PART_BIT)
        self.fixture.attach(spec, body, loose, contact_class(spec))

    def loose_bodies(self):
        return [f"fixture/{name}" for name in self.fixture.free]

    def truth(self, m):
        return {
            "fixture_pos": self.fixture_pos,          # the fixture frame's origin, world
            "fixture_offset": self.offset,            # drawn x, y offset from origin + at, task frame
            "fixture_yaw": self.yaw,                  # drawn rz, from the task frame's yaw
            "part_mass": self.part_mass - self.p["gripper_mass"],   # the part alone
            "carried_mass": self.part_mass,                        # part + gripper
            "part_length": float(self.part.drawn.bounds[1][2]),
            "pieces": {"part": len(self.part.built), "fixture": len(self.fixture.built)},
            "loose": self.loose_bodies(),
        }

    def check(self, m, d, truth):
        part, fixture = self.part, self.fixture
        welded = preflight.collidable_geoms(m, preflight.subtree_bodies(m, _body(m, FIXTURE_BODY)))
        for name in self.loose_bodies():  # a free body starting inside the fixture: MuJoCo would launch it
            bad = preflight.penetrations(m, d, preflight.collidable_geoms(m, [_body(m, name)]), welded, 1e-5)
            if bad:
                raise PartError(fixture.key, f"{fixture.label}: free body {name[len('fixture/'):]!r} starts "
                                             f"{bad[0][2] * 1e3:.2f} mm inside the fixture's welded geoms")
        report = getattr(fixture, "report", None)
        if report is None:  # kept on the (shared) source: the same part, files and depth
            report = fixture.report = fidelity.clearance(
                part.drawn, part.built, fixture.drawn, fixture.built, depth=self.fixture_spec.get("depth"))
        truth["clearance_drawn"], truth["clearance_built"] = report.drawn, report.built
        truth["insertion_depth"] = report.depth
        names = f"part {part.label} in fixture {fixture.label}"
        if report.drawn <= 0:
            raise PartError(fixture.key, f"{names}: the part does not enter the opening as drawn "
                                         f"(the part's axis is the fixture's z axis at its origin, "
                                         f"yaw 0: see docs/parts.md, frames)")
        narrowed = 1.0 - report.built / report.drawn
        if report.built <= 0 or narrowed > self.p["max_narrowing"]:
            built = "closed" if report.built <= 0 else f"{report.built * 1e3:.3f} mm"
            raise PartError(fixture.key, f"{names}: clearance drawn {report.drawn * 1e3:.3f} mm, "
                                         f"built {built} ({fixture.describe()}; "
                                         f"at most {self.p['max_narrowing']:.0%} narrower allowed): "
                                         f"use {fixture.fix()}")
