"""Cheap geometric pre-flight checks with python-fcl, run when a scene is built and when a
robot is placed at its start pose: no part starts inside a fixture (MuJoCo would launch
it), and generated clearances are what the parameters asked for.

Primitive geoms (box, cylinder, sphere, capsule) and mesh geoms are converted; a mesh
geom is what MuJoCo collides, its convex hull (the convex pieces of scenes/convex.py).
"""

from __future__ import annotations

import fcl
import mujoco
import numpy as np

_G = mujoco.mjtGeom


class PreflightError(RuntimeError):
    """The generated geometry is not what was asked for, or starts interpenetrating."""


def subtree_bodies(m: mujoco.MjModel, root: int) -> list[int]:
    """Body ids of ``root`` and all its descendants (parents precede children in MuJoCo)."""
    inside = {root}
    for b in range(root + 1, m.nbody):
        if m.body_parentid[b] in inside:
            inside.add(b)
    return sorted(inside)


def collidable_geoms(m: mujoco.MjModel, bodies) -> list[int]:
    bodies = set(bodies)
    return [g for g in range(m.ngeom)
            if m.geom_bodyid[g] in bodies and (m.geom_contype[g] or m.geom_conaffinity[g])
            and int(m.geom_type[g]) != int(_G.mjGEOM_PLANE)]


def fcl_shape(m: mujoco.MjModel, g: int):
    t, s = _G(int(m.geom_type[g])), m.geom_size[g]
    if t == _G.mjGEOM_BOX:
        return fcl.Box(*(2.0 * s))            # MuJoCo sizes are half-lengths
    if t == _G.mjGEOM_CYLINDER:
        return fcl.Cylinder(s[0], 2.0 * s[1])  # both centred, axis along local z
    if t == _G.mjGEOM_SPHERE:
        return fcl.Sphere(s[0])
    if t == _G.mjGEOM_CAPSULE:
        return fcl.Capsule(s[0], 2.0 * s[1])
    if t == _G.mjGEOM_MESH:
        return convex_shape(m.mesh_vert[m.mesh_vertadr[m.geom_dataid[g]]:][:m.mesh_vertnum[m.geom_dataid[g]]])
    raise PreflightError(f"geom {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g)}: "
                         f"type {t} not supported by the pre-flight check")


_HULLS: dict[bytes, fcl.Convex] = {}


def convex_shape(vertices) -> fcl.Convex:
    """The convex hull of ``vertices`` as an fcl shape (GJK/EPA: it reports depths). A
    mesh's hull is the same in every scene built from it (its vertices are in the mesh's
    own frame; a collision object places it): kept per process, by the vertices' bytes,
    and shared by the objects made of it."""
    v = np.ascontiguousarray(vertices, float)
    key = v.tobytes()
    shape = _HULLS.get(key)
    if shape is None:
        import trimesh

        hull = trimesh.convex.convex_hull(v)
        faces = np.hstack([np.full((len(hull.faces), 1), 3), hull.faces]).ravel()
        shape = _HULLS[key] = fcl.Convex(np.asarray(hull.vertices, float), len(hull.faces), faces)
    return shape


def fcl_object(m: mujoco.MjModel, d: mujoco.MjData, g: int, shape=None) -> fcl.CollisionObject:
    tf = fcl.Transform(d.geom_xmat[g].reshape(3, 3).copy(), d.geom_xpos[g].copy())
    return fcl.CollisionObject(shape if shape is not None else fcl_shape(m, g), tf)


def penetrations(m, d, geoms_a, geoms_b, tol: float = 1e-6) -> list[tuple[int, int, float]]:
    """Pairs (a, b, depth) that overlap by more than ``tol`` metres at the pose in ``d``
    (kinematics must be current: call mj_kinematics or mj_forward first)."""
    objs_b = [(g, fcl_object(m, d, g)) for g in geoms_b]
    req = fcl.CollisionRequest(num_max_contacts=4, enable_contact=True)
    found = []
    for ga in geoms_a:
        oa = fcl_object(m, d, ga)
        for gb, ob in objs_b:
            res = fcl.CollisionResult()
            if fcl.collide(oa, ob, req, res):
                depth = max((c.penetration_depth for c in res.contacts), default=0.0)
                if depth > tol:
                    found.append((ga, gb, depth))
    return found


