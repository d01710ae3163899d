"""Display meshes: fixtures as they look, built with trimesh from their 2-D profiles.

The collision geometry of holes, slots and teeth is primitive boxes (MuJoCo collides a
mesh as its convex hull; see scenes/geometry.py). Boxes make a poor picture: a round hole
shows as a 24-gon of overlapping slabs. So a fixture also carries its true outline,
extruded by trimesh, as a *visual-only* geom (contype 0, conaffinity 0, massless: the
body's inertial is explicit), and its collision boxes go to group 3, which MuJoCo's
viewer and our Rerun scene both leave out. Physics never sees the mesh.

Profiles are shapely polygons (holes are polygon interiors), so a keyed slot or a gear
ring is a few lines: ``plate_profile(w, d, [circle(...), slot(...)])``.
"""

from __future__ import annotations

import contextlib
import contextvars
from typing import TYPE_CHECKING

import mujoco
import numpy as np
import shapely.affinity
import shapely.geometry as sg
import shapely.ops

if TYPE_CHECKING:  # trimesh (and the scipy it imports) load when a mesh is made
    import trimesh

COLLISION_GROUP = 3   # hidden in MuJoCo's viewer by default, and in chamfer.rerun_scene
DISPLAY_GROUP = 1
_SHOWN = contextvars.ContextVar("chamfer_display_meshes", default=True)


@contextlib.contextmanager
def without_meshes():
    """Scenes built inside carry no display meshes (``extrude`` gives None, ``attach``
    adds nothing, trimesh is not imported for them): for a world only measured, never
    drawn. Physics is the same: the meshes are visual-only and massless."""
    token = _SHOWN.set(False)
    try:
        yield
    finally:
        _SHOWN.reset(token)


def circle(centre, diameter: float, resolution: int = 24) -> sg.Polygon:
    """A disc (``resolution`` segments per quarter turn)."""
    return sg.Point(*centre).buffer(0.5 * diameter, quad_segs=resolution)


def rectangle(centre, width: float, depth: float, yaw: float = 0.0) -> sg.Polygon:
    w, d = 0.5 * width, 0.5 * depth
    box = sg.Polygon([(-w, -d), (w, -d), (w, d), (-w, d)])
    c, s = np.cos(yaw), np.sin(yaw)
    return shapely.affinity.affine_transform(box, [c, -s, s, c, *centre])


def plate_profile(width: float, depth: float, openings=()) -> sg.Polygon:
    """A ``width`` × ``depth`` plate centred on the origin, minus its openings (holes,
    slots: any shapely polygons, overlapping or not)."""
    plate = rectangle((0.0, 0.0), width, depth)
    cut = shapely.ops.unary_union(list(openings)) if openings else None
    return plate.difference(cut) if cut is not None else plate


def extrude(profile: sg.Polygon, thickness: float, top: float = 0.0) -> trimesh.Trimesh:
    """The profile as a solid from z = top - thickness to z = top (a watertight mesh);
    None inside ``without_meshes``."""
    if not _SHOWN.get():
        return None
    import trimesh

    mesh = trimesh.creation.extrude_polygon(profile, thickness)
    mesh.apply_translation([0.0, 0.0, top - thickness])
    return mesh


def attach(spec: mujoco.MjSpec, body: mujoco.MjsBody, name: str, mesh: trimesh.Trimesh,
           rgba, pos=(0.0, 0.0, 0.0)) -> mujoco.MjsGeom | None:
    """Add ``mesh`` to ``body`` as a visual-only geom (asset ``name``); nothing inside
    ``without_meshes``."""
    if not _SHOWN.get():
        return None
    spec.add_mesh(name=name, uservert=np.asarray(mesh.vertices, float).ravel().tolist(),
                  userface=np.asarray(mesh.faces, int).ravel().tolist())
    return body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name,
                         pos=list(pos), contype=0, conaffinity=0, group=DISPLAY_GROUP,
                         mass=0.0, rgba=list(rgba))


def hide(geom: mujoco.MjsGeom) -> mujoco.MjsGeom:
    """A collision geom that a display mesh stands in for."""
    geom.group = COLLISION_GROUP
    return geom
