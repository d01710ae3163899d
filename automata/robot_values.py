"""What a task program may read from the robot it runs on: ``{robot: name}`` variables.

A value is measured on the robot at the task's start pose, when the run builds it
(chamfer/feasibility.py measures them; docs/robots.md says how). The table is here so
the loader can check names and quantities without building a robot. A name ``.up`` /
``.down`` is one direction along the task axis; without it, the lesser of the two.
"""

from __future__ import annotations

AXES = ("x", "y", "z")


def _table() -> dict[str, tuple[str, str]]:
    t = {
        "rz_range": ("angle", "the tool's turn about the task z from the start pose before its "
                              "wrist reaches the supervisor's joint margin, the lesser way"),
        "rz_range.up": ("angle", "the same, turning towards +rz"),
        "rz_range.down": ("angle", "the same, turning towards -rz"),
        "reach": ("length", "the least travel of the tool from the start pose along +-x, +-y, "
                            "+-z (task frame, orientation held) before a joint's margin or "
                            "the arm's full stretch (at most the workspace's 0.25 m)"),
    }
    for a in AXES:
        t[f"max_force.{a}"] = ("force", f"the force the arm can exert along {a} at the start "
                                        "pose (effort limits less gravity and friction "
                                        "compensation, through the Jacobian), the lesser way")
        t[f"max_force.{a}.up"] = ("force", f"the same towards +{a}")
        t[f"max_force.{a}.down"] = ("force", f"the same towards -{a}")
        t[f"reach.{a}"] = ("length", f"the tool's travel along {a} from the start pose, the lesser way")
        t[f"reach.{a}.up"] = ("length", f"the same towards +{a}")
        t[f"reach.{a}.down"] = ("length", f"the same towards -{a}")
        t[f"max_stiffness.{a}"] = ("stiffness", f"the stiffness along {a} an explicit impedance loop at "
                                                "the robot's control rate keeps stable on the arm's own "
                                                "task inertia at the start pose (the bound "
                                                "current_impedance applies)")
    t["max_stiffness.rz"] = ("rot_stiffness", "the same about the task z: on a light wrist, what "
                                              "limits how hard the tool can be held in yaw")
    t["max_force.rz"] = ("torque", "the torque the arm can exert about the task z at the start pose")
    t["max_force.rz.up"] = ("torque", "the same towards +rz")
    t["max_force.rz.down"] = ("torque", "the same towards -rz")
    return t


# name -> (quantity kind, description)
ROBOT_VALUES: dict[str, tuple[str, str]] = _table()
