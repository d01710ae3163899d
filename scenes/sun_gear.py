"""Sun gear into a planetary set held by its confining ring (004 §4.4, Fig. 4.4 b).

The robot holds a helical sun gear where the peg would be. Below it, three planet gears
stand on a welded carrier at 120°. Each planet turns on a hinge and floats radially on
a slide joint (the radial play 004 mentions); the confining ring, assembled before the
sun, couples the planets kinematically: here MuJoCo joint equalities tie the three hinge
angles together (a ring meshing with three equal planets on a fixed carrier turns them
all alike), and the ring's drag is friction on the first planet's hinge. Without the
ring (``confining_ring: 0``) the planets turn independently, each with a third of it.

The unknown phase: the planets' common rotation is drawn from the seed over one full
tooth pitch; so is each planet's radial position within its play, and the carrier's
centre within ±position_uncertainty. The program cannot see any of it.

Teeth are boxes (a mesh collides as its convex hull): a box per tooth, radial from root
to tip, of constant normal thickness, tilted about its radial axis by the helix angle, so
the teeth are straight helices (over a 10 mm face the chord of the true helix differs
from it by 0.05 mm). Sun teeth lean one way, planet teeth the other, so at the mesh the
sun's tooth lies parallel to the planet's tooth gap: once meshed the sun can only go
down while turning by tan(helix) / r_pitch per metre (+rz, counter-clockwise seen from
above: the "clockwise" of 004, whose z points down). The tilted ends of the teeth are
the only lead-in; there is no tip chamfer.

Tooth thickness is computed from ``backlash`` (the tangential play between a sun tooth
and the planet gap it sits in, both sides together, at the tightest place: the sun's tip
deep in the planet's gap, where box teeth leave the least room), and the pre-flight
measures it with python-fcl along the whole insertion path.

Frame: ``task_frame_origin`` is the nominal gear centre at the top of the planets'
teeth. The sun's tool site is the centre of its bottom face.

Contacts: the sun's teeth and hub carry PART_BIT; planet teeth and the carrier plate
have contype 0, conaffinity PART_BIT, so only the sun tests them. Each planet is its own
body (MuJoCo's midphase culls per body pair), child of the carrier (no carrier-planet
contacts: parent and child are filtered).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import fcl
import mujoco
import numpy as np

from . import preflight
from .base import (ALUMINIUM_DENSITY, FIXTURE_BODY, PART_BIT, TOOL_SITE, contact_class, derive,
                   set_inertial, tool_mount)
from .fixture import Fixture, Param, defaults, tool_point

# the share of the sun's face in mesh that is an assembly (Fixture.assembled)
MESHED = 0.75

PARAMS: dict[str, Param] = {
    "sun_teeth": Param("number", 15, "a multiple of 3: three planets at 120° mesh alike"),
    "planet_teeth": Param("number", 15, "teeth of each planet"),
    "module": Param("length", 0.0025, "pitch radius = module x teeth / 2"),
    "helix_angle": Param("angle", math.radians(15.0), "the teeth's helix angle"),
    "backlash": Param("length", 0.0008, "tangential play of a meshed tooth, both sides"),
    "sun_face_width": Param("length", 0.010, "axial length of the sun's teeth"),
    "planet_face_width": Param("length", 0.012, "axial length of the planets' teeth"),
    "shaft_length": Param("length", 0.030, "sun shaft above the teeth (to the flange)"),
    "radial_play": Param("length", 0.0003, "each planet's radial float, ±"),
    "position_uncertainty": Param("length", 0.0005, "carrier centre drawn within ± this in x and y"),
    "phase_fraction": Param("number", -1, "-1: the set's rotation drawn from the seed; else fixed, as a fraction of a pitch (worst-case scenarios)"),
    "radial_fraction": Param("number", -2, "-2: each planet's float drawn; else all at this x play"),
    "burr": Param("length", 0.0, "extra thickness of planet 0's teeth (a wrong or damaged part): > backlash, it jams"),
    "confining_ring": Param("number", 1, "1: planets' rotations tied (the ring); 0: free"),
    "ring_friction": Param("torque", 0.1, "the ring's drag on the coupled planets' rotation"),
    "ring_inertia": Param("number", 6e-4, "the ring's inertia seen at the planets' rotation (kg·m²)"),
    "planet_damping": Param("rot_damping", 0.002, "on each planet hinge"),
    "radial_stiffness": Param("stiffness", 2000.0, "centring of a planet in its play"),
    "friction": Param("number", 0.3, "steel on steel, dry-ish"),
    "steel_density": Param("number", 7800.0, "the gears' density (kg/m^3)"),
    "tooth_pitch": Param("angle", 0.0, "derived: 2 pi / sun_teeth (0: from the design; given, it must agree)"),
    "turn_per_mm": Param("angle", 0.0, "derived: the helix's turn of the sun per mm of descent (0: from the design)"),
}
DEFAULTS = defaults(PARAMS)  # SI values

DEPTHS = (0.1, 0.5, 0.9)  # where along the face the clearance is measured (fractions)
_BOX, _CYL = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER
_SLIDE, _HINGE = mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE
SUN_RGBA = [0.80, 0.70, 0.35, 1.0]
PLANET_RGBA = [0.55, 0.60, 0.68, 1.0]


@dataclass(frozen=True)
class Tooth:
    """One tooth box in its gear's frame: half sizes (radial, tangential, along the
    tooth), centre, orientation quaternion (w, x, y, z)."""

    half: tuple[float, float, float]
    centre: tuple[float, float, float]
    quat: tuple[float, float, float, float]


@dataclass(frozen=True)
class GearForm:
    """Dimensions shared by both gears (metres, radians)."""

    module: float
    helix: float
    thickness: float  # normal tooth thickness

    def radii(self, teeth: int) -> tuple[float, float, float]:
        """Root, pitch and tip radius (addendum one module, dedendum 1.25)."""
        r = 0.5 * self.module * teeth
        return r - 1.25 * self.module, r, r + self.module


# what the tooth thickness depends on (the bisection below reads nothing else of p)
_THICKNESS_KEYS = ("module", "sun_teeth", "planet_teeth", "backlash", "helix_angle",
                   "sun_face_width", "planet_face_width")


def tooth_thickness(p: dict[str, float]) -> float:
    """Normal thickness of the box teeth that leaves ``backlash`` (both sides together)
    between the sun and a planet, at the tightest place along the insertion path.

    Box teeth are not conjugate profiles: besides the tooth in the gap on the line of
    centres, its neighbours come close to the planet's (and straight tilted boxes only
    approximate a helix). So the thickness is found by bisection on the smallest
    python-fcl distance between the sun's teeth and one centred planet's teeth, at the
    meshed angle at three depths. Both gears get the same thickness. The bisection (30
    distance sweeps, about a quarter of a second) is made once per set of dimensions:
    every seed of a scenario builds the same gears.
    """
    return _tooth_thickness(tuple(float(p[k]) for k in _THICKNESS_KEYS))


@lru_cache(maxsize=64)
def _tooth_thickness(dims: tuple[float, ...]) -> float:
    p = dict(zip(_THICKNESS_KEYS, dims))
    m, ns, npl = p["module"], int(p["sun_teeth"]), int(p["planet_teeth"])
    a = 0.5 * m * (ns + npl)
    want = 0.5 * p["backlash"]

    def clearance(t: float) -> float:
        form = GearForm(m, p["helix_angle"], t)
        sun = gear_teeth(form, ns, p["sun_face_width"], p["sun_face_width"], +form.helix, 0.0)
        planet = _objects(gear_teeth(form, npl, p["planet_face_width"], 0.0, -form.helix,
                                     math.pi + math.pi / npl), 0.0, (a, 0.0, 0.0))
        best = math.inf
        for depth in DEPTHS:
            depth *= min(p["sun_face_width"], p["planet_face_width"])
            rz = mesh_angle(p, form, 0.0, depth)
            best = min(best, _min_distance(_objects(sun, rz, (0.0, 0.0, -depth)), planet))
        return best

    lo, hi = 0.05 * m, 0.5 * math.pi * m  # thin teeth clear, half the pitch cannot
    if clearance(lo) < want:
        raise ValueError(f"backlash {p['backlash'] * 1e3:.2f} mm leaves no tooth: reduce it")
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if clearance(mid) > want else (lo, mid)
    return lo


def _objects(teeth: list[Tooth], rz: float, pos) -> list[fcl.CollisionObject]:
    """fcl boxes of a gear's teeth, the gear's frame turned by rz and placed at pos."""
    c, s = math.cos(rz), math.sin(rz)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    return [fcl.CollisionObject(fcl.Box(*(2.0 * np.array(t.half))),
                                fcl.Transform(Rz @ _quat_matrix(t.quat), Rz @ np.array(t.centre) + pos))
            for t in teeth]


def _min_distance(objs_a, objs_b) -> float:
    """Smallest signed distance between two sets of fcl objects (negative: the deepest
    penetration)."""
    best = math.inf
    req = fcl.DistanceRequest(enable_signed_distance=True)
    creq = fcl.CollisionRequest(num_max_contacts=1, enable_contact=True)
    for a in objs_a:
        for b in objs_b:
            res = fcl.CollisionResult()
            if fcl.collide(a, b, creq, res):
                best = min(best, -max((c.penetration_depth for c in res.contacts), default=0.0))
            else:
                best = min(best, fcl.distance(a, b, req, fcl.DistanceResult()))
    return best


def _quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def gear_teeth(form: GearForm, teeth: int, face: float, z_top: float, lean: float,
               first_angle: float) -> list[Tooth]:
    """Box teeth of one gear in its frame (axis z): tooth k at angle first_angle +
    2 pi k / teeth, spanning z_top - face .. z_top, tilted by ``lean`` about its radial
    axis (+helix for the sun, -helix for the planets: see the module doc)."""
    root, _, tip = form.radii(teeth)
    hr, ht = 0.5 * (tip - root), 0.5 * form.thickness
    hz = 0.5 * face / math.cos(form.helix)
    rc, zc = 0.5 * (root + tip), z_top - 0.5 * face
    tilt = (math.cos(0.5 * lean), math.sin(0.5 * lean), 0.0, 0.0)
    out = []
    for k in range(teeth):
        a = first_angle + 2.0 * math.pi * k / teeth
        q = _quat_mul((math.cos(0.5 * a), 0.0, 0.0, math.sin(0.5 * a)), tilt)
        out.append(Tooth((hr, ht, hz), (rc * math.cos(a), rc * math.sin(a), zc), q))
    return out


def mesh_angle(p: dict[str, float], form: GearForm, phase: float, depth: float) -> float:
    """The sun's rz (task frame) at which it meshes, its bottom ``depth`` below the
    planets' tops, with the planetary set turned by ``phase`` (ground truth: for checks
    only).

    Box teeth mesh on the line of centres (they are not conjugate profiles: rolled far
    off it they bind), so the phase turns the whole set, planets on their lines of
    centres with a gap facing the sun. Along the tooth the centre line shifts by
    tan(helix) per metre of height; the sun's tooth centre line must lie on the gap
    line at the planets' mid face."""
    r_s = 0.5 * p["module"] * p["sun_teeth"]
    lead = math.tan(form.helix) / r_s
    # sun tooth centre line at world height z: angle rz - (z - z_b - Ls/2) lead;
    # planet gap centre at z = -Lp/2: angle phase
    z_b = -depth
    return phase + (-0.5 * p["planet_face_width"] - z_b - 0.5 * p["sun_face_width"]) * lead


