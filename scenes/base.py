"""What every fixture builder shares: the Scene record, loading a robot, floor, contacts.

A scene is one robot (an MJCF in this folder), the part it holds (added under the robot's
``tool_mount`` body), a fixture welded to the world, and a floor. Builders use MjSpec so
geometry is generated from parameters, never hand-edited XML.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

HERE = Path(__file__).resolve().parent

# Names every robot MJCF in this folder provides (the backend and builders rely on them).
TOOL_MOUNT_BODY = "tool_mount"  # tool side of the wrist F/T sensor; tools go below it
MOUNT_SITE = "mount"            # where a tool's top face attaches
FT_SITE = "ft_site"             # sensor measuring plane (force + torque sensors)
TOOL_SITE = "tool"              # tool point, added by the fixture builder (e.g. peg tip)
FIXTURE_BODY = "fixture"        # the fixture's static body, welded to the world

# Collision bits. Every contact-class geom has contype = conaffinity = 1 (floor, robot).
# The held part also carries PART_BIT in its contype; fixture geometry that only the part
# can touch (hole walls, plate tops) is contype 0, conaffinity PART_BIT, so MuJoCo never
# even tests it against the floor plane (an infinite plane overlaps every box's AABB:
# 24 box-plane tests per step for one plate, 168 for a six-layer stack).
PART_BIT = 8


MAX_SIZE = 1.0      # m: a part or fixture larger than either robot's reach (AdeptOne 0.8 m, Gen3 Lite 0.76 m)
MIN_SIZE = 0.001    # m: one smaller than this is a unit mistake (mm read as m, or m as mm)


class PartError(ValueError):
    """Bad part or fixture input; ``key`` is where the task file wrote it (``part.mesh``,
    ``fixture.mjcf``), so the caller can point at its line."""

    def __init__(self, key: str, message: str):
        super().__init__(message)
        self.key = key


@dataclass
class Scene:
    """A compiled scene and what built it.

    ``truth`` holds the true, randomised fixture placement (hole centre, ...): for tests
    and scenario checks only, never for a controller.
    ``robot_xml`` is the MJCF text of the robot with its tool and without the fixture:
    the model a controller may know (pinocchio reads it).
    """

    mj_model: mujoco.MjModel
    robot: str
    robot_xml: str
    fixture: str
    params: dict[str, float]
    seed: int
    task_frame_origin: np.ndarray
    truth: dict = field(default_factory=dict)
    tool_site: str = TOOL_SITE
    ft_site: str = FT_SITE
    tool_mount_body: str = TOOL_MOUNT_BODY
    fixture_body: str = FIXTURE_BODY
    # the same scene (fixture, params, seed: the same hidden placement) around another
    # robot: rebuild(robot_name) -> Scene
    rebuild: Callable[[str], "Scene"] | None = field(default=None, repr=False)
    # the fixture's own test of the assembly in a MuJoCo state of this scene's model:
    # assembled(m, d) -> (bool, why), or None where the fixture declares none. Ground
    # truth: the test harness's audit reads it after a run, never the program.
    assembled: Callable | None = field(default=None, repr=False)

    def for_robot(self, robot: str) -> "Scene":
        if robot == self.robot:
            return self
        if self.rebuild is None:
            raise ValueError(f"scene {self.fixture!r} cannot be rebuilt for {robot}")
        return self.rebuild(robot)


def robot_path(robot: str) -> Path:
    path = HERE / f"{robot}.xml"
    if not path.exists():
        raise KeyError(f"no robot model {path.name} in {HERE}")
    return path


def load_robot_spec(robot: str) -> mujoco.MjSpec:
    return mujoco.MjSpec.from_file(str(robot_path(robot)))


def contact_class(spec: mujoco.MjSpec) -> mujoco.MjsDefault:
    """The one contact class of the robot file: parts, fixtures and floor all use it so
    no pair mixes to softer values (engineering notes)."""
    default = spec.find_default("contact")
    if default is None:
        raise ValueError("robot MJCF must define default class 'contact'")
    return default


def derive(p: dict[str, float], name: str, value: float, what: str) -> None:
    """Set the derived parameter ``name`` (part of the design, e.g. a tooth pitch, that a
    program may bind with ``{scene: name}``). 0 takes ``value``; a given value (a scene
    rebuilt from its own params) must agree with it."""
    given = p.get(name, 0.0)
    if given and not math.isclose(given, value, rel_tol=1e-9):
        raise ValueError(f"{name} {given:g}: {what} gives {value:g}")
    p[name] = float(value)


def add_floor(spec: mujoco.MjSpec) -> None:
    spec.worldbody.add_geom(contact_class(spec), name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                            size=[2, 2, 0.05], rgba=[0.5, 0.55, 0.6, 1])
    spec.worldbody.add_light(pos=[0.4, 0.2, 2.5], dir=[0, 0, -1])


def _g6(x) -> float:
    return float(f"{float(x):.6g}")


def set_inertial(body: mujoco.MjsBody, mass: float, com, diag_inertia) -> None:
    """Explicit inertial: pinocchio's MJCF importer does not use geom masses.

    Values are rounded to 6 significant digits, what MjSpec.to_xml writes: the plant
    and the pinocchio model read from that text then hold identical numbers."""
    body.explicitinertial = True
    body.mass = _g6(mass)
    body.ipos = [_g6(v) for v in com]
    body.inertia = [_g6(v) for v in diag_inertia]


def tool_mount(spec: mujoco.MjSpec) -> tuple[mujoco.MjsBody, np.ndarray]:
    """The body tools attach to and the attachment point in that body's frame."""
    return spec.body(TOOL_MOUNT_BODY), np.array(spec.site(MOUNT_SITE).pos, float)


