"""A MuJoCo model as Rerun entities: one entity per body, its geoms as primitives below it.

    world/<body>            Transform3D: the body's world pose (static bodies: logged once;
                            moving ones: over time, by the sink)
    world/<body>/<geom>     Transform3D: the geom's pose in its body (static), and the shape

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


def geom_archetype(m: mujoco.MjModel, g: int, colour=None):
    """The Rerun archetype for geom ``g`` in its own frame (in ``colour``, else its own),
    or None for a type we do not draw (height fields, SDFs)."""
    t, s = m.geom_type[g], m.geom_size[g]
    c = geom_rgba(m, g) if colour is None else colour
    if t == _G.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[s[:3]], colors=[c], fill_mode="solid")
    if t == _G.mjGEOM_CYLINDER:  # size = (radius, half-length), axis z, centred
        return rr.Cylinders3D(lengths=[2 * s[1]], radii=[s[0]], colors=[c], fill_mode="solid")
    if t == _G.mjGEOM_CAPSULE:  # Rerun's capsule runs from the origin to +z: centre it
        return rr.Capsules3D(lengths=[2 * s[1]], radii=[s[0]], translations=[[0, 0, -s[1]]],
                             colors=[c], fill_mode="solid")
    if t == _G.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[s[0]] * 3], colors=[c], fill_mode="solid")
    if t == _G.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[s[:3]], colors=[c], fill_mode="solid")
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


def log_scene(rec: rr.RecordingStream, m: mujoco.MjModel, d: mujoco.MjData,
              root: str = "world", show_collision: bool = False) -> list[str]:
    """Log every visible geom once (static) and every body's present pose; with
    ``show_collision`` also the collision geoms of group 3 (convex pieces), each in its
    own shade.

    Static bodies get a static pose; moving ones get their pose at the present time of
    ``rec`` (the caller sets sim_time/tick), the sink logs the rest. Returns the logged
    geom entity paths.
    """
    rec.log(root, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    names = body_names(m)
    moving = set(moving_bodies(m))
    for b in range(1, m.nbody):
        tf = rr.Transform3D(translation=d.xpos[b], quaternion=xyzw(d.xquat[b]))
        rec.log(body_path(names, b, root), tf, static=b not in moving)
    paths, used = [], set()
    for g in range(m.ngeom):
        collision = show_collision and m.geom_group[g] == COLLISION_GROUP
        if not collision and (m.geom_group[g] not in VISIBLE_GROUPS or m.geom_rgba[g][3] == 0):
            continue
        arch = geom_archetype(m, g, piece_colour(g) if collision else None)
        if arch is None:
            continue
        name = entity_name(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}")
        if name in used:  # names are unique in MuJoCo, but unnamed ones may clash with ours
            name = f"{name}_{g}"
        used.add(name)
        path = f"{body_path(names, m.geom_bodyid[g], root)}/{'collision/' if collision else ''}{name}"
        rec.log(path, rr.Transform3D(translation=m.geom_pos[g], quaternion=xyzw(m.geom_quat[g])),
                arch, static=True)
        paths.append(path)
    return paths
