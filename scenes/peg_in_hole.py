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

from . import display, preflight
from .base import FIXTURE_BODY, PART_BIT, add_peg, contact_class, set_inertial
from .fixture import Fixture, Param, defaults, tool_point
from .geometry import holed_plate

PARAMS: dict[str, Param] = {
    "peg_diameter": Param("length", 0.051, "the peg's diameter"),
    "hole_diameter": Param("length", 0.058, "the hole's diameter (its narrowest opening)"),
    "plate_thickness": Param("length", 0.011, "the plate's thickness"),
    "position_uncertainty": Param("length", 0.015, "half-width of the hole centre's uniform draw in x and y"),
    "peg_length": Param("length", 0.060, "the peg's length"),
    "plate_size": Param("length", 0.26, "side of the square plate, centred on the hole"),
    "segments": Param("number", 24, "boxes around the hole (polygon corners +0.25 mm)"),
}
DEFAULTS = defaults(PARAMS)  # SI values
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


class PegInHole(Fixture):
    """Robot + peg + plate with a hole + floor. ``task_frame_origin`` is the nominal hole
    centre on the plate's top surface (world, m); the true centre is drawn from the seed."""

    name = "peg_in_hole"
    # The search's peg (004 §5.3) slides flat on the plate with its rim over the wedges
    # around the hole; at MuJoCo's default ccd tolerance the cylinder-box test there can
    # report a 1-10 mm sideways penetration for one step, which the stiff contact
    # (2 ms time constant) turns into a throw of the Gen3 Lite's wrist roll
    # (tests/test_scene_peg_in_hole.py). 1e-7 finds the true contact at the plate's face.
    ccd_tolerance = 1e-7
    params = PARAMS

    def prepare(self, rng):
        u = self.p["position_uncertainty"]
        self.offset = rng.uniform(-u, u, size=2)
        self.centre = np.array([self.origin[0] + self.offset[0], self.origin[1] + self.offset[1],
                                self.origin[2]])

    def add_part(self, spec):
        return add_peg(spec, self.p["peg_diameter"], self.p["peg_length"])

    def add_fixture(self, spec):
        p = self.p
        add_plate(spec, self.centre, p["hole_diameter"], p["plate_thickness"], p["plate_size"],
                  int(p["segments"]))

    def truth(self, m):
        p = self.p
        return {
            "hole_centre": self.centre,             # on the plate top surface, world
            "hole_offset": self.offset,             # true minus nominal, x and y
            "plate_top_z": float(self.origin[2]),
            "plate_thickness": p["plate_thickness"],
            "hole_diameter": p["hole_diameter"],
            "peg_diameter": p["peg_diameter"],
            "peg_length": p["peg_length"],
            "peg_mass": self.part_mass,
            "radial_clearance": 0.5 * (p["hole_diameter"] - p["peg_diameter"]),
        }

    def check(self, m, d, truth):
        check_hole(m, d, truth)

    def assembled(self, m, d, truth):
        return in_hole(tool_point(m, d), truth["hole_centre"], truth["plate_top_z"],
                       truth["hole_diameter"], truth["peg_diameter"], "the plate")


# a tip this far below a top is in (not resting on the rim); this far outside the
# clearance is beside the hole, not in it
INSERTED = 1e-3
SLACK = 5e-4


def in_hole(tip, centre, top_z: float, hole_d: float, peg_d: float, what: str):
    """(in, why): the peg tip below ``top_z`` within the hole of ``hole_d`` at ``centre``
    (x, y), as far off its axis as the clearance lets a peg of ``peg_d`` be."""
    depth = top_z - tip[2]
    off = float(np.hypot(tip[0] - centre[0], tip[1] - centre[1]))
    ok = depth >= INSERTED and off <= 0.5 * (hole_d - peg_d) + SLACK
    where = "below" if depth >= 0 else "above"
    return ok, (f"tip {abs(depth) * 1e3:.1f} mm {where} the top of {what}, "
                f"{off * 1e3:.2f} mm off its hole's axis")
