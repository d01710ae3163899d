"""Forward clutch (004 §4.3): a toothed hub into a housing of five loose toothed rings.

The rings (clutch plates) have teeth about their inner radius; each slides in x-y (up to
``eccentricity``, 1.6 mm in 004) and turns about z, against friction, independently of
the others. The hub, held on the robot's flange in place of a peg, has teeth on its
outer surface and a short plain *pilot* below them. The assembly tolerance is
``radial_clearance`` (0.23 mm in 004): the pilot enters a ring's bore only when hub and
ring are concentric within it, and the teeth then pass only at the ring's phase.

Geometry, all boxes and one cylinder (MuJoCo collides a mesh as its convex hull):
- hub: the pilot cylinder (radius ``hub_radius``), and ``hub_teeth`` boxes from just
  inside that radius out to ``hub_radius + tooth_height``, running the hub's length above
  the pilot. The hub's core above the pilot is drawn but does not collide: the ring
  teeth sit between the hub teeth, whose sides hold a ring concentric.
- ring: ``ring_teeth`` lugs pointing in, their flat tips at ``hub_radius +
  radial_clearance`` (the bore), each narrower than a gap between hub teeth by
  ``tooth_clearance`` a side (least clearance, at the tip, exactly as asked); between the
  lugs, flat root walls ``tip_clearance`` beyond the hub teeth's tips. ``ring_teeth``
  must divide ``hub_teeth``: a lug fits any gap, so the phase repeats every hub pitch.
- each ring rests on its own shelf (the clutch pack's separator plates, fixed to the
  housing) through a full-footprint *bed* box, so a ring's friction grows with what
  presses it: the ring the hub is searching on holds under the hub's press while the
  rings already on the hub, carrying only their weight, slide and turn with it.

Contact groups (only pairs that can meet are tested):
  PART_BIT  the hub (contype), ring lugs and root walls, and the housing floor
            (conaffinity); nothing else tests the ring teeth.
  BED_BIT   each ring's bed (in a welded child body, so the ring's teeth never enter the
            bed-shelf pair loop) and the shelves; the hub never meets a bed or a shelf
            (the separator plates' bores are wider than the hub).

Frame: ``task_frame_origin`` is the housing's nominal axis at the top face of ring 1 (the
top ring). Ring k's top lies (k - 1) × ``ring_pitch`` below. Ring offsets (uniform over
the disc of radius ``eccentricity``, or the annulus beyond ``min_offset``) and phases
(uniform) come from the seed; they are
``truth`` only, never for the program. ``jam_ring`` = k makes ring k's lugs too wide for
the hub's gaps by ``jam_interference``: no phase lets the hub pass (a jammed part).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import shapely.geometry as sg
import shapely.ops

from . import display, preflight
from .base import ALUMINIUM_DENSITY, FIXTURE_BODY, PART_BIT, TOOL_SITE, contact_class, set_inertial, tool_mount
from .fixture import Fixture, Param, carried_point, defaults, tool_point

PARAMS: dict[str, Param] = {
    "rings": Param("number", 5, "clutch plates in the stack"),
    "hub_radius": Param("length", 0.030, "the pilot's radius (the hub's root radius)"),
    "tooth_height": Param("length", 0.003, "the hub teeth's radial height"),
    "hub_teeth": Param("number", 12, "teeth around the hub"),
    "hub_tooth_width": Param("length", 0.007, "a hub tooth's tangential width"),
    "ring_teeth": Param("number", 6, "lugs per ring (divides hub_teeth)"),
    "radial_clearance": Param("length", 0.00023, "bore radius minus pilot radius (004: 0.23 mm)"),
    "tooth_clearance": Param("length", 0.00023, "least gap each side of a lug in its hub gap"),
    "tip_clearance": Param("length", 0.0005, "hub tooth tip to the ring's root wall"),
    "ring_thickness": Param("length", 0.003, "a ring's thickness"),
    "ring_pitch": Param("length", 0.006, "ring top to ring top (a separator plate between)"),
    "ring_outer_radius": Param("length", 0.045, "a ring's outer radius"),
    "eccentricity": Param("length", 0.0016, "how far a ring may lie off the housing axis (004)"),
    "min_offset": Param("length", 0.0, "rings lie at least this far off (worst case: = eccentricity)"),
    "pilot_length": Param("length", 0.002, "plain hub below the teeth"),
    "chamfer": Param("length", 0.001, "45° lead-in on the hub teeth's lower side edges"),
    "hub_length": Param("length", 0.0, "pilot included; 0: long enough for the stack"),
    "ring_density": Param("number", 7800.0, "steel core plates (kg/m^3)"),
    "ring_friction": Param("number", 0.6, "ring on its separator plate (friction material)"),
    "hub_friction": Param("number", 0.3, "hub on ring teeth, steel on steel, oiled"),
    "jam_ring": Param("number", 0, "0: none; k: ring k's lugs are too wide (a jammed part)"),
    "jam_interference": Param("length", 0.0004, "how much too wide"),
}
DEFAULTS = defaults(PARAMS)  # SI values

BED_BIT = 2
_BOX, _CYL = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER
_SLIDE, _HINGE = mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE
_CONTACT = dict(solref=[0.002, 1], solimp=[0.95, 0.99, 0.0005, 0.5, 2], margin=0, gap=0)
# The housing's play as joint limits, as stiff as the contacts: MuJoCo's default limit
# (solref 0.02 s) lets a 70 g ring pushed with 4 N overrun its limit by a millimetre.
_LIMIT = dict(solref_limit=[0.002, 1], solimp_limit=[0.95, 0.99, 0.0005, 0.5, 2])
HUB_RGBA = [0.78, 0.78, 0.82, 1.0]
RING_RGBA = [0.55, 0.45, 0.30, 1.0]   # friction-lined plates
HOUSING_RGBA = [0.45, 0.47, 0.50, 0.35]


def _quat_z(a: float) -> list[float]:
    return [math.cos(a / 2), 0.0, 0.0, math.sin(a / 2)]


def _quat_mul(p, q) -> list[float]:
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return [w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2]


def lug_half_width(p: dict[str, float], clearance: float) -> float:
    """Half-width of a ring lug centred in the gap between two hub teeth, so that its tip
    corner lies ``clearance`` from the neighbouring hub tooth's side (box sides are
    parallel, not radial: the gap between them widens outward, so the tip is the least).
    Hub tooth at angle 0, lug at beta = pi / hub_teeth; in the tooth's frame the lug's
    tip corner has tangential coordinate r_t sin(beta) - w cos(beta)."""
    beta = math.pi / p["hub_teeth"]
    r_tip = p["hub_radius"] + p["radial_clearance"]
    return (r_tip * math.sin(beta) - 0.5 * p["hub_tooth_width"] - clearance) / math.cos(beta)


def draw_rings(p: dict[str, float], rng: np.random.Generator) -> list[dict]:
    """Per ring (top first): offset from the housing axis (x, y, m) and phase (rad)."""
    out = []
    for _ in range(int(p["rings"])):
        r0, r1 = p["min_offset"], p["eccentricity"]
        rho = math.sqrt(r0 * r0 + (r1 * r1 - r0 * r0) * rng.random())  # uniform over the annulus
        phi = rng.uniform(0.0, 2.0 * math.pi)
        out.append({"offset": (rho * math.cos(phi), rho * math.sin(phi)),
                    "phase": float(rng.uniform(0.0, 2.0 * math.pi))})
    return out


def add_hub(spec: mujoco.MjSpec, p: dict[str, float]) -> tuple[mujoco.MjsBody, float]:
    """The hub under the robot's mount; site ``tool`` at the pilot's bottom centre."""
    mount_body, mount_pos = tool_mount(spec)
    cls = contact_class(spec)
    r, h, L, pl = p["hub_radius"], p["tooth_height"], p["hub_length"], p["pilot_length"]
    n, w = int(p["hub_teeth"]), p["hub_tooth_width"]
    body = mount_body.add_body(name="hub", pos=mount_pos.tolist())
    core = ALUMINIUM_DENSITY * math.pi * r * r * L
    teeth = ALUMINIUM_DENSITY * n * w * h * (L - pl)
    mass = core + teeth
    ro = r + 0.5 * h
    ixx = mass * (3 * ro * ro + L * L) / 12.0
    set_inertial(body, mass, [0, 0, -0.5 * L], [ixx, ixx, 0.5 * mass * ro * ro])
    friction = [p["hub_friction"], 0.005, 0.0001]
    # the pilot: the only round part that collides; 1 mm up into the toothed length, so
    # a lug that has passed the pilot's top edge still meets the hub teeth
    pilot_h = pl + 0.001
    body.add_geom(cls, name="hub_pilot", type=_CYL, size=[r, 0.5 * pilot_h, 0],
                  pos=[0, 0, -L + 0.5 * pilot_h], contype=1 | PART_BIT, friction=friction,
                  rgba=HUB_RGBA)
    body.add_geom(name="hub_core", type=_CYL, size=[r, 0.5 * (L - pl), 0],
                  pos=[0, 0, -0.5 * (L - pl)], contype=0, conaffinity=0, group=1, rgba=HUB_RGBA)
    inner = r - 0.001  # teeth start inside the core: no slit between core and tooth
    radial_half = 0.5 * (r + h - inner)
    rc = inner + radial_half
    c = p["chamfer"]
    bottom = -L + pl  # the teeth's lower end
    for i in range(n):
        a = 2 * math.pi * i / n
        ca, sa = math.cos(a), math.sin(a)

        def tooth_box(name, half_w, z_lo, z_hi, y=0.0, quat=None):
            body.add_geom(cls, name=f"hub_tooth{i}_{name}", type=_BOX,
                          size=[radial_half, half_w, 0.5 * (z_hi - z_lo)],
                          pos=[rc * ca - y * sa, rc * sa + y * ca, 0.5 * (z_lo + z_hi)],
                          quat=quat or _quat_z(a), contype=1 | PART_BIT, friction=friction,
                          rgba=HUB_RGBA)

        tooth_box("body", 0.5 * w, bottom + c, 0.0)
        if c > 0:
            # 45° lead-in chamfers on the tooth's lower side edges: a narrower box to the
            # bottom and, at each edge, a square turned 45° about the radial axis whose
            # lower outer face is the chamfer (it reaches neither below nor outside).
            tooth_box("tip", 0.5 * w - c, bottom, bottom + c + 1e-4)
            q = _quat_mul(_quat_z(a), [math.cos(math.pi / 8), math.sin(math.pi / 8), 0.0, 0.0])
            for side in (-1, 1):
                half = c / math.sqrt(2.0)
                body.add_geom(cls, name=f"hub_tooth{i}_chamfer{'ab'[side > 0]}", type=_BOX,
                              size=[radial_half, half, half],
                              pos=[rc * ca - side * (0.5 * w - c) * sa, rc * sa + side * (0.5 * w - c) * ca,
                                   bottom + c],
                              quat=q, contype=1 | PART_BIT, friction=friction, rgba=HUB_RGBA)
    body.add_site(name=TOOL_SITE, pos=[0, 0, -L], size=[0.004, 0, 0])
    return body, body.mass


def add_hub_display(spec: mujoco.MjSpec, hub: mujoco.MjsBody, p: dict[str, float]) -> None:
    """The hub as it looks: pilot and toothed length as meshes, its boxes hidden. Plant
    only (added after the controller's model is written out)."""
    for g in hub.geoms:
        if g.contype:
            display.hide(g)
        elif g.name == "hub_core":
            g.group = display.COLLISION_GROUP  # the mesh shows the core
    L, pl = p["hub_length"], p["pilot_length"]
    display.attach(spec, hub, "hub_teeth_mesh", display.extrude(hub_profile(p), L - pl), HUB_RGBA)
    display.attach(spec, hub, "hub_pilot_mesh",
                   display.extrude(display.circle((0.0, 0.0), 2 * p["hub_radius"]), pl, -(L - pl)), HUB_RGBA)


def ring_boxes(p: dict[str, float], lug_half: float) -> list[tuple[list, list, float]]:
    """(half sizes, centre, yaw) of a ring's lugs and root walls in the ring frame (ring
    top at z = 0, lug k at angle (k + 1/2) · 2pi / hub_teeth · hub_teeth / ring_teeth)."""
    nh, nr = int(p["hub_teeth"]), int(p["ring_teeth"])
    r_tip = p["hub_radius"] + p["radial_clearance"]
    r_root = p["hub_radius"] + p["tooth_height"] + p["tip_clearance"]
    r_out = p["ring_outer_radius"]
    hz, zc = 0.5 * p["ring_thickness"], -0.5 * p["ring_thickness"]
    out = []
    step = 2 * math.pi / nr
    for k in range(nr):
        a = k * step + math.pi / nh  # in a gap of the hub at phase 0
        half_r = 0.5 * (r_root + 0.002 - r_tip)          # reaches into the wall
        out.append(([half_r, lug_half, hz], [(r_tip + half_r) * math.cos(a),
                                             (r_tip + half_r) * math.sin(a), zc], a))
        # root wall from this lug to the next, centred between them, flat face at r_root
        b = a + 0.5 * step
        half_t = (r_root + 0.002) * math.tan(0.5 * step) * 1.02
        wall_half_r = 0.5 * (r_out - r_root)
        rc = r_root + wall_half_r
        out.append(([wall_half_r, half_t, hz], [rc * math.cos(b), rc * math.sin(b), zc], b))
    return out


def ring_profile(p: dict[str, float], lug_half: float):
    """The ring as it looks (shapely, ring frame): a disc, its bore cut to the root
    radius, the lugs left standing in it."""
    nh, nr = int(p["hub_teeth"]), int(p["ring_teeth"])
    r_tip = p["hub_radius"] + p["radial_clearance"]
    r_root = p["hub_radius"] + p["tooth_height"] + p["tip_clearance"]
    lugs = []
    for k in range(nr):
        a = k * 2 * math.pi / nr + math.pi / nh
        rc = 0.5 * (r_tip + r_root + 0.001)
        lugs.append(display.rectangle((rc * math.cos(a), rc * math.sin(a)), r_root + 0.001 - r_tip,
                                      2 * lug_half, a))
    bore = display.circle((0.0, 0.0), 2 * r_root).difference(sg.MultiPolygon(lugs))
    return display.circle((0.0, 0.0), 2 * p["ring_outer_radius"]).difference(bore)


def hub_profile(p: dict[str, float]):
    """The hub's toothed section as it looks (shapely, hub frame)."""
    r, h, w, n = p["hub_radius"], p["tooth_height"], p["hub_tooth_width"], int(p["hub_teeth"])
    teeth = [display.rectangle(((r + 0.5 * h - 0.0005) * math.cos(a), (r + 0.5 * h - 0.0005) * math.sin(a)),
                               h + 0.001, w, a)
             for a in (2 * math.pi * i / n for i in range(n))]
    return shapely.ops.unary_union([display.circle((0.0, 0.0), 2 * r), *teeth])


def add_ring(spec: mujoco.MjSpec, k: int, origin, ring: dict, p: dict[str, float],
             lug_half: float) -> None:
    """Ring ``k`` (1 = top): free in x, y (limited to the housing's play), z and yaw."""
    ox, oy, oz = map(float, origin)
    t, ecc = p["ring_thickness"], p["eccentricity"]
    dx, dy = ring["offset"]
    top = oz - (k - 1) * p["ring_pitch"]
    body = spec.worldbody.add_body(name=f"ring{k}", pos=[ox + dx, oy + dy, top],
                                   quat=_quat_z(ring["phase"]))
    r_in, r_out = p["hub_radius"] + p["tooth_height"], p["ring_outer_radius"]
    mass = p["ring_density"] * t * math.pi * (r_out ** 2 - r_in ** 2)
    izz = 0.5 * mass * (r_out ** 2 + r_in ** 2)
    ixx = 0.5 * izz + mass * t * t / 12
    set_inertial(body, mass, [0, 0, -0.5 * t], [ixx, ixx, izz])
    # slide axes are in the body's frame (turned by the phase): give them as the
    # housing's x and y seen from there
    c, s = math.cos(ring["phase"]), math.sin(ring["phase"])
    for axis, name, off in (([c, -s, 0], "x", dx), ([s, c, 0], "y", dy)):
        # range in housing coordinates: the ring's centre stays within +-ecc of the axis
        body.add_joint(name=f"ring{k}_{name}", type=_SLIDE, axis=axis, armature=1e-4,
                       range=[-ecc - off, ecc - off], limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                       **_LIMIT)
    body.add_joint(name=f"ring{k}_z", type=_SLIDE, axis=[0, 0, 1], armature=1e-4,
                   range=[-0.0005, 0.0005], limited=mujoco.mjtLimited.mjLIMITED_TRUE, **_LIMIT)
    body.add_joint(name=f"ring{k}_yaw", type=_HINGE, axis=[0, 0, 1], armature=1e-6)
    friction = [p["ring_friction"], 0.005, 0.0001]
    support = body.add_body(name=f"ring{k}_support")
    set_inertial(support, 1e-3, [0, 0, -0.5 * t], [1e-7, 1e-7, 1e-7])
    side = r_out * math.sqrt(math.pi) / 2  # half-side of a square of the ring's area
    support.add_geom(name=f"ring{k}_bed", type=_BOX, size=[side, side, 0.5 * t],
                     pos=[0, 0, -0.5 * t], contype=BED_BIT, conaffinity=BED_BIT,
                     friction=friction, group=3, rgba=[0, 0, 0, 0], **_CONTACT)
    for i, (half, centre, yaw) in enumerate(ring_boxes(p, lug_half)):
        kind = "lug" if i % 2 == 0 else "root"
        display.hide(body.add_geom(name=f"ring{k}_{kind}{i // 2}", type=_BOX, size=half, pos=centre,
                                   quat=_quat_z(yaw), contype=0, conaffinity=PART_BIT,
                                   friction=[p["hub_friction"], 0.005, 0.0001], rgba=RING_RGBA,
                                   **_CONTACT))
    display.attach(spec, body, f"ring{k}_mesh", display.extrude(ring_profile(p, lug_half), t), RING_RGBA)


def add_housing(spec: mujoco.MjSpec, origin, p: dict[str, float]) -> float:
    """Shelves (separator plates) under each ring and the housing floor below the last:
    welded to the world. Returns the floor's top height (world)."""
    ox, oy, oz = map(float, origin)
    body = spec.worldbody.add_body(name=FIXTURE_BODY, pos=[ox, oy, oz])
    set_inertial(body, 5.0, [0, 0, 0], [0.1, 0.1, 0.1])
    n, t, pitch = int(p["rings"]), p["ring_thickness"], p["ring_pitch"]
    half = p["ring_outer_radius"] + p["eccentricity"] + 0.005
    for k in range(1, n + 1):
        top = -(k - 1) * pitch - t
        bottom = -k * pitch + 0.0005  # 0.5 mm of vertical play above the next ring
        body.add_geom(name=f"shelf{k}", type=_BOX, size=[half, half, 0.5 * (top - bottom)],
                      pos=[0, 0, 0.5 * (top + bottom)], contype=BED_BIT, conaffinity=BED_BIT,
                      friction=[p["ring_friction"], 0.005, 0.0001], group=3, rgba=[0, 0, 0, 0],
                      **_CONTACT)
    floor_top = -(n - 1) * pitch - t - (pitch - t)  # where a ring n + 1 would have its top
    body.add_geom(name="housing_floor", type=_BOX, size=[half, half, 0.005],
                  pos=[0, 0, floor_top - 0.005], contype=BED_BIT, conaffinity=PART_BIT | BED_BIT,
                  friction=[p["hub_friction"], 0.005, 0.0001], rgba=HOUSING_RGBA, **_CONTACT)
    # the housing's wall, drawn only
    wall_h = n * pitch + 0.01
    body.add_geom(name="housing_wall", type=_CYL, size=[half + 0.004, 0.5 * wall_h, 0],
                  pos=[0, 0, floor_top + 0.5 * wall_h - 0.01], contype=0, conaffinity=0, group=1,
                  rgba=HOUSING_RGBA)
    return oz + floor_top


class ForwardClutch(Fixture):
    name = "forward_clutch"
    params = PARAMS
    part_body = "hub"
    elliptic_cones = True  # loaded contacts must not creep (multi_tier.py: the same remedy)
    # The hub's pilot searching flat on a ring (004 §4.3) has its rim over the ring's lugs;
    # at MuJoCo's default ccd tolerance the cylinder-box test there can report a 0.4-1.4 mm
    # penetration with a sideways normal for one step, where the pilot is microns into the
    # lug's top (tests/test_scene_forward_clutch.py). 1e-7 finds the true contact.
    ccd_tolerance = 1e-7

    def prepare(self, rng):
        p = self.p
        if p["hub_length"] <= 0:  # reaches the housing floor with 20 mm to spare above ring 1
            p["hub_length"] = p["rings"] * p["ring_pitch"] + 0.020
        check_params(p)
        self.rings = draw_rings(p, rng)

    def add_part(self, spec):
        _, mass = add_hub(spec, self.p)
        return mass

    def add_part_display(self, spec, part):
        add_hub_display(spec, part, self.p)

    def add_fixture(self, spec):
        p, origin = self.p, self.origin
        self.floor_z = add_housing(spec, origin, p)
        lug = lug_half_width(p, p["tooth_clearance"])
        for k, ring in enumerate(self.rings, start=1):
            jam = k == int(p["jam_ring"])
            add_ring(spec, k, origin, ring, p,
                     lug_half_width(p, -p["jam_interference"]) if jam else lug)

    def truth(self, m):
        p, origin = self.p, self.origin
        return {
            "rings": [{"top_z": float(origin[2] - (k - 1) * p["ring_pitch"]),
                       "centre": np.array([origin[0] + r["offset"][0], origin[1] + r["offset"][1]]),
                       "offset": np.array(r["offset"]), "phase": r["phase"],
                       "jammed": k == int(p["jam_ring"])}
                      for k, r in enumerate(self.rings, start=1)],
            "hub_mass": self.part_mass, "hub_length": p["hub_length"], "floor_z": self.floor_z,
            "radial_clearance": p["radial_clearance"], "tooth_clearance": p["tooth_clearance"],
            "inserted_depth": float(origin[2] - self.floor_z),  # tool point on the floor
        }

    def check(self, m, d, truth):
        check_rings(m, d, truth, self.p)

    def assembled(self, m, d, truth):
        """Every ring on the hub: the hub's end below the last ring's underside, and each
        ring's bore concentric with the hub within its radial clearance, measured from the
        hub's axis where it passes the ring's top (a hub tilted by the arm's give carries
        its rings along its axis, not above its tip)."""
        tip = tool_point(m, d)
        axis = d.site_xmat[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, TOOL_SITE)].reshape(3, 3)[:, 2]
        last = truth["rings"][-1]
        depth = last["top_z"] - self.p["ring_thickness"] - tip[2]
        worst, which = 0.0, 0
        for k, ring in enumerate(truth["rings"], start=1):
            c = carried_point(m, d, f"ring{k}", [*ring["centre"], ring["top_z"]])
            on_axis = tip + axis * ((c[2] - tip[2]) / axis[2])
            off = float(np.hypot(*(c[:2] - on_axis[:2])))
            if off > worst:
                worst, which = off, k
        ok = depth >= 0.0 and worst <= truth["radial_clearance"] + 5e-4
        return ok, (f"hub end {depth * 1e3:.1f} mm below ring {len(truth['rings'])}'s underside, "
                    f"ring {which} {worst * 1e3:.2f} mm off the hub's axis")

    def loose_bodies(self):
        return [f"ring{k}" for k in range(1, len(self.rings) + 1)]


