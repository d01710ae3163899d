"""A MuJoCo model as Rerun entities: one entity per body, its geoms as shapes below it.

    world/<body>                Transform3D: the body's world pose (static bodies: logged
                                once, here; moving ones: over time, by the sink)
    world/<body>/<kind>         the body's primitives of one kind (boxes, cylinders,
                                capsules, ellipsoids), one instance per geom, posed in the
                                body's frame and labelled with the geom's name
    world/<body>/<geom>         Transform3D: a mesh or plane geom's pose in its body
                                (static), and the shape

Why a body's primitives share an entity: Rerun's cost is per entity (a chunk to build,
encode and index, ~0.3 ms to log at the start), not per instance, and fixtures built of
boxes and gears of teeth have dozens per body (sun_gear: 60 teeth on four bodies), which
made the scene the largest part of a short recording's cost. Meshes stay one entity each:
their vertices differ in number, and they are the parts a user names and looks for.

Shapes map one to one where Rerun has the primitive (box, cylinder, capsule, sphere,
ellipsoid), meshes become ``Mesh3D`` from the model's own vertices, the plane becomes a
quad. Sizes are MuJoCo's (half-sizes, radii, half-lengths) converted to Rerun's
conventions; units stay metres. Colours are the geom's rgba, or its material's when it
has one (MuJoCo's rule for a geom without explicit rgba; our scenes do not mix the two).

This module only reads the model: it shows the fixture as geometry, which is fine for a
viewer; nothing here goes back to the task program.
"""

from __future__ import annotations

import re

import mujoco
import numpy as np
import rerun as rr

# MuJoCo's own viewer hides geom groups 3-5 by default (collision-only or helper geoms).
VISIBLE_GROUPS = (0, 1, 2)
# Group 3 holds collision geometry a display mesh stands in for (scenes/display.py): the
# convex pieces of a user's mesh, the boxes of a hole. Shown on request, translucent,
# under each body's "collision" entity so the viewer can toggle them together.
COLLISION_GROUP = 3
COLLISION_ALPHA = 0.45
# A MuJoCo plane of size 0 is infinite; draw it this large (m, half-width).
INFINITE_PLANE = 2.0

_G = mujoco.mjtGeom


def entity_name(name: str) -> str:
    """A body or geom name as one entity path part (Rerun splits on '/')."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name) or "_"


def body_names(m: mujoco.MjModel) -> list[str]:
    names = []
    for b in range(m.nbody):
        n = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
        names.append(entity_name(n))
    return names


def body_path(names: list[str], b: int, root: str = "world") -> str:
    """Body 0 is MuJoCo's world: its geoms (the floor) sit directly under ``root``."""
    return root if b == 0 else f"{root}/{names[b]}"


def moving_bodies(m: mujoco.MjModel) -> list[int]:
    """Bodies whose pose can change: a joint on the body or on an ancestor, or mocap."""
    moving = [False] * m.nbody
    for b in range(1, m.nbody):  # parents come before children in MuJoCo's body order
        moving[b] = (m.body_jntnum[b] > 0 or m.body_mocapid[b] >= 0
                     or moving[m.body_parentid[b]])
    return [b for b in range(m.nbody) if moving[b]]


def xyzw(wxyz) -> np.ndarray:
    """MuJoCo quaternions are (w, x, y, z); Rerun's are (x, y, z, w)."""
    q = np.asarray(wxyz, dtype=float)
    return q[..., [1, 2, 3, 0]]


def geom_rgba(m: mujoco.MjModel, g: int) -> np.ndarray:
    rgba = m.mat_rgba[m.geom_matid[g]] if m.geom_matid[g] >= 0 else m.geom_rgba[g]
    return np.clip(np.round(np.asarray(rgba) * 255), 0, 255).astype(np.uint8)


def piece_colour(g: int) -> np.ndarray:
    """A translucent shade per collision piece (golden-angle hues: neighbours differ)."""
    import colorsys

    r, gr, b = colorsys.hsv_to_rgb((g * 0.618034) % 1.0, 0.65, 0.95)
    return np.round(np.array([r, gr, b, COLLISION_ALPHA]) * 255).astype(np.uint8)


# Primitives drawn as instances of one archetype per body and kind.
_KINDS = {int(_G.mjGEOM_BOX): "boxes", int(_G.mjGEOM_CYLINDER): "cylinders",
          int(_G.mjGEOM_CAPSULE): "capsules", int(_G.mjGEOM_SPHERE): "ellipsoids",
          int(_G.mjGEOM_ELLIPSOID): "ellipsoids"}
_SINGLES = (int(_G.mjGEOM_MESH), int(_G.mjGEOM_PLANE))