def add_sun(spec: mujoco.MjSpec, p: dict[str, float], form: GearForm) -> tuple[float, list[Tooth]]:
    """The sun gear under the robot's mount: a shaft, a hub at root radius, box teeth;
    site ``tool`` at the bottom face's centre. Returns its mass and its teeth (sun frame,
    origin at the tool site)."""
    mount_body, mount_pos = tool_mount(spec)
    ns = int(p["sun_teeth"])
    root, r_pitch, tip = form.radii(ns)
    L, shaft = p["sun_face_width"], p["shaft_length"]
    length = L + shaft
    body = mount_body.add_body(name="sun", pos=mount_pos.tolist())
    mass = p["steel_density"] * math.pi * r_pitch ** 2 * L + ALUMINIUM_DENSITY * math.pi * (0.6 * root) ** 2 * shaft
    ixx = mass * (3 * r_pitch ** 2 + length ** 2) / 12.0
    set_inertial(body, mass, [0, 0, -length + 0.5 * L], [ixx, ixx, 0.5 * mass * r_pitch ** 2])
    cls = contact_class(spec)
    bits = dict(contype=1 | PART_BIT, friction=[p["friction"], 0.005, 0.0001])
    body.add_geom(cls, name="sun_shaft", type=_CYL, size=[0.6 * root, 0.5 * shaft, 0],
                  pos=[0, 0, -0.5 * shaft], rgba=SUN_RGBA, **bits)
    body.add_geom(cls, name="sun_hub", type=_CYL, size=[root, 0.5 * L, 0],
                  pos=[0, 0, -length + 0.5 * L], rgba=SUN_RGBA, **bits)
    # teeth in the frame of the tool site (bottom face centre), pointing at 0, 120, 240 deg
    teeth = gear_teeth(form, ns, L, L, +form.helix, 0.0)
    for k, t in enumerate(teeth):
        body.add_geom(cls, name=f"sun_tooth{k}", type=_BOX, size=list(t.half),
                      pos=[t.centre[0], t.centre[1], t.centre[2] - length], quat=list(t.quat),
                      rgba=SUN_RGBA, **bits)
    body.add_site(name=TOOL_SITE, pos=[0, 0, -length], size=[0.003, 0, 0])
    return body.mass, teeth


