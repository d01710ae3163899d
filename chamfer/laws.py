"""The control laws as a task file names them: their names, aliases and declared
parameters, without the laws themselves (they need a robot model; this does not).

The loader checks ``controller:`` against these declarations (a misspelt parameter is
an error with a suggestion, a value must have the declared quantity), the CLI resolves
``--controller`` through the same ``canonical``, and ``controllers.REGISTRY`` maps each
name to its class; tests/test_controllers_laws.py checks that every declaration matches
its law's keyword arguments, so the table and the code cannot drift apart. A new law:
its file in ``controllers/``, its entry here, its line in ``controllers.REGISTRY``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .params import Param


@dataclass(frozen=True)
class Law:
    name: str
    cite: str                          # where the law is written down (docs/references.md)
    params: dict[str, Param] = field(default_factory=dict)
    doc: str = ""


FRICTION_MODES = ("none", "torque", "velocity", "blend")

# Every law's parameters (controllers/base.py); the default friction mode is the law's.
COMMON = {
    "friction_mode": Param("choice", None, "Coulomb compensation: none, in the torque direction, the "
                           "velocity direction, or blended (002 §3.3); default: the law's", FRICTION_MODES),
    "friction_threshold": Param("number", 0.02, "the blend's threshold joint velocity (rad/s or m/s; 002 Fig. 3.4)"),
    "torque_rate": Param("number", None, "slew limit on the joint torques (N·m/s per joint); none by default"),
}

_NULLSPACE = {
    "nullspace_stiffness": Param("rot_stiffness", 5.0, "posture spring of a redundant arm's null space"),
    "nullspace_damping": Param("rot_damping", 1.0, "posture damper of a redundant arm's null space"),
}

LAWS: dict[str, Law] = {law.name: law for law in (
    Law("nac", "004 eq. 4.1-4.5", {
        "springs": Param("choice", "model", "springs from the attractor to the model (eq. 4.5) or the robot (eq. 4.1)",
                         ("model", "robot")),
        "servo_bandwidth": Param("frequency", 8.0, "joint servo to the model: each joint a critically "
                                 "damped loop at this bandwidth (eq. 4.4)"),
        "servo_damping": Param("number", 1.0, "the joint servo's damping ratio"),
        "friction_velocity": Param("number", 0.01, "the Coulomb feed-forward's smoothing velocity (rad/s, m/s)"),
        "max_model_lead": Param("number", 0.05, "how far the model may lead the robot (rad, m): anti wind-up"),
        "exact_model_lead": Param("number", 5e-3, "model lead (rad, m) beyond which its kinematics are "
                                  "evaluated exactly, not to first order"),
    }, "natural admittance control"),
    Law("implicit", "004 §4.3", {}, "implicit force control: springs to the robot, no model"),
    Law("stiffness", "001 eq. 15.5-15.6", {}, "active stiffness control in joint space"),
    Law("impedance", "001 eq. 15.9", {}, "Cartesian impedance through the Jacobian transpose"),
    Law("impedance_ff", "001 eq. 15.13/15.16", {
        "nullspace_damping": _NULLSPACE["nullspace_damping"],
    }, "impedance with force feedback and inertia shaping"),
    Law("opspace", "002 eq. 3.11-3.14", dict(_NULLSPACE), "operational-space impedance"),
    Law("current_impedance", "002 eq. 3.11-3.16", {
        "hold_stiffness": Param("rot_stiffness", 100.0, "spring holding the rotations the task leaves free"),
        "hold_damping": Param("rot_damping", 1.0, "damper on the held rotations"),
        "nullspace_stiffness": Param("rot_stiffness", 0.2, "posture spring of the null space"),
        "nullspace_damping": Param("rot_damping", 0.1, "posture damper of the null space"),
        "hold_rotations": Param("bool", True, "hold the rotations the task's axes leave free"),
        "stability": Param("number", 0.3, "fraction of the stable stiffness the law may use"),
        "friction_scale": Param("number", 1.0, "share of the calibrated Coulomb friction compensated"),
        "friction_threshold": Param("number", 0.007, "joint velocity (rad/s) from which a joint counts as moving"),
        "torque_band": Param("number", 0.001, "the torque direction's smoothing, as a fraction of the friction"),
        "friction_load": Param("bool", True, "compensate in the direction of the sensed joint load"),
        "load_speed": Param("number", 0.02, "joint speed (rad/s) below which the load sets the direction"),
        "load_deadband": Param("number", 0.05, "joint load (N·m) below which it sets no direction"),
    }, "current-based impedance of a 6-DOF arm without a wrist sensor (rotations held)"),
    Law("hybrid", "001 eq. 15.21, 15.26", {
        "projection": Param("choice", "pinv", "force/position selection through (SJ)+ (15.26) or J^-1 S",
                            ("pinv", "jinv")),
        "position_bandwidth": Param("frequency", 4.0, "the position loop's bandwidth"),
        "position_damping": Param("number", 1.0, "the position loop's damping ratio"),
        "force_gain": Param("number", 0.5, "proportional gain on the force error"),
        "force_integral": Param("number", 5.0, "integral gain on the force error (1/s)"),
        "integral_limit": Param("force", 50.0, "bound of the force error's integral"),
        "singular_damping": Param("number", 1e-6, "damping of the pseudo-inverse near a singularity"),
    }, "hybrid position/force control"),
    Law("external", "001 eq. 15.28", {
        "env_stiffness": Param("stiffness", None, "the environment's stiffness, if known"),
        "force_gain": Param("number", 0.5, "proportional gain on the force error"),
        "force_integral": Param("number", 5.0, "integral gain on the force error (1/s)"),
        "max_offset": Param("length", 0.05, "bound of the attractor offset the force loop makes"),
    }, "external hybrid control: a force loop around impedance"),
    Law("position", "computed torque baseline", {
        "bandwidth": Param("frequency", 5.0, "the joint loop's bandwidth"),
        "damping_ratio": Param("number", 1.0, "the joint loop's damping ratio"),
    }, "computed-torque position control (no compliance: a baseline)"),
)}

# Other names the literature uses for a law (004 writes "IFC" for implicit force control).
ALIASES = {"ifc": "implicit"}


def canonical(name: str) -> str:
    """The registry name of a law given its name or an alias; KeyError if unknown."""
    name = ALIASES.get(name, name)
    if name not in LAWS:
        raise KeyError(name)
    return name


def params_of(name: str) -> dict[str, Param]:
    """Every parameter a task may give the law ``name`` (its own and the common ones)."""
    return COMMON | LAWS[canonical(name)].params


def known() -> str:
    """The laws and aliases, for a message."""
    return ", ".join([*LAWS, *(f"{a} (= {n})" for a, n in ALIASES.items())])
