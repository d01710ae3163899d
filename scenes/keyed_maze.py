"""Keyed maze (004 §5.6): a keyed peg through a stack of loose layers of three types.

The peg (51 mm) carries a 13 mm wide key, 9 mm thick, flush with its bottom face and
jutting 9 mm out along the peg's +x. The layers are the multi-tier container's
(``scenes/multi_tier.py``: same container, beds, friction, collision bits), with three
kinds of opening (004 Fig. 5.12):

  C   a 74 mm circle: peg and key turn freely in it;
  SS  a 58 mm circle with one small slot, the key's width plus ``slot_tolerance`` (5°)
      of turn, on the layer's +x or -x side;
  DS  a 58 mm circle with two opposing slots ``double_slot_width`` (90°) wide, along x.

The order is random with C on top and at the bottom (by default 3 C, 2 SS, 1 DS), and
every drawn stack can be assembled: within a run of slotted layers between two C layers
the key cannot turn far, so all SS slots of a run face the same way (a DS passes either
way). Which way a DS is entered still matters: entered by the wrong slot above an SS, the
key must go back up into the C above, turn half a turn and come down the other slot.
``layer_code`` fixes an order (digits top to bottom: 1 C, 2 DS, 3 SS +x, 4 SS -x; 0
draws it from the seed); ``jammed_layer`` narrows one slotted layer's slots below the
key's width (the part can never go through: a jam).

Frame and placement as in multi_tier: ``task_frame_origin`` is the container's centre on
the top layer's upper face; the top layer lies centred with its hole at the origin; the
others lie and hold their holes within ``max_layer_offset`` and ``max_hole_offset``.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

import shapely.geometry as sg

from . import display, multi_tier, preflight
from .base import PART_BIT, add_peg, derive
from .fixture import Fixture, Param, defaults
from .geometry import holed_plate, profiled_plate

PARAMS: dict[str, Param] = {
    **{k: v for k, v in multi_tier.PARAMS.items() if k not in ("layers", "large_hole_fraction")},
    "circle_layers": Param("number", 3, "C layers, among them the top and the bottom one"),
    "small_slot_layers": Param("number", 2, "SS layers (one small slot)"),
    "double_slot_layers": Param("number", 1, "DS layers (two opposing slots)"),
    "key_width": Param("length", 0.013, "the key's width"),
    "key_thickness": Param("length", 0.009, "the key's thickness, flush with the peg's bottom face"),
    "key_reach": Param("length", 0.009, "how far the key juts out of the peg"),
    "key_edge_radius": Param("length", 0.0005, "radius of the key's two long bottom edges"),
    "slot_tolerance": Param("angle", math.radians(5.0), "turn the key has in an SS slot, peg centred"),
    "double_slot_width": Param("angle", math.radians(90.0), "each DS slot's angular width"),
    "slot_reach": Param("length", 0.0395, "a slot's outer radius (key tip + the peg's play)"),
    "max_hole_offset": Param("length", 0.002, "hole centre from its layer's centre"),
    "max_layer_offset": Param("length", 0.002, "a lower layer's centre from the container's"),
    "layer_code": Param("number", 0, "0: order from the seed; else digits, see the module doc"),
    "jammed_layer": Param("number", 0, "1-based layer whose slots are too narrow for the key"),
    "layers": Param("number", 0, "derived: the layers built (from layer_code or the counts); given, it must agree"),
}
DEFAULTS = defaults(PARAMS)  # SI values
TYPES = {1: "C", 2: "DS", 3: "SS+", 4: "SS-"}


def feasible(order: list[str]) -> bool:
    """Every SS slot of a run of slotted layers (between C layers) faces one way."""
    run: set[str] = set()
    for kind in order:
        if kind == "C":
            run = set()
        elif kind.startswith("SS"):
            run.add(kind)
            if len(run) > 1:
                return False
    return True


def draw_order(p: dict[str, float], rng: np.random.Generator, tries: int = 1000) -> list[str]:
    """Layer types, top first. From ``layer_code`` if set, else drawn from ``rng``."""
    code = int(p["layer_code"])
    if code:
        order = [TYPES.get(int(ch), "?") for ch in str(code)]
        if "?" in order:
            raise ValueError(f"layer_code {code}: digits are 1 (C), 2 (DS), 3 (SS +x), 4 (SS -x)")
        if order[0] != "C" or order[-1] != "C":
            raise ValueError(f"layer_code {code}: the top and bottom layers must be C (1)")
        if not feasible(order):
            raise ValueError(f"layer_code {code}: SS slots facing both ways between two C layers "
                             "cannot be passed")
        return order
    n_c, n_ss, n_ds = int(p["circle_layers"]), int(p["small_slot_layers"]), int(p["double_slot_layers"])
    if n_c < 2:
        raise ValueError("circle_layers must be at least 2 (the top and bottom layers are C)")
    middle = ["C"] * (n_c - 2) + ["SS"] * n_ss + ["DS"] * n_ds
    for _ in range(tries):
        mid = [middle[i] for i in rng.permutation(len(middle))]
        mid = [k + ("+" if rng.random() < 0.5 else "-") if k == "SS" else k for k in mid]
        order = ["C"] + mid + ["C"]
        if feasible(order):
            return order
    raise ValueError(f"no feasible keyed-maze order in {tries} draws")


def slot_half_angle(p: dict[str, float]) -> float:
    """Half-width (rad) of an SS slot at the 58 mm circle: a centred key, whose corner
    crosses the circle at asin(half width / r), turns ``slot_tolerance`` in it."""
    return math.asin(0.5 * p["key_width"] / (0.5 * p["small_hole"])) + 0.5 * p["slot_tolerance"]


def layer_boxes(kind: str, p: dict[str, float], hole_xy, jammed: bool = False):
    """The layer's hole boxes and its opening's outline (for the display mesh)."""
    w, dpt, t = p["layer_width"], p["layer_depth"], p["layer_thickness"]
    if kind == "C":
        return (holed_plate(w, dpt, t, hole_xy, p["large_hole"], int(p["segments"])),
                display.circle(hole_xy, p["large_hole"]))
    r, big = 0.5 * p["small_hole"], p["slot_reach"]
    if kind == "DS":
        a, centres = 0.5 * p["double_slot_width"], (0.0, math.pi)
    else:
        a, centres = slot_half_angle(p), ((0.0,) if kind == "SS+" else (math.pi,))
    if jammed:  # narrower than the key's corner at the circle: it can never enter
        a = math.asin(0.5 * p["key_width"] / r) - math.radians(3.0)
    profile, start = [], centres[0] - a
    for i, c in enumerate(centres):
        nxt = (centres[i + 1] if i + 1 < len(centres) else centres[0] + 2 * math.pi) - a
        profile += [(c - a, c + a, big), (c + a, nxt, r)]
    assert abs(profile[0][0] - start) < 1e-12
    outline = sg.Polygon([(hole_xy[0] + rad * math.cos(u), hole_xy[1] + rad * math.sin(u))
                          for a0, a1, rad in profile for u in np.linspace(a0, a1, 24)])
    return profiled_plate(w, dpt, t, hole_xy, profile), outline


def add_key(spec: mujoco.MjSpec, p: dict[str, float]) -> None:
    """The key: a box on the peg body, flush with its bottom, jutting along +x, with its
    two long bottom edges rounded (``key_edge_radius``): a capsule along each, the box
    above them. It reaches 1 mm into the peg so the two make one solid.

    A flat-bottomed box sliding over a layer's top meets the vertical edges of the
    layer's wedge boxes that lie buried in their neighbours (the plate is a union of
    overlapping boxes): while the key has crossed such an edge by less than its own
    0.02-0.03 mm contact penetration, MuJoCo's box-box test reports a sideways contact
    there, and the key stops against a wall that is not in the part. The rounded edges
    meet the layer's top only by the capsules, whose axes stay above it: the normal there
    points up from the top face or at most ~18° off it at an edge
    (tests/test_scene_keyed_maze.py)."""
    peg = spec.body("peg")
    r, reach, rho = 0.5 * p["peg_diameter"], p["key_reach"], p["key_edge_radius"]
    half_w, thick, bottom = 0.5 * p["key_width"], p["key_thickness"], -p["peg_length"]
    radial_half = 0.5 * (reach + 0.001)
    x = r + reach - radial_half
    cls, rgba = spec.geoms[-1].classname, [0.85, 0.55, 0.3, 1]
    peg.add_geom(cls, name="key", type=mujoco.mjtGeom.mjGEOM_BOX,
                 size=[radial_half, half_w, 0.5 * (thick - rho)],
                 pos=[x, 0, bottom + rho + 0.5 * (thick - rho)], rgba=rgba, contype=1 | PART_BIT)
    along_x = [math.cos(math.pi / 4), 0, math.sin(math.pi / 4), 0]   # the capsule's axis z -> x
    for side, name in ((1, "key_edge_left"), (-1, "key_edge_right")):
        peg.add_geom(cls, name=name, type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                     size=[rho, radial_half - rho, 0], pos=[x, side * (half_w - rho), bottom + rho],
                     quat=along_x, rgba=rgba, contype=1 | PART_BIT)


class KeyedMaze(Fixture):
    name = "keyed_maze"
    params = PARAMS
    elliptic_cones = True  # creep: see scenes/multi_tier.py
    # The peg's flat end sliding over the top layer's rim (004 §5.5.1's known hole) meets
    # the seam of two overlapping wedges of the plate; at MuJoCo's default tolerance the
    # cylinder-box test there can stop on a wedge's buried side face and report an 8.9 mm
    # sideways penetration for one step, which throws the loose layer and the wrist
    # (tests/test_scene_keyed_maze.py). 1e-7 finds the true 0.2 mm contact.
    ccd_tolerance = 1e-7

    def prepare(self, rng):
        p = self.p
        self.order = order = draw_order(p, rng)
        self.jammed = jammed = int(p["jammed_layer"])
        if jammed and not (1 <= jammed <= len(order) and order[jammed - 1] != "C"):
            raise ValueError(f"jammed_layer {jammed}: not a slotted layer of {order}")
        derive(p, "layers", len(order), f"this maze ({' '.join(order)})")
        diameters = [p["large_hole"] if k == "C" else p["small_hole"] for k in order]
        self.layout = multi_tier.draw_layout(p, rng, diameters=diameters)

    def add_part(self, spec):
        mass = add_peg(spec, self.p["peg_diameter"], self.p["peg_length"])
        add_key(spec, self.p)
        return mass

    def add_fixture(self, spec):
        multi_tier.add_container(spec, self.origin, self.p)
        for k, (kind, lay) in enumerate(zip(self.order, self.layout), start=1):
            boxes, outline = layer_boxes(kind, self.p, lay["hole_in_layer"], k == self.jammed)
            multi_tier.add_layer(spec, k, self.origin, lay, self.p, boxes, [outline])

    def truth(self, m):
        p, t = self.p, self.p["layer_thickness"]
        return {"order": self.order, "layers": multi_tier.layer_truth(self.origin, self.layout, t, self.order),
                "jammed_layer": self.jammed, "peg_diameter": p["peg_diameter"],
                "peg_length": p["peg_length"], "peg_mass": self.part_mass, "layer_thickness": t,
                "container_floor_z": float(self.origin[2] - len(self.order) * t)}

    def check(self, m, d, truth):
        multi_tier.check_layers(m, d, truth)
        check_slots(m, d, truth, self.p)

    def assembled(self, m, d, truth):
        """The key is flush with the peg's end: the tip in the bottom layer is the key
        through every layer above it."""
        return multi_tier.through_every_layer(m, d, truth)

    def loose_bodies(self):
        return [f"layer{k}" for k in range(1, len(self.order) + 1)]


def key_fits(m, d, geoms, centre, top_z: float, heading: float, p: dict[str, float],
             shrink: float = 2e-5) -> bool:
    """Would a centred peg's key, turned to ``heading``, pass these hole geoms?"""
    r, reach, t = 0.5 * p["peg_diameter"], p["key_reach"], p["layer_thickness"]
    half = (0.5 * reach - shrink, 0.5 * p["key_width"] - shrink, 0.4 * t)
    mid = r + 0.5 * reach
    c = (centre[0] + mid * math.cos(heading), centre[1] + mid * math.sin(heading), top_z - 0.5 * t)
    return not preflight.probe_box(m, d, geoms, c, half, heading)