def add_planetary(spec: mujoco.MjSpec, centre, p: dict[str, float], form: GearForm,
                  phase: float, radial: np.ndarray) -> None:
    """Carrier (welded) with three planets on radial slides and hinges, coupled by the
    confining ring (joint equalities), teeth tops at centre[2]."""
    cx, cy, top = map(float, centre)
    ns, npl = int(p["sun_teeth"]), int(p["planet_teeth"])
    a = 0.5 * p["module"] * (ns + npl)
    Lp = p["planet_face_width"]
    _, r_p, tip_p = form.radii(npl)
    # the unknown phase: the whole set turned about the gear centre (planets and their
    # gaps stay on their lines of centres, where box teeth fit; see mesh_angle)
    carrier = spec.worldbody.add_body(name=FIXTURE_BODY, pos=[cx, cy, top],
                                      quat=[math.cos(0.5 * phase), 0, 0, math.sin(0.5 * phase)])
    set_inertial(carrier, 3.0, [0, 0, -Lp], [0.01, 0.01, 0.02])
    cls = contact_class(spec)
    plate_t = 0.005
    plate_top = -Lp - 0.003
    fixed = dict(contype=0, conaffinity=PART_BIT, friction=[p["friction"], 0.005, 0.0001])
    carrier.add_geom(cls, name="carrier_plate", type=_CYL, size=[a + tip_p + 0.005, 0.5 * plate_t, 0],
                     pos=[0, 0, plate_top - 0.5 * plate_t], rgba=[0.35, 0.35, 0.4, 1], **fixed)
    leg_h = top + plate_top - plate_t
    carrier.add_geom(cls, name="carrier_post", type=_CYL, size=[0.02, 0.5 * leg_h, 0],
                     pos=[0, 0, plate_top - plate_t - 0.5 * leg_h], rgba=[0.35, 0.35, 0.4, 1],
                     contype=0, conaffinity=0)
    mass = p["steel_density"] * math.pi * r_p ** 2 * Lp
    izz = 0.5 * mass * r_p ** 2
    ixx = mass * (3 * r_p ** 2 + Lp ** 2) / 12.0
    # gap at body angle pi faces the sun: teeth at pi +- pi/N
    teeth = gear_teeth(form, npl, Lp, 0.0, -form.helix, math.pi + math.pi / npl)
    ring = bool(p["confining_ring"])
    for k in range(3):
        psi = 2.0 * math.pi * k / 3.0
        pos = [(a + radial[k]) * math.cos(psi), (a + radial[k]) * math.sin(psi), 0.0]
        # the slide lives in a body aligned with the radius; the planet turns below it
        slider = carrier.add_body(name=f"planet{k}_axle", pos=pos,
                                  quat=[math.cos(0.5 * psi), 0, 0, math.sin(0.5 * psi)])
        set_inertial(slider, 0.02, [0, 0, -0.5 * Lp], [1e-6, 1e-6, 1e-6])
        slider.add_joint(name=f"planet{k}_radial", type=_SLIDE, axis=[1, 0, 0],
                         range=[-p["radial_play"] - radial[k], p["radial_play"] - radial[k]],
                         stiffness=p["radial_stiffness"], springref=-radial[k], damping=5.0)
        planet = slider.add_body(name=f"planet{k}")
        set_inertial(planet, mass, [0, 0, -0.5 * Lp], [ixx, ixx, izz])
        # The ring's drag as dry friction with a stiff constraint: MuJoCo's default
        # (solref 0.02) lets a light planet creep at a tenth of its free acceleration
        # under any torque below the friction, and the helix then spins the planets
        # instead of the sun. The ring's inertia, reflected, is the armature.
        planet.add_joint(name=f"planet{k}_spin", type=_HINGE, axis=[0, 0, 1],
                         damping=p["planet_damping"], armature=p["ring_inertia"] / 3.0,
                         frictionloss=(p["ring_friction"] if k == 0 else 0.0) if ring
                         else p["ring_friction"] / 3.0,
                         solref_friction=[0.002, 1], solimp_friction=[0.95, 0.99, 0.0005, 0.5, 2])
        planet.add_geom(cls, name=f"planet{k}_hub", type=_CYL, size=[form.radii(npl)[0], 0.5 * Lp, 0],
                        pos=[0, 0, -0.5 * Lp], rgba=PLANET_RGBA, **fixed)
        for j, t in enumerate(teeth):
            half = list(t.half)
            if k == 0:  # every tooth: the planets turn, another gap would come round
                half[1] += 0.5 * p["burr"]
            planet.add_geom(cls, name=f"planet{k}_tooth{j}", type=_BOX, size=half,
                            pos=list(t.centre), quat=list(t.quat), rgba=PLANET_RGBA, **fixed)
    if ring:
        for k in (1, 2):  # the ring: every planet turns as planet 0 does
            spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1="planet0_spin",
                              name2=f"planet{k}_spin", data=[0, 1, 0, 0, 0] + [0] * 7)


