"""The fixture skeleton: what every scene builder does, once.

A scene is built in one order, always: merge the declared parameters with the task's,
draw the random placement from the seed, load the robot, add the part it holds, take the
controller's (rigid) model, add the passive wrist compliance, the floor and the fixture,
compile, and run the pre-flight (the builder's own geometric checks, then: nothing the
robot holds starts inside the fixture). A builder subclasses ``Fixture`` and states only
its geometry and its declared parameters; the loader, the schema and the docs read the
same ``params`` table.

Hooks, in the order ``build`` calls them:
  prepare(rng)            derive and check parameters, draw the placement (self.p, self.origin)
  add_part(spec)          the held part under the robot's mount; returns its mass
                          (kept as self.part_mass)
  add_part_display(spec)  display-only geometry of the part (after the controller's model)
  add_fixture(spec)       everything welded to (or lying on) the world
  truth(m)                the scene's ground truth (for tests and reports; never a controller)
  check(m, d, truth)      the builder's pre-flight: generated clearances are as declared
  loose_bodies()          bodies besides ``fixture`` the part must not start inside
  assembled(m, d, truth)  what "assembled" means for this fixture, in its truth: (ok, why)
                          from a MuJoCo state (the test harness's audit; optional)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import mujoco
import numpy as np

from . import preflight
from .base import FIXTURE_BODY, TOOL_MOUNT_BODY, TOOL_SITE, Scene, add_floor, add_wrist_compliance, load_robot_spec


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


class Fixture:
    """Base of all scene builders. Subclasses set ``name``, ``params`` (``WRIST`` is
    added) and ``part_body`` (the held part's body name), and implement the hooks."""

    name: ClassVar[str]
    params: ClassVar[dict[str, Param]] = {}
    part_body: ClassVar[str] = "peg"
    # Elliptic friction cones with impratio 100: loaded contacts that must not creep
    # below their friction limit (MuJoCo's documented remedy; scenes/multi_tier.py).
    elliptic_cones: ClassVar[bool] = False
    # MuJoCo's convex-collision tolerance (opt.ccd_tolerance, m), or None for its default
    # (1e-6): a fixture whose contacts the default lets go wrong sets a tighter one
    ccd_tolerance: ClassVar[float | None] = None

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        cls.params = {**cls.params, **{k: v for k, v in WRIST.items() if k not in cls.params}}

    def __init__(self, params: dict[str, float] | None, seed: int, task_frame_origin,
                 robot: str = "adeptone"):
        self.p = merge_params(self.params, params)
        self.seed = seed
        self.robot = robot
        self.origin = np.asarray(task_frame_origin, float).reshape(3)

    # ------------------------------------------------------------------ hooks
    def prepare(self, rng: np.random.Generator) -> None:
        """Derive and check parameters; draw the random placement from ``rng``."""

    def add_part(self, spec: mujoco.MjSpec) -> float:
        raise NotImplementedError

    def add_part_display(self, spec: mujoco.MjSpec, part: mujoco.MjsBody) -> None:
        """Visual-only geometry of the part: added after the controller's model is taken."""

    def add_fixture(self, spec: mujoco.MjSpec) -> None:
        raise NotImplementedError

    def truth(self, m: mujoco.MjModel) -> dict:
        return {}

    def check(self, m: mujoco.MjModel, d: mujoco.MjData, truth: dict) -> None:
        """Raise preflight.PreflightError if the compiled geometry is not what was asked."""

    def loose_bodies(self) -> list[str]:
        return []

    def assembled(self, m: mujoco.MjModel, d: mujoco.MjData, truth: dict):
        """(assembled, why) in the state ``d``, judged by the ground truth; None where the
        fixture declares no such test. Builders override it."""
        return None

    # ------------------------------------------------------------------ the skeleton
    def build(self) -> Scene:
        self.prepare(np.random.default_rng(self.seed))
        spec = load_robot_spec(self.robot)
        if self.elliptic_cones:
            spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
            spec.option.impratio = 100.0
        if self.ccd_tolerance is not None:
            spec.option.ccd_tolerance = self.ccd_tolerance
        mass = self.part_mass = self.add_part(spec)
        robot_xml = spec.to_xml()  # robot + part only, rigid: the controller's model
        part = spec.body(self.part_body)
        add_wrist_compliance(part, self.p["wrist_stiffness"], self.p["wrist_damping"], mass)
        self.add_part_display(spec, part)
        add_floor(spec)
        self.add_fixture(spec)
        m = spec.compile()
        truth = self.truth(m)
        d = mujoco.MjData(m)
        mujoco.mj_kinematics(m, d)
        self.check(m, d, truth)
        for body in (FIXTURE_BODY, *self.loose_bodies()):
            preflight.check_no_interpenetration(m, d, TOOL_MOUNT_BODY, body)
        return Scene(mj_model=m, robot=self.robot, robot_xml=robot_xml, fixture=self.name,
                     params=self.p, seed=self.seed, task_frame_origin=self.origin, truth=truth,
                     rebuild=self.rebuilder(), assembled=self._audit(truth))

    def _audit(self, truth: dict):
        if type(self).assembled is Fixture.assembled:
            return None
        return lambda m, d: self.assembled(m, d, truth)

    def rebuilder(self):
        """This scene around another robot (same parameters and seed)."""
        return lambda robot: type(self)(self.p, self.seed, self.origin, robot=robot).build()


# -- for the builders' ``assembled``: where things are in a MuJoCo state -------------------

def tool_point(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """The held part's tool point (its tip), where it really is."""
    return d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, TOOL_SITE)].copy()


def carried_point(m: mujoco.MjModel, d: mujoco.MjData, body: str, point0) -> np.ndarray:
    """Where a point fixed to ``body`` (world ``point0`` at the model's start: a loose
    layer's hole centre) is in the state ``d``."""
    b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)
    start = mujoco.MjData(m)
    mujoco.mj_kinematics(m, start)
    local = start.xmat[b].reshape(3, 3).T @ (np.asarray(point0, float) - start.xpos[b])
    return d.xpos[b] + d.xmat[b].reshape(3, 3) @ local