def check_no_interpenetration(m, d, body_a: str, body_b: str, tol: float = 1e-6) -> None:
    """Raise PreflightError if any collidable geom of body ``body_a``'s subtree overlaps one
    of ``body_b``'s subtree (e.g. the robot's tool and the fixture)."""
    ida = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body_a)
    idb = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body_b)
    if ida < 0 or idb < 0:
        raise PreflightError(f"unknown body {body_a!r} or {body_b!r}")
    ga = collidable_geoms(m, subtree_bodies(m, ida))
    gb = collidable_geoms(m, subtree_bodies(m, idb))
    bad = penetrations(m, d, ga, gb, tol)
    if bad:
        name = lambda g: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
        desc = ", ".join(f"{name(a)}/{name(b)} {1e3 * p:.2f} mm" for a, b, p in bad[:5])
        raise PreflightError(f"initial interpenetration between {body_a} and {body_b}: {desc}")


def probe_cylinder(m, d, geoms, centre, radius: float, z_bottom: float, z_top: float) -> bool:
    """True if a vertical cylinder (centre xy, radius, z span) collides with any of ``geoms``."""
    shape = fcl.Cylinder(radius, z_top - z_bottom)
    tf = fcl.Transform(np.eye(3), np.array([centre[0], centre[1], 0.5 * (z_bottom + z_top)]))
    probe = fcl.CollisionObject(shape, tf)
    req = fcl.CollisionRequest()
    for g in geoms:
        if fcl.collide(probe, fcl_object(m, d, g), req, fcl.CollisionResult()):
            return True
    return False


def probe_box(m, d, geoms, centre, half, yaw: float = 0.0) -> bool:
    """True if a box (half-sizes ``half``, centre, turned ``yaw`` about z) collides with
    any of ``geoms``: e.g. a peg's key, to check that a slot lets it through."""
    c, s = np.cos(yaw), np.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    probe = fcl.CollisionObject(fcl.Box(*(2.0 * np.asarray(half, float))),
                                fcl.Transform(rot, np.asarray(centre, float)))
    req = fcl.CollisionRequest()
    return any(fcl.collide(probe, fcl_object(m, d, g), req, fcl.CollisionResult()) for g in geoms)


def check_round_opening(m, d, geoms, centre, radius: float, top: float, thickness: float,
                        what: str, tol: float = 2e-5) -> None:
    """Raise PreflightError unless the opening through ``geoms`` (a hole, a bore) centred
    at ``centre`` is exactly ``radius``: a cylinder ``tol`` narrower passes its middle
    80 % of ``thickness`` below ``top``, one ``tol`` wider does not. ``what`` names it in
    the message ("layer 3: hole")."""
    zb, zt = top - 0.9 * thickness, top - 0.1 * thickness
    if probe_cylinder(m, d, geoms, centre, radius - tol, zb, zt):
        raise PreflightError(f"{what} narrower than {2e3 * radius:.2f} mm")
    if not probe_cylinder(m, d, geoms, centre, radius + tol, zb, zt):
        raise PreflightError(f"{what} wider than {2e3 * radius:.2f} mm")


def check_resting(m, d, parts, fixture, what: str, tol: float = 1e-5) -> None:
    """Raise PreflightError if any of the geoms ``parts`` (loose parts: layers, rings)
    starts inside one of ``fixture``'s geoms by more than ``tol``."""
    bad = penetrations(m, d, parts, fixture, tol)
    if bad:
        raise PreflightError(f"{what} starts {bad[0][2] * 1e3:.2f} mm inside the fixture")
