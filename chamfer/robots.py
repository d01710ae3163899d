"""The robots a task file may name: one canonical name each, the task axes its adapter
controls, the robot model its scenes are built with, and the adapter's factory, without
importing the adapter (it needs MuJoCo and pinocchio; the loader does not).

``hardware.ROBOTS`` maps each name to its factory from this table; both adapters take
their task axes from here (the one place they are written), and
tests/test_declarations.py checks that each built robot has them. ``resolve`` is the one way from what a user wrote to a robot: the
loader and the CLI both use it, so a name is accepted or refused the same way by both.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass

# rows of the 6-D spatial Jacobian (LOCAL_WORLD_ALIGNED) by task axis
JACOBIAN_ROWS = {"x": 0, "y": 1, "z": 2, "rx": 3, "ry": 4, "rz": 5}


@dataclass(frozen=True)
class RobotSpec:
    name: str
    axes: tuple[str, ...]   # the task axes the adapter controls
    scene_robot: str        # the MJCF in scenes/ its scenes are built around
    factory: str            # "module:function" under chamfer.hardware: (scene, start, ...) -> Robot
    aliases: tuple[str, ...] = ()
    doc: str = ""
    # N·m, the effort limit of the joint that turns the tool (the wrist): no torque
    # setpoint above it can be met, so the loader refuses one (as a force above the
    # supervisor's limit); chamfer/feasibility.py refines it at the start pose
    max_torque: float = float("inf")

    @property
    def axis_rows(self) -> tuple[int, ...]:
        return tuple(JACOBIAN_ROWS[a] for a in self.axes)


ROBOTS: dict[str, RobotSpec] = {r.name: r for r in (
    RobotSpec("adeptone", ("x", "y", "z", "rz"), "adeptone", "adeptone:make_adeptone",
              doc="AdeptOne SCARA with a wrist force/torque sensor (004 ch. 3)", max_torque=4.394),
    # Six joints, four task axes: the law holds the two rotations the tasks leave free.
    RobotSpec("kinova", ("x", "y", "z", "rz"), "kinova_gen3_lite", "kinova:make_kinova",
              aliases=("kinova_gen3_lite",),
              doc="Kinova Gen3 Lite in low-level current mode, force from its currents (002)",
              max_torque=7.0),
)}

ALIASES = {a: r.name for r in ROBOTS.values() for a in r.aliases}


class UnknownRobot(KeyError):
    def __str__(self) -> str:
        return self.args[0]


def resolve(name: str) -> RobotSpec:
    """The robot ``name`` or an alias of it names; ``UnknownRobot`` (a KeyError whose
    message lists the robots and suggests the nearest) otherwise."""
    spec = ROBOTS.get(ALIASES.get(name, name))
    if spec is None:
        names = [*ROBOTS, *ALIASES]
        close = difflib.get_close_matches(str(name).lower(), names, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise UnknownRobot(f"unknown robot {name!r} (known: {', '.join(ROBOTS)}"
                           f"{', aliases: ' + ', '.join(ALIASES) if ALIASES else ''}){hint}")
    return spec