def check_slots(m, d, truth: dict, p: dict[str, float]) -> None:
    """Each slotted layer lets the key through where its slots are, with the asked
    tolerance (SS) or width (DS), and nowhere else; a jammed layer nowhere."""
    tol = 0.5 * p["slot_tolerance"]
    ds_free = 0.5 * p["double_slot_width"] - (slot_half_angle(p) - tol)  # key turn either way
    for k, layer in enumerate(truth["layers"], start=1):
        bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"layer{k}")
        holes = [g for g in preflight.collidable_geoms(m, [bid]) if m.geom_conaffinity[g] == PART_BIT]
        fits = lambda h: key_fits(m, d, holes, layer["hole_centre"], layer["top_z"], h, p)
        kind = layer["type"]
        if kind == "C":
            bad = [h for h in np.linspace(0, 2 * math.pi, 24, endpoint=False) if not fits(h)]
            if bad:
                raise preflight.PreflightError(f"layer {k} (C): the key does not turn freely")
            continue
        slots = (0.0, math.pi) if kind == "DS" else ((0.0,) if kind == "SS+" else (math.pi,))
        free = ds_free if kind == "DS" else tol
        for c in slots:
            if truth["jammed_layer"] == k:
                if fits(c):
                    raise preflight.PreflightError(f"layer {k} is to be jammed but the key passes")
                continue
            margin = math.radians(0.3)
            if not (fits(c) and fits(c + free - margin) and fits(c - free + margin)):
                raise preflight.PreflightError(f"layer {k} ({kind}): slot narrower than asked")
            if fits(c + free + margin) or fits(c - free - margin):
                raise preflight.PreflightError(f"layer {k} ({kind}): slot wider than asked")
        if kind.startswith("SS") and fits(slots[0] + math.pi):
            raise preflight.PreflightError(f"layer {k} ({kind}): the key passes opposite the slot")
