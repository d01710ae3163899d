"""Multi-tier container (004 §5.1): a peg passes the holes of a stack of loose layers.

Six 160 × 170 × 11 mm layers lie in a 190 × 200 mm container. Each has one round hole,
58 or 74 mm, somewhere in it; the layers slide in x-y and turn about z under the peg,
against friction, until a wall stops them. The peg (51 mm) must find each hole in turn.

Layers rest on each other: each layer's "bed" box lies on the bed below, so a layer's
friction grows with what presses on it. That matters to the program: the layer being
searched carries the peg's 20 N and stays put under the sliding peg, while the layers
above it, carrying only their own weight, slide with the peg's shaft to the walls
(boundary location). Layer-on-layer friction (plexiglass, 0.6) is set above peg-on-layer
friction (0.3) so the searched layer holds with margin. MuJoCo's soft friction lets a
loaded contact creep below its friction limit; this scene uses elliptic friction cones
with impratio 100, MuJoCo's documented remedy: a layer pushed with 6 N under a 20 N press
creeps 0.02 mm/s instead of 1.2 mm/s (pyramidal, impratio 1).

Frame: ``task_frame_origin`` is the nominal centre of the container at the height of
the top layer's upper face. Layer 1 is the top one. As in 004 (state S1, "the controller
is given prior information about the position of the hole on the first layer") the top
layer lies centred with its hole at the origin; every other layer's hole is drawn from
the seed, as is where each lower layer lies in the container.

Contact groups, so that only meaningful pairs are tested (and paid for):
  PART_BIT  the peg and the hole geometry of every layer (nothing else tests the holes);
  BED_BIT   each layer's "bed" box (its full footprint) and the container walls: a layer
            slides into a wall edge first. The peg never touches a bed (it would block
            the holes).
  FOOT_BIT  each layer's foot, a small sphere at the middle of its lower face, and the bed
            below it (or the container floor): how a layer rests on the one below.

A layer has no tilt (its joints are x, y, z and yaw), so one contact carries its weight
and the load on it as well as a face-to-face patch does. The foot's contact has a fourth,
torsional friction row whose coefficient (friction times half the layer's diagonal) gives
the yaw friction torque the four corner contacts of two stacked beds gave: four rows
instead of the beds' twelve (four corners by three), and one sphere-box test instead of a
box-box one, per layer (docs/performance.md).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from . import display, preflight
from .base import FIXTURE_BODY, PART_BIT, add_peg, set_inertial
from .fixture import Fixture, Param, carried_point, defaults, tool_point
from .geometry import holed_plate

PARAMS: dict[str, Param] = {
    "layers": Param("number", 6, "layers in the stack"),
    "layer_width": Param("length", 0.160, "a layer's size along x"),
    "layer_depth": Param("length", 0.170, "a layer's size along y"),
    "layer_thickness": Param("length", 0.011, "a layer's thickness"),
    "container_width": Param("length", 0.190, "the container's inside along x"),
    "container_depth": Param("length", 0.200, "the container's inside along y"),
    "small_hole": Param("length", 0.058, "the small hole's diameter"),
    "large_hole": Param("length", 0.074, "the large hole's diameter"),
    "large_hole_fraction": Param("number", 0.5, "chance that a lower layer's hole is the large one"),
    "max_hole_offset": Param("length", 0.0275, "hole centre from its layer's centre (a disc); with the layers' 15 mm play, up to 004's 42.5 mm eccentricity"),
    "min_eccentricity": Param("length", 0.0, "lower holes at least this far from the container's centre at the start (worst-case scenarios)"),
    "peg_diameter": Param("length", 0.051, "the peg's diameter"),
    "peg_length": Param("length", 0.120, "the peg's length: long enough to pass all six layers"),
    "layer_density": Param("number", 1190.0, "the layers' density, plexiglass (kg/m^3)"),
    "layer_friction": Param("number", 0.6, "plexiglass on plexiglass (layer on layer, on the container)"),
    "peg_friction": Param("number", 0.3, "the peg on a layer's hole geometry"),
    "segments": Param("number", 24, "wedge boxes around each hole"),
}
DEFAULTS = defaults(PARAMS)  # SI values, for code that draws layouts outside a build

BED_BIT = 2
FOOT_BIT = 4
_BOX = mujoco.mjtGeom.mjGEOM_BOX
_SLIDE, _HINGE = mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE
LAYER_RGBA = [0.70, 0.80, 0.90, 0.55]  # plexiglass
CONTAINER_RGBA = [0.45, 0.40, 0.35, 1.0]


def draw_layout(p: dict[str, float], rng: np.random.Generator, tries: int = 10000,
                diameters: list[float] | None = None) -> list[dict]:
    """Per layer (top first): hole diameter, hole centre in the layer, layer centre in
    the container (x, y), all in metres, container-centred.

    Layouts are drawn until the assembly is possible: a peg inside the holes of the
    layers above can reach each lower hole (see ``reachable``). Deterministic per rng.
    ``diameters`` (one per layer) fixes the holes' sizes instead of drawing them; a
    ``max_layer_offset`` in ``p`` keeps lower layers that near the container's centre
    (by default they lie anywhere it allows).
    """
    n = int(p["layers"]) if diameters is None else len(diameters)
    play = (0.5 * (p["container_width"] - p["layer_width"]),
            0.5 * (p["container_depth"] - p["layer_depth"]))
    # anywhere the layer can lie, 0.5 mm short of the walls (no initial contact)
    spread = [min(max(a - 5e-4, 0.0), p.get("max_layer_offset", a)) for a in play]
    top = {"hole_diameter": p["small_hole"] if diameters is None else diameters[0],
           "hole_in_layer": (0.0, 0.0), "layer_xy": (0.0, 0.0)}
    for _ in range(tries):
        out = [top]
        for k in range(1, n):
            if diameters is None:
                large = rng.random() < p["large_hole_fraction"]
                diameter = p["large_hole"] if large else p["small_hole"]
            else:
                diameter = diameters[k]
            rho = p["max_hole_offset"] * math.sqrt(rng.random())  # uniform over the disc
            phi = rng.uniform(0.0, 2.0 * math.pi)
            out.append({
                "hole_diameter": diameter,
                "hole_in_layer": (rho * math.cos(phi), rho * math.sin(phi)),
                "layer_xy": (rng.uniform(-1, 1) * spread[0], rng.uniform(-1, 1) * spread[1]),
            })
        if all(reachable(out[:k], out[k], play, p["peg_diameter"]) for k in range(1, n)) \
                and all(eccentricity(lay) >= p["min_eccentricity"] for lay in out[1:]):
            return out
    raise ValueError(f"no feasible multi-tier layout in {tries} draws: holes too far apart "
                     "for the layers' play (reduce max_hole_offset or min_eccentricity)")


def eccentricity(layer: dict) -> float:
    """How far a layer's hole lies from the container's centre (m)."""
    return math.hypot(layer["layer_xy"][0] + layer["hole_in_layer"][0],
                      layer["layer_xy"][1] + layer["hole_in_layer"][1])


def reachable(above: list[dict], layer: dict, play, peg_diameter: float, margin: float = 5e-4) -> bool:
    """Can a peg inside the holes of every layer in ``above`` reach ``layer``'s hole?

    A peg in layer j's hole lies within its clearance of hole_j + c, where c is where the
    layer lies, anywhere in the container's play box: the peg can be at P if P - hole_j
    is within that clearance of the box. ``layer``'s hole is taken where it lies now.
    """
    hx = layer["layer_xy"][0] + layer["hole_in_layer"][0]
    hy = layer["layer_xy"][1] + layer["hole_in_layer"][1]
    for j in above:
        # a hole barely wider than the peg (a jam scenario) pins the peg to it, no more
        clearance = max(0.5 * (j["hole_diameter"] - peg_diameter) - margin, 0.0)
        dx = abs(hx - j["hole_in_layer"][0]) - play[0]
        dy = abs(hy - j["hole_in_layer"][1]) - play[1]
        if math.hypot(max(dx, 0.0), max(dy, 0.0)) > clearance:
            return False
    return True


def add_container(spec: mujoco.MjSpec, origin, p: dict[str, float]) -> None:
    """Floor and four walls, welded to the world; the floor's top at the stack's bottom."""
    ox, oy, oz = map(float, origin)
    body = spec.worldbody.add_body(name=FIXTURE_BODY, pos=[ox, oy, oz])
    set_inertial(body, 5.0, [0, 0, 0], [0.1, 0.1, 0.1])
    stack = p["layers"] * p["layer_thickness"]
    wall_h = stack + 0.010
    cw, cd, t = p["container_width"], p["container_depth"], 0.010
    bottom = -stack

    def add(name, half, centre, bits):
        body.add_geom(name=name, type=_BOX, size=list(half), pos=list(centre),
                      contype=0, conaffinity=bits | 1,
                      friction=[p["layer_friction"], 0.005, 0.0001],
                      solref=[0.002, 1], solimp=[0.95, 0.99, 0.0005, 0.5, 2], rgba=CONTAINER_RGBA)

    add("container_floor", (0.5 * cw + t, 0.5 * cd + t, 0.5 * t), (0, 0, bottom - 0.5 * t), FOOT_BIT)
    zc = bottom + 0.5 * wall_h
    add("wall_x-", (0.5 * t, 0.5 * cd + t, 0.5 * wall_h), (-0.5 * cw - 0.5 * t, 0, zc), BED_BIT)
    add("wall_x+", (0.5 * t, 0.5 * cd + t, 0.5 * wall_h), (0.5 * cw + 0.5 * t, 0, zc), BED_BIT)
    add("wall_y-", (0.5 * cw, 0.5 * t, 0.5 * wall_h), (0, -0.5 * cd - 0.5 * t, zc), BED_BIT)
    add("wall_y+", (0.5 * cw, 0.5 * t, 0.5 * wall_h), (0, 0.5 * cd + 0.5 * t, zc), BED_BIT)


def add_layer(spec: mujoco.MjSpec, k: int, origin, layout: dict, p: dict[str, float],
              boxes=None, openings=None) -> None:
    """Layer ``k`` (1 = top): a body free in x, y, z and yaw, a bed box, hole boxes
    (``boxes`` from scenes.geometry, in the layer's frame, with ``openings``, their 2-D
    outlines for the display mesh; default a round hole)."""
    ox, oy, oz = map(float, origin)
    t, w, dpt = p["layer_thickness"], p["layer_width"], p["layer_depth"]
    lx, ly = layout["layer_xy"]
    top = oz - (k - 1) * t
    body = spec.worldbody.add_body(name=f"layer{k}", pos=[ox + lx, oy + ly, top])
    hole_area = math.pi * 0.25 * layout["hole_diameter"] ** 2
    mass = p["layer_density"] * t * (w * dpt - hole_area)
    set_inertial(body, mass, [0, 0, -0.5 * t],
                 [mass * (dpt ** 2 + t ** 2) / 12, mass * (w ** 2 + t ** 2) / 12,
                  mass * (w ** 2 + dpt ** 2) / 12])
    for axis, name in (([1, 0, 0], "x"), ([0, 1, 0], "y"), ([0, 0, 1], "z")):
        body.add_joint(name=f"layer{k}_{name}", type=_SLIDE, axis=axis)
    body.add_joint(name=f"layer{k}_yaw", type=_HINGE, axis=[0, 0, 1])
    friction = [p["layer_friction"], 0.005, 0.0001]
    contact = dict(solref=[0.002, 1], solimp=[0.95, 0.99, 0.0005, 0.5, 2], margin=0, gap=0)
    # The bed sits in a welded child body: MuJoCo filters pairs body by body, and with
    # the bed in the layer body every layer pair would run its 29 x 29 geom pairs through
    # the midphase (~20 µs a step each). Drawn invisible (group 3): the holes show it.
    support = body.add_body(name=f"layer{k}_support")
    set_inertial(support, 1e-3, [0, 0, -0.5 * t], [1e-6, 1e-6, 1e-6])
    support.add_geom(name=f"layer{k}_bed", type=_BOX, size=[0.5 * w, 0.5 * dpt, 0.5 * t],
                     pos=[0, 0, -0.5 * t], contype=BED_BIT, conaffinity=FOOT_BIT,
                     friction=friction, group=3, rgba=[0, 0, 0, 0], **contact)
    # the foot: see the module doc (its bottom flush with the bed's lower face)
    r = 0.25 * t
    torsion = p["layer_friction"] * 0.5 * math.hypot(w, dpt)
    support.add_geom(name=f"layer{k}_foot", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0],
                     pos=[0, 0, -t + r], contype=FOOT_BIT, conaffinity=0, condim=4,
                     friction=[p["layer_friction"], torsion, 0.0001], group=3, rgba=[0, 0, 0, 0],
                     **contact)
    if boxes is None:
        boxes = holed_plate(w, dpt, t, layout["hole_in_layer"], layout["hole_diameter"], int(p["segments"]))
        openings = [display.circle(layout["hole_in_layer"], layout["hole_diameter"])]
    for i, b in enumerate(boxes):
        display.hide(body.add_geom(name=f"layer{k}_hole{i}", type=_BOX, size=list(b.half),
                                   pos=list(b.centre), quat=b.quat, contype=0, conaffinity=PART_BIT,
                                   friction=[p["peg_friction"], 0.005, 0.0001],
                                   rgba=LAYER_RGBA, **contact))
    profile = display.plate_profile(w, dpt, openings)
    display.attach(spec, body, f"layer{k}_mesh", display.extrude(profile, t), LAYER_RGBA)


class MultiTier(Fixture):
    name = "multi_tier"
    params = PARAMS
    elliptic_cones = True  # see the module doc: creep
    # A searching peg lying flat with its rim over a hole's wedges meets, at MuJoCo's
    # default ccd tolerance, a false 5-10 mm sideways contact for one step, which throws
    # the Gen3 Lite's wrist roll past its speed limit (Kinova seed 702: 7.7 mm in layer 2);
    # 1e-7 finds the true contact at the layer's face, as on the plate and the maze
    # (tests/test_scene_multi_tier.py).
    ccd_tolerance = 1e-7

    def prepare(self, rng):
        self.layout = draw_layout(self.p, rng)

    def add_part(self, spec):
        return add_peg(spec, self.p["peg_diameter"], self.p["peg_length"])

    def add_fixture(self, spec):
        add_container(spec, self.origin, self.p)
        for k, lay in enumerate(self.layout, start=1):
            add_layer(spec, k, self.origin, lay, self.p)

    def truth(self, m):
        p, origin, t = self.p, self.origin, self.p["layer_thickness"]
        return {"layers": layer_truth(origin, self.layout, t), "peg_diameter": p["peg_diameter"],
                "peg_length": p["peg_length"], "peg_mass": self.part_mass, "layer_thickness": t,
                "container_floor_z": float(origin[2] - len(self.layout) * t)}

    def check(self, m, d, truth):
        check_layers(m, d, truth)

    def assembled(self, m, d, truth):
        return through_every_layer(m, d, truth)

    def loose_bodies(self):
        return [f"layer{k}" for k in range(1, len(self.layout) + 1)]


def through_every_layer(m, d, truth: dict):
    """The peg tip in the bottom layer's hole, where that (loose) layer now is: below
    every layer above it, so through all their holes."""
    from .peg_in_hole import in_hole

    k = len(truth["layers"])
    bottom = truth["layers"][-1]
    c0 = [*bottom["hole_centre"], bottom["top_z"]]
    c = carried_point(m, d, f"layer{k}", c0)
    return in_hole(tool_point(m, d), c, c[2], bottom["hole_diameter"], truth["peg_diameter"],
                   f"layer {k} (the bottom one)")


def layer_truth(origin, layout: list[dict], t: float, kinds=None) -> list[dict]:
    """Each layer's top, hole and centre in the world (at t = 0), top layer first."""
    layers = []
    for k, lay in enumerate(layout):
        (lx, ly), (hx, hy) = lay["layer_xy"], lay["hole_in_layer"]
        layers.append({
            **({"type": kinds[k]} if kinds else {}),
            "top_z": float(origin[2] - k * t),
            "hole_diameter": lay["hole_diameter"],
            "hole_centre": np.array([origin[0] + lx + hx, origin[1] + ly + hy]),  # at t = 0
            "layer_centre": np.array([origin[0] + lx, origin[1] + ly]),
        })
    return layers


def check_layers(m: mujoco.MjModel, d: mujoco.MjData, truth: dict, tol: float = 2e-5) -> None:
    """Each layer's hole opens exactly its diameter; no layer starts inside the container
    walls or another layer."""
    if truth["peg_diameter"] >= min(l["hole_diameter"] for l in truth["layers"]):
        raise preflight.PreflightError("peg_diameter must be smaller than every hole")
    t = truth["layer_thickness"]
    for k, layer in enumerate(truth["layers"], start=1):
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"layer{k}")
        holes = [g for g in preflight.collidable_geoms(m, [bid]) if m.geom_conaffinity[g] == PART_BIT]
        preflight.check_round_opening(m, d, holes, layer["hole_centre"], 0.5 * layer["hole_diameter"],
                                      layer["top_z"], t, f"layer {k}: hole", tol)
    fixture = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, FIXTURE_BODY)
    walls = preflight.collidable_geoms(m, [fixture])
    beds = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"layer{k}_bed")
            for k in range(1, len(truth["layers"]) + 1)]
    preflight.check_resting(m, d, beds, walls, "a layer")
