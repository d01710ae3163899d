"""The user's own part and fixture, from mesh files (STL, OBJ, PLY) or MJCF.

``FromFiles`` is a fixture builder (scenes/fixture.py) whose part and fixture come from
the task file's ``scene.part`` and ``scene.fixture`` mappings (automata/scene.py):

  part     its mesh's origin is the tool point, +z from the tip toward the flange; the
           mesh's highest point is put on the robot's mount. Mass from ``mass`` (inertia
           from the mesh at uniform density) or ``density`` (default aluminium).
  fixture  its mesh's origin is the centre of its opening on its top face; it goes to
           the task frame's origin + ``at`` + an offset drawn uniformly from
           ``uncertainty`` {x, y, rz} with the scene's seed (the scene's truth: the
           program never sees it), welded to the world.

MuJoCo collides each mesh geom as its convex hull, so each mesh is decomposed into
convex pieces (scenes/convex.py) that collide, hidden in group 3, while the original
mesh is shown (visual only). The fidelity pre-flight (scenes/fidelity.py) then measures
the clearance along the insertion path as drawn and as built.

Bad input raises ``PartError`` naming the mapping key it comes from ("fixture.mesh"),
so the caller can point at the line of the task file.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import trimesh

from . import convex, display, fidelity
from .base import ALUMINIUM_DENSITY, FIXTURE_BODY, PART_BIT, TOOL_SITE, _g6, contact_class, tool_mount
from .fixture import Fixture, Param

PART_RGBA = [0.75, 0.75, 0.80, 1.0]
FIXTURE_RGBA = [0.55, 0.45, 0.35, 1.0]
MAX_SIZE = 1.0      # m: larger than either robot's reach (AdeptOne 0.8 m, Gen3 Lite 0.76 m)
MIN_SIZE = 0.001    # m: a part smaller than this is a unit mistake (mm read as m, or m as mm)


class PartError(ValueError):
    """Bad part or fixture input; ``key`` is where the task file wrote it (``part.mesh``)."""

    def __init__(self, key: str, message: str):
        super().__init__(message)
        self.key = key


def load_mesh(spec: dict, which: str) -> trimesh.Trimesh:
    """The mesh of a part or fixture mapping, scaled to metres and checked."""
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


def inertia(mesh: trimesh.Trimesh, mass: float, extra_mass: float = 0.0, extra_at=(0.0, 0.0, 0.0),
            extra_radius: float = 0.03):
    """COM and principal inertia (diagonal, with its frame as a quaternion w x y z) of the
    mesh at uniform density plus a ball of ``extra_mass`` at ``extra_at`` (the gripper)."""
    m = mesh.copy()
    m.density = mass / m.volume
    c_p, c_g = np.asarray(m.center_mass, float), np.asarray(extra_at, float)
    com = (mass * c_p + extra_mass * c_g) / (mass + extra_mass)

    def shift(mm, d):  # parallel axis
        d = np.asarray(d, float)
        return mm * (d @ d * np.eye(3) - np.outer(d, d))

    tensor = (m.moment_inertia + shift(mass, c_p - com)
              + 0.4 * extra_mass * extra_radius ** 2 * np.eye(3) + shift(extra_mass, c_g - com))
    values, vectors = np.linalg.eigh(tensor)
    if np.linalg.det(vectors) < 0:
        vectors[:, 0] *= -1
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, vectors.ravel())
    return com, np.maximum(values, 1e-12), quat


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

    def __init__(self, params, seed, task_frame_origin, robot="adeptone", *, part: dict, fixture: dict):
        super().__init__(params, seed, task_frame_origin, robot)
        self.part_spec, self.fixture_spec = part, fixture
        if part.get("source") != "mesh" or fixture.get("source") != "mesh":
            which = "part" if part.get("source") != "mesh" else "fixture"
            raise PartError(f"{which}.mjcf", "mjcf parts and fixtures are not supported yet: export a mesh "
                                             "(STL, OBJ, PLY)")

    def rebuilder(self):
        return lambda robot: FromFiles(self.p, self.seed, self.origin, robot, part=self.part_spec,
                                       fixture=self.fixture_spec).build()

    def prepare(self, rng):
        ps, fs = self.part_spec, self.fixture_spec
        self.part_mesh = load_mesh(ps, "part")
        self.fixture_mesh = load_mesh(fs, "fixture")
        # a held part is convex or nearly (a peg, a keyed shaft): CoACD finds its few pieces
        self.part_pieces = convex.pieces(self.part_mesh, settings(ps, method="coacd"), Path(ps["path"]).name)
        # as few wedges as keep the opening within three quarters of the allowance (each
        # piece in contact costs a contact to solve, every tick)
        drawn = fidelity.clearance(self.part_mesh, [], self.fixture_mesh, [], fs.get("depth")).drawn
        self.sectors = fidelity.sectors_for(self.part_mesh, drawn, 0.75 * self.p["max_narrowing"]) \
            if drawn > 0 else convex.DEFAULT_SECTORS
        self.fixture_pieces = convex.pieces(self.fixture_mesh, settings(fs, self.sectors), Path(fs["path"]).name)
        u = fs.get("uncertainty", {})
        x, y, rz = u.get("x", 0.0), u.get("y", 0.0), u.get("rz", 0.0)
        d = rng.uniform(-1.0, 1.0, size=3) * np.array([x, y, rz])  # x, y, rz: always three draws
        self.offset, self.yaw = d[:2], float(d[2])
        self.fixture_pos = self.origin + np.asarray(fs.get("at", [0.0, 0.0, 0.0]), float) + np.r_[self.offset, 0.0]

    def add_part(self, spec):
        ps, mesh = self.part_spec, self.part_mesh
        mount_body, mount_pos = tool_mount(spec)
        top = float(mesh.bounds[1][2])
        if top <= 0:
            raise PartError("part.mesh", f"{Path(ps['path']).name}: the mesh lies below its origin "
                                         "(the tool point is the tip; +z points to the flange)")
        body = mount_body.add_body(name=self.part_body, pos=(mount_pos - [0.0, 0.0, top]).tolist())
        part_mass = ps.get("mass", ps.get("density", ALUMINIUM_DENSITY) * mesh.volume)
        grip = self.p["gripper_mass"]
        com, diag, quat = inertia(mesh, part_mass, grip, (0.0, 0.0, top))
        body.explicitinertial = True
        body.mass = _g6(part_mass + grip)
        body.ipos = [_g6(v) for v in com]
        body.iquat = [_g6(v) for v in quat]
        body.inertia = [_g6(v) for v in diag]
        add_mesh_geoms(spec, body, "part", mesh, self.part_pieces, ps.get("color", PART_RGBA),
                       1 | PART_BIT, 1, ps.get("friction"))
        body.add_site(name=TOOL_SITE, pos=[0.0, 0.0, 0.0], size=[0.004, 0, 0])
        return body.mass

    def add_fixture(self, spec):
        fs = self.fixture_spec
        quat = [math.cos(0.5 * self.yaw), 0.0, 0.0, math.sin(0.5 * self.yaw)]
        body = spec.worldbody.add_body(name=FIXTURE_BODY, pos=self.fixture_pos.tolist(), quat=quat)
        body.explicitinertial = True
        body.mass, body.inertia = 1.0, [0.01, 0.01, 0.01]
        # contype 0: only the part tests the fixture (scenes/base.py: PART_BIT)
        add_mesh_geoms(spec, body, "fixture", self.fixture_mesh, self.fixture_pieces,
                       fs.get("color", FIXTURE_RGBA), 0, PART_BIT, fs.get("friction"))

    def truth(self, m):
        return {
            "fixture_pos": self.fixture_pos,          # the fixture frame's origin, world
            "fixture_offset": self.offset,            # drawn x, y offset from origin + at
            "fixture_yaw": self.yaw,                  # drawn rz
            "part_mass": self.part_mass - self.p["gripper_mass"],   # the part alone
            "carried_mass": self.part_mass,                        # part + gripper
            "part_length": float(self.part_mesh.bounds[1][2]),
            "pieces": {"part": len(self.part_pieces), "fixture": len(self.fixture_pieces)},
        }

    def check(self, m, d, truth):
        ps, fs = self.part_spec, self.fixture_spec
        report = fidelity.clearance(self.part_mesh, self.part_pieces, self.fixture_mesh, self.fixture_pieces,
                                    depth=fs.get("depth"))
        truth["clearance_drawn"], truth["clearance_built"] = report.drawn, report.built
        truth["insertion_depth"] = report.depth
        names = f"part {Path(ps['path']).name} in fixture {Path(fs['path']).name}"
        if report.drawn <= 0:
            raise PartError("fixture.mesh", f"{names}: the part does not enter the opening as drawn "
                                            f"(the part's axis is the fixture's z axis at its origin, "
                                            f"yaw 0: see docs/parts.md, frames)")
        narrowed = 1.0 - report.built / report.drawn
        if report.built <= 0 or narrowed > self.p["max_narrowing"]:
            s = settings(fs, self.sectors)
            how = {"sectors": f"more sectors (fixture sectors: {2 * s.sectors}; now {s.sectors})",
                   "coacd": f"collision: sectors, or a smaller CoACD threshold (now {s.threshold:g})",
                   "hull": "collision: sectors (one convex hull fills the opening)"}[s.method]
            built = "closed" if report.built <= 0 else f"{report.built * 1e3:.3f} mm"
            raise PartError("fixture.mesh", f"{names}: clearance drawn {report.drawn * 1e3:.3f} mm, "
                                            f"built {built} ({s.method}, {len(self.fixture_pieces)} pieces; "
                                            f"at most {self.p['max_narrowing']:.0%} narrower allowed): use {how}")


def build_from_files(params, seed, task_frame_origin, robot, part: dict, fixture: dict):
    return FromFiles(params, seed, task_frame_origin, robot, part=part, fixture=fixture).build()