def _quat_matrix(q) -> np.ndarray:
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def sun_clearance(m: mujoco.MjModel, d: mujoco.MjData, teeth: list[Tooth], centre,
                  z_bottom: float, rz: float) -> float:
    """Smallest distance (m) from the sun's teeth, bottom face centre at (centre xy,
    z_bottom) and turned by rz, to any planet geom of the compiled model; negative (a
    penetration depth) if they overlap."""
    planets = [preflight.fcl_object(m, d, g) for g in range(m.ngeom)
               if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith("planet")]
    return _min_distance(_objects(teeth, rz, np.array([centre[0], centre[1], z_bottom])), planets)


def check_mesh(m: mujoco.MjModel, d: mujoco.MjData, truth: dict, teeth: list[Tooth],
               p: dict[str, float], form: GearForm) -> None:
    """The compiled gears are what was asked: with the planets centred in their play,
    the sun clears them by backlash / 2 along the whole helical insertion path; where
    they float (as drawn) it still clears them; and straight down, half a pitch off the
    mesh, it cannot enter at all. ``d`` is left as the model's initial state."""
    centre = truth["gear_centre"]
    want = 0.5 * p["backlash"]
    radial = [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"planet{k}_radial")]
              for k in range(3)]
    depths = [f * min(p["sun_face_width"], p["planet_face_width"]) for f in DEPTHS]
    for centred in (True, False):
        d.qpos[radial] = -np.asarray(truth["radial"]) if centred else 0.0
        mujoco.mj_kinematics(m, d)
        c = min(sun_clearance(m, d, teeth, centre, centre[2] - z, mesh_angle(p, form, truth["phase"], z))
                for z in depths)
        if p["burr"] > 0.0:  # a defective part: its burr must block the mesh
            if c > 0.0 and not centred:
                raise preflight.PreflightError(f"a {p['burr'] * 1e3:.2f} mm burr does not block the mesh")
            continue
        if (centred and not 0.95 * want < c < 1.05 * want) or (not centred and c <= 0.0):
            where = "centred" if centred else "as they float"
            raise preflight.PreflightError(
                f"meshed sun clears the planets ({where}) by {c * 1e3:.3f} mm along the insertion, "
                f"asked {want * 1e3:.3f} mm (backlash {p['backlash'] * 1e3:.2f} mm)")
    d.qpos[radial] = 0.0
    mujoco.mj_kinematics(m, d)
    off = mesh_angle(p, form, truth["phase"], 0.0) + truth["pitch"] / 2
    if sun_clearance(m, d, teeth, centre, centre[2] - 0.002, off) > 0:
        raise preflight.PreflightError("the sun enters the planets half a pitch off the mesh")