def primitives(m: mujoco.MjModel, kind: str, geoms: list[int], colours: list) -> object:
    """One archetype drawing ``geoms`` (all of ``kind``, on one body) in the body's frame."""
    size, pos = m.geom_size[geoms], m.geom_pos[geoms]
    quat = xyzw(m.geom_quat[geoms])
    common = {"quaternions": quat, "colors": np.array(colours), "fill_mode": "solid",
              "labels": [geom_name(m, g) for g in geoms], "show_labels": False}
    if kind == "boxes":
        return rr.Boxes3D(half_sizes=size[:, :3], centers=pos, **common)
    if kind == "cylinders":  # size = (radius, half-length), axis z, centred
        return rr.Cylinders3D(lengths=2 * size[:, 1], radii=size[:, 0], centers=pos, **common)
    if kind == "capsules":  # Rerun's capsule runs from its origin to +z: centre it
        axis = np.stack([_z_axis(q) for q in m.geom_quat[geoms]])
        return rr.Capsules3D(lengths=2 * size[:, 1], radii=size[:, 0],
                             translations=pos - axis * size[:, 1:2], **common)
    # spheres have one radius, ellipsoids three
    half = np.where(m.geom_type[geoms, None] == _G.mjGEOM_SPHERE, size[:, :1], size[:, :3])
    return rr.Ellipsoids3D(half_sizes=half, centers=pos, **common)


def _z_axis(wxyz) -> np.ndarray:
    """The third column of the rotation matrix of a (w, x, y, z) quaternion."""
    w, x, y, z = wxyz
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


def geom_archetype(m: mujoco.MjModel, g: int, colour=None):
    """The Rerun archetype for a mesh or plane geom ``g`` in its own frame (in ``colour``,
    else its own), or None for a type drawn as a primitive or not at all (height fields,
    SDFs)."""
    t, s = m.geom_type[g], m.geom_size[g]
    c = geom_rgba(m, g) if colour is None else colour
    if t == _G.mjGEOM_PLANE:
        hx = s[0] if s[0] > 0 else INFINITE_PLANE
        hy = s[1] if s[1] > 0 else INFINITE_PLANE
        v = [[-hx, -hy, 0], [hx, -hy, 0], [hx, hy, 0], [-hx, hy, 0]]
        return rr.Mesh3D(vertex_positions=v, triangle_indices=[[0, 1, 2], [0, 2, 3]],
                         vertex_normals=[[0, 0, 1]] * 4, albedo_factor=c)
    if t == _G.mjGEOM_MESH:
        mid = m.geom_dataid[g]
        va, vn = m.mesh_vertadr[mid], m.mesh_vertnum[mid]
        fa, fn = m.mesh_faceadr[mid], m.mesh_facenum[mid]
        return rr.Mesh3D(vertex_positions=m.mesh_vert[va:va + vn],
                         triangle_indices=m.mesh_face[fa:fa + fn], albedo_factor=c)
    return None


def geom_name(m: mujoco.MjModel, g: int) -> str:
    return entity_name(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}")


def log_scene(rec: rr.RecordingStream, m: mujoco.MjModel, d: mujoco.MjData,
              root: str = "world", show_collision: bool = False) -> dict[str, int]:
    """Log every visible geom once (static) and the pose of every body that cannot move;
    with ``show_collision`` also the collision geoms of group 3 (convex pieces), each in
    its own shade. A moving body's pose is the caller's to log over time (the sink's
    samples, its first at the start). Returns the logged shape entities with the number
    of geoms each draws.
    """
    rec.log(root, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    names = body_names(m)
    moving = set(moving_bodies(m))
    for b in range(1, m.nbody):
        if b not in moving:
            tf = rr.Transform3D(translation=d.xpos[b], quaternion=xyzw(d.xquat[b]))
            rec.log(body_path(names, b, root), tf, static=True)
    groups: dict[str, tuple[str, list[int], list]] = {}   # path -> (kind, geoms, colours)
    singles = []
    for g in range(m.ngeom):
        collision = show_collision and m.geom_group[g] == COLLISION_GROUP
        if not collision and (m.geom_group[g] not in VISIBLE_GROUPS or m.geom_rgba[g][3] == 0):
            continue
        colour = piece_colour(g) if collision else geom_rgba(m, g)
        parent = f"{body_path(names, m.geom_bodyid[g], root)}{'/collision' if collision else ''}"
        kind = _KINDS.get(int(m.geom_type[g]))
        if kind is not None:
            entry = groups.setdefault(f"{parent}/{kind}", (kind, [], []))
            entry[1].append(g)
            entry[2].append(colour)
        elif int(m.geom_type[g]) in _SINGLES:
            singles.append((parent, g, colour))
    logged = {}
    for path, (kind, geoms, colours) in groups.items():
        rec.log(path, primitives(m, kind, geoms, colours), static=True)
        logged[path] = len(geoms)
    for parent, g, colour in singles:
        path = f"{parent}/{geom_name(m, g)}"
        if path in logged:  # names are unique in MuJoCo; ours ("boxes", "geom7") may clash
            path = f"{path}_{g}"
        rec.log(path, rr.Transform3D(translation=m.geom_pos[g], quaternion=xyzw(m.geom_quat[g])),
                geom_archetype(m, g, colour), static=True)
        logged[path] = 1
    return logged