def check_params(p: dict[str, float]) -> None:
    if int(p["hub_teeth"]) % int(p["ring_teeth"]):
        raise ValueError("ring_teeth must divide hub_teeth (a lug fits any gap of the hub)")
    if lug_half_width(p, p["tooth_clearance"]) <= 0.0005:
        raise ValueError("hub teeth too wide for their pitch: no room for a ring lug")
    if p["ring_pitch"] <= p["ring_thickness"] + 0.0005:
        raise ValueError("ring_pitch must exceed ring_thickness by more than 0.5 mm")
    if p["hub_length"] < p["rings"] * p["ring_pitch"] + p["pilot_length"] + 0.005:
        raise ValueError("hub too short to pass every ring")
    if not 0 <= p["min_offset"] <= p["eccentricity"]:
        raise ValueError("min_offset must lie between 0 and eccentricity")
    if not 0 <= int(p["jam_ring"]) <= int(p["rings"]):
        raise ValueError(f"jam_ring must be 0 (none) or a ring 1..{int(p['rings'])}")


def check_rings(m: mujoco.MjModel, d: mujoco.MjData, truth: dict, p: dict[str, float],
                tol: float = 2e-6) -> None:
    """Clearances as asked, measured with fcl on the generated boxes: each ring's bore
    admits a cylinder of the pilot's radius + radial_clearance (and not wider), each lug
    clears the hub's teeth by tooth_clearance when hub and ring are aligned (a jammed
    ring: interferes), and no ring starts inside its shelf or the one above."""
    import fcl

    r_bore = p["hub_radius"] + p["radial_clearance"]
    t = p["ring_thickness"]
    nh = int(p["hub_teeth"])
    # hub teeth as fcl boxes, placed concentric with a ring at its phase (aligned)
    hw, h = p["hub_tooth_width"], p["tooth_height"]
    inner = p["hub_radius"] - 0.001
    radial_half = 0.5 * (p["hub_radius"] + h - inner)
    for k, ring in enumerate(truth["rings"], start=1):
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"ring{k}")
        teeth = preflight.collidable_geoms(m, [bid])
        c, top = ring["centre"], ring["top_z"]
        preflight.check_round_opening(m, d, teeth, c, r_bore, top, t, f"ring {k}: bore", tol)
        want = -p["jam_interference"] if ring["jammed"] else p["tooth_clearance"]
        gaps = []
        for i in range(nh):
            a = ring["phase"] + 2 * math.pi * i / nh
            rc = inner + radial_half
            R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
            pos = np.array([c[0] + rc * math.cos(a), c[1] + rc * math.sin(a), top - 0.5 * t])
            box = fcl.CollisionObject(fcl.Box(2 * radial_half, hw, 0.8 * t), fcl.Transform(R, pos))
            for g in teeth:
                if not mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g).startswith(f"ring{k}_lug"):
                    continue
                res = fcl.DistanceResult()
                dist = fcl.distance(box, preflight.fcl_object(m, d, g), fcl.DistanceRequest(), res)
                if dist < 0.004:
                    gaps.append(dist)
        least = min(gaps)
        if want > 0 and abs(least - want) > 5e-6:
            raise preflight.PreflightError(f"ring {k}: lugs clear the hub teeth by {least * 1e3:.3f} mm, "
                                           f"asked {want * 1e3:.3f} mm")
        if want <= 0 and least > 0:
            raise preflight.PreflightError(f"ring {k}: a jammed ring's lugs do not interfere")
    fixture = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, FIXTURE_BODY)
    shelves = preflight.collidable_geoms(m, [fixture])
    beds = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"ring{k}_bed")
            for k in range(1, len(truth["rings"]) + 1)]
    preflight.check_resting(m, d, beds, shelves, "a ring")