ALUMINIUM_DENSITY = 2700.0  # kg/m^3


def add_peg(spec: mujoco.MjSpec, diameter: float, length: float) -> float:
    """A solid aluminium cylinder under the robot's mount; site ``tool`` at the tip centre.
    Returns its mass."""
    mount_body, mount_pos = tool_mount(spec)
    r = 0.5 * diameter
    mass = ALUMINIUM_DENSITY * math.pi * r * r * length
    peg = mount_body.add_body(name="peg", pos=mount_pos.tolist())
    ixx = mass * (3 * r * r + length * length) / 12.0
    set_inertial(peg, mass, [0, 0, -0.5 * length], [ixx, ixx, 0.5 * mass * r * r])
    peg.add_geom(contact_class(spec), name="peg", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                 size=[r, 0.5 * length, 0], pos=[0, 0, -0.5 * length], rgba=[0.75, 0.75, 0.8, 1],
                 contype=1 | PART_BIT)
    peg.add_site(name=TOOL_SITE, pos=[0, 0, -length], size=[0.004, 0, 0])
    return peg.mass


def add_wrist_compliance(part: mujoco.MjsBody, stiffness: float, damping: float,
                         carried_mass: float, gravity: float = 9.81, travel: float = 0.003) -> None:
    """Passive x, y, z compliance between the F/T sensor and the held part: the RCC of
    004's end-effector stack (JR3 sensor above an RCC above the gripper).

    It belongs to the plant only: added after ``robot_xml`` is taken, so the controller's
    model is rigid, as 004's was. It also keeps the sensed force honest: a rigid 18 kg
    (reflected) axis sliding a flat part over a stiff MuJoCo contact makes the part hop
    some 20 µm at 50-100 Hz and the sensor read impacts of 100-200 N; through the
    compliance the sensor reads the mean contact force with about 2 N of ripple.

    The z spring's rest length carries the part's weight, so q = 0 is the part hanging
    at equilibrium (a robot reset to q0 reads a settled sensor from the first tick).
    """
    sag = carried_mass * gravity / stiffness
    for axis, name, ref in (([1, 0, 0], "x", 0.0), ([0, 1, 0], "y", 0.0), ([0, 0, 1], "z", sag)):
        part.add_joint(name=f"compliance_{name}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis,
                       stiffness=stiffness, damping=damping, springref=ref,
                       range=[-travel, travel], limited=mujoco.mjtLimited.mjLIMITED_TRUE)
