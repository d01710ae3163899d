"""Every scene's declared parameters, as task files write them, without MuJoCo.

The loader, ``chamfer validate``, the schema and the docs read these tables (through
``catalog()``) and need no physics for it: this module imports neither MuJoCo nor a
scene builder, so checking a task file does not load them. Each builder (scenes/NAME.py)
takes its table from here as its ``PARAMS``; ``Fixture`` adds ``WRIST`` to it, as
``catalog()`` does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Param:
    """One scene parameter as a task file writes it: quantity (a unit kind of
    ``automata.units``: "length", "angle", "mass", "stiffness", "number", ...), SI
    default and a one-line description."""

    quantity: str
    default: float
    doc: str = ""


# The RCC between the F/T sensor and the held part (base.add_wrist_compliance), which
# every scene carries.
WRIST: dict[str, Param] = {
    "wrist_stiffness": Param("stiffness", 5.0e4, "passive compliance (RCC) above the part, per axis"),
    "wrist_damping": Param("damping", 200.0, "damping of the passive compliance, per axis"),
}


def with_wrist(params: dict[str, Param]) -> dict[str, Param]:
    """A scene's table with ``WRIST``'s parameters it does not declare itself."""
    return {**params, **{k: v for k, v in WRIST.items() if k not in params}}


def defaults(params: dict[str, Param]) -> dict[str, float]:
    return {k: v.default for k, v in params.items()}


def merge_params(declared: dict[str, Param], given: dict[str, float] | None) -> dict[str, float]:
    """Declared defaults overridden by ``given``; an unknown name is an error (a typo must
    not silently fall back to a default)."""
    given = dict(given or {})
    unknown = set(given) - set(declared)
    if unknown:
        raise KeyError(f"unknown scene parameters {sorted(unknown)}; known: {sorted(declared)}")
    out = defaults(declared)
    out.update({k: float(v) for k, v in given.items()})
    return out


# scenes/peg_in_hole.py
PEG_IN_HOLE: dict[str, Param] = {
    "peg_diameter": Param("length", 0.051, "the peg's diameter"),
    "hole_diameter": Param("length", 0.058, "the hole's diameter (its narrowest opening)"),
    "plate_thickness": Param("length", 0.011, "the plate's thickness"),
    "position_uncertainty": Param("length", 0.015, "half-width of the hole centre's uniform draw in x and y"),
    "peg_length": Param("length", 0.060, "the peg's length"),
    "plate_size": Param("length", 0.26, "side of the square plate, centred on the hole"),
    "segments": Param("number", 24, "boxes around the hole (polygon corners +0.25 mm)"),
}


# scenes/multi_tier.py
MULTI_TIER: dict[str, Param] = {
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


# scenes/keyed_maze.py: the stack's, less the drawn holes, and the key's and slots'
KEYED_MAZE: dict[str, Param] = {
    **{k: v for k, v in MULTI_TIER.items() if k not in ("layers", "large_hole_fraction")},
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


# scenes/sun_gear.py
SUN_GEAR: dict[str, Param] = {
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


# scenes/forward_clutch.py
FORWARD_CLUTCH: dict[str, Param] = {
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

# a scene from the user's part and fixture files (scenes/parts.py)
FILES: dict[str, Param] = {
    "max_narrowing": Param("number", 0.2, "largest fraction by which the collision geometry may "
                                          "narrow the drawn clearance (fidelity pre-flight)"),
    # What the passive compliance carries below its springs besides the part: the
    # gripper and its fingers, a ball at the part's top. It matters to the contact: a
    # 24 g peg alone sinks 0.5 mm into a 1 mm rim at under 3 N (MuJoCo's soft
    # constraint scales with the mass it acts on) and never reads as contact.
    "gripper_mass": Param("mass", 0.2, "mass the wrist compliance carries besides the part (gripper, fingers)"),
}


def catalog() -> dict[str, dict[str, Param]]:
    """Each scene's declared parameters by its name (``Fixture.name``; "files": a scene
    from the user's files), ``WRIST`` included: what the task-file loader checks
    ``scene:`` against."""
    return {name: with_wrist(params) for name, params in (
        ("peg_in_hole", PEG_IN_HOLE), ("multi_tier", MULTI_TIER), ("sun_gear", SUN_GEAR),
        ("keyed_maze", KEYED_MAZE), ("forward_clutch", FORWARD_CLUTCH), ("files", FILES))}
