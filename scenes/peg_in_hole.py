"""Peg-in-hole fixture (004 ch. 5): a cylindrical aluminium peg held by the robot and a
plate with a round hole, its centre drawn uniformly within ±position_uncertainty (x, y)
of the task-frame origin.

The plate is made of boxes by ``scenes.geometry.holed_plate`` (a hole cannot be one
mesh: MuJoCo collides a mesh's convex hull); its narrowest opening is exactly
hole_diameter.
"""

from __future__ import annotations

import mujoco
import numpy as np

from . import preflight
from .base import (FIXTURE_BODY, PART_BIT, TOOL_MOUNT_BODY, Scene, add_floor, add_peg, add_wrist_compliance,
                   contact_class, load_robot_spec, merge_params, set_inertial)
from . import display
from .geometry import holed_plate

DEFAULTS: dict[str, float] = {
    "peg_diameter": 0.051,        # m
    "hole_diameter": 0.058,       # m
    "plate_thickness": 0.011,     # m
    "position_uncertainty": 0.015,  # m, half-width of the uniform draw in x and y
    "peg_length": 0.060,          # m
    "plate_size": 0.26,           # m, side of the square plate, centred on the hole
    "segments": 24,               # boxes around the hole (polygon corners +0.25 mm)
    "wrist_stiffness": 5.0e4,     # N/m, passive compliance (RCC) above the peg, per axis
    "wrist_damping": 200.0,       # N·s/m
}
_BOX = mujoco.mjtGeom.mjGEOM_BOX


def add_plate(spec: mujoco.MjSpec, centre_top, hole_d: float, thickness: float,
              size: float, segments: int) -> None:
    """A square plate with the hole at its centre (scenes/geometry.py), top face at
    centre_top[2], on four legs standing on the floor."""
    cx, cy, top = map(float, centre_top)
    body = spec.worldbody.add_body(name=FIXTURE_BODY, pos=[cx, cy, top])  # no joint: welded
    set_inertial(body, 2.0, [0, 0, -0.5 * thickness], [0.01, 0.01, 0.02])
    cls = contact_class(spec)
    rgba = [0.55, 0.45, 0.35, 1]
    for k, b in enumerate(holed_plate(size, size, thickness, (0.0, 0.0), hole_d, segments)):
        display.hide(body.add_geom(cls, name=f"plate_{k}", type=_BOX, contype=0, conaffinity=PART_BIT,
                                   size=list(b.half), pos=list(b.centre), quat=b.quat, rgba=rgba))
    profile = display.plate_profile(size, size, [display.circle((0.0, 0.0), hole_d)])
    display.attach(spec, body, "plate_mesh", display.extrude(profile, thickness), rgba)
    # Legs near the plate's corners, floor to underside: the space under the hole is
    # open so the peg can pass through.
    leg_h = top - thickness
    if leg_h <= 0.0:
        raise ValueError("plate top must be above the floor by more than its thickness")
    s = 0.4 * size
    for i, (sx, sy) in enumerate([(1, 1), (-1, 1), (-1, -1), (1, -1)]):
        body.add_geom(cls, name=f"leg_{i}", type=_BOX, contype=0, conaffinity=PART_BIT,
                      size=[0.01, 0.01, 0.5 * leg_h],
                      pos=[sx * s, sy * s, -thickness - 0.5 * leg_h], rgba=[0.4, 0.35, 0.3, 1])


def check_hole(m: mujoco.MjModel, d: mujoco.MjData, truth: dict, tol: float = 2e-5) -> None:
    """The generated hole's narrowest opening equals hole_diameter (within ``tol``) and
    the peg is narrower."""
    if truth["peg_diameter"] >= truth["hole_diameter"]:
        raise preflight.PreflightError("peg_diameter must be smaller than hole_diameter")
    fid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, FIXTURE_BODY)
    plate = [g for g in preflight.collidable_geoms(m, [fid])
             if mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g).startswith("plate_")]
    c, top, t = truth["hole_centre"], truth["plate_top_z"], truth["plate_thickness"]
    r = 0.5 * truth["hole_diameter"]
    zb, zt = top - 0.9 * t, top - 0.1 * t
    if preflight.probe_cylinder(m, d, plate, c, r - tol, zb, zt):
        raise preflight.PreflightError("hole narrower than hole_diameter")
    if not preflight.probe_cylinder(m, d, plate, c, r + tol, zb, zt):
        raise preflight.PreflightError("hole wider than hole_diameter")


def build_peg_in_hole(params: dict[str, float] | None, seed: int, task_frame_origin,
                      robot: str = "adeptone") -> Scene:
    """Robot + peg + plate with a hole + floor. ``task_frame_origin`` is the nominal hole
    centre on the plate's top surface (world, m); the true centre is drawn from
    numpy.default_rng(seed)."""
    p = merge_params(DEFAULTS, params)
    origin = np.asarray(task_frame_origin, float).reshape(3)
    rng = np.random.default_rng(seed)
    u = p["position_uncertainty"]
    offset = rng.uniform(-u, u, size=2)
    centre = np.array([origin[0] + offset[0], origin[1] + offset[1], origin[2]])

    spec = load_robot_spec(robot)
    peg_mass = add_peg(spec, p["peg_diameter"], p["peg_length"])
    robot_xml = spec.to_xml()  # robot + tool only, rigid: the controller's model
    add_wrist_compliance(spec.body("peg"), p["wrist_stiffness"], p["wrist_damping"], peg_mass)
    add_floor(spec)
    add_plate(spec, centre, p["hole_diameter"], p["plate_thickness"], p["plate_size"],
              int(p["segments"]))
    m = spec.compile()

    truth = {
        "hole_centre": centre,                  # on the plate top surface, world
        "hole_offset": offset,                  # true minus nominal, x and y
        "plate_top_z": float(origin[2]),
        "plate_thickness": p["plate_thickness"],
        "hole_diameter": p["hole_diameter"],
        "peg_diameter": p["peg_diameter"],
        "peg_length": p["peg_length"],
        "peg_mass": peg_mass,
        "radial_clearance": 0.5 * (p["hole_diameter"] - p["peg_diameter"]),
    }
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    check_hole(m, d, truth)
    preflight.check_no_interpenetration(m, d, TOOL_MOUNT_BODY, FIXTURE_BODY)
    return Scene(mj_model=m, robot=robot, robot_xml=robot_xml, fixture="peg_in_hole",
                 params=p, seed=seed, task_frame_origin=origin, truth=truth)