class SunGear(Fixture):
    name = "sun_gear"
    params = PARAMS
    part_body = "sun"

    def prepare(self, rng):
        p, origin = self.p, self.origin
        if int(p["sun_teeth"]) % 3:
            raise ValueError(f"sun_teeth must be a multiple of 3 for three planets, got {int(p['sun_teeth'])}")
        self.pitch = pitch = 2.0 * math.pi / int(p["sun_teeth"])
        self.lead = lead = math.tan(p["helix_angle"]) / (0.5 * p["module"] * p["sun_teeth"])  # rad per m
        derive(p, "tooth_pitch", pitch, "sun_teeth")
        derive(p, "turn_per_mm", lead * 1e-3, "helix_angle, module and sun_teeth")
        self.phase = rng.uniform(0.0, pitch)                         # the set's unknown rotation
        self.radial = rng.uniform(-1.0, 1.0, size=3) * p["radial_play"]  # where each planet floats
        if p["phase_fraction"] >= 0:
            self.phase = p["phase_fraction"] * pitch
        if p["radial_fraction"] >= -1:
            self.radial = np.full(3, p["radial_fraction"] * p["radial_play"])
        u = p["position_uncertainty"]
        self.offset = rng.uniform(-u, u, size=2)
        self.centre = np.array([origin[0] + self.offset[0], origin[1] + self.offset[1], origin[2]])
        self.form = GearForm(p["module"], p["helix_angle"], tooth_thickness(p))

    def add_part(self, spec):
        mass, self.teeth = add_sun(spec, self.p, self.form)
        return mass

    def add_fixture(self, spec):
        add_planetary(spec, self.centre, self.p, self.form, self.phase, self.radial)

    def truth(self, m):
        pitch = self.pitch
        entry = mesh_angle(self.p, self.form, self.phase, 0.0)
        return {
            "gear_centre": self.centre, "centre_offset": self.offset, "phase": self.phase,
            "radial": self.radial, "pitch": pitch, "tooth_thickness": self.form.thickness,
            "sun_mass": self.part_mass,
            # the sun's rz at which its teeth enter the gaps, wrapped to +- half a pitch
            "mesh_rz": (entry + 0.5 * pitch) % pitch - 0.5 * pitch,
            "lead": self.lead,  # rad per m
            "top_z": float(self.origin[2]),
        }

    def check(self, m, d, truth):
        check_mesh(m, d, truth, self.teeth, self.p, self.form)

    def assembled(self, m, d, truth):
        """The sun in mesh over three quarters of its face: its bottom face that far below
        the planets' true tops (its teeth can only be there between the planets' teeth),
        on the set's axis within the planets' radial play. 004 §4.4 calls the insertion
        complete when the part is in deeper than a set threshold, read from the gripper's
        height; a sun meshed only partway is not assembled, however easily it would go on
        (a task that stops there has failed). The task's threshold (8 mm of the 10 mm face,
        as the arm senses its height) is set half a millimetre deeper than this, so an
        accept is an assembly even where the sensed height is that far off the part's."""
        tip = tool_point(m, d)
        depth = truth["top_z"] - tip[2]
        off = float(np.hypot(*(tip[:2] - np.asarray(truth["gear_centre"])[:2])))
        ok = depth >= MESHED * self.p["sun_face_width"] and off <= self.p["radial_play"] + 1e-3
        return ok, f"sun {depth * 1e3:.1f} mm below the planets' tops, {off * 1e3:.2f} mm off the axis"
