"""Robots behind one interface (``Robot``): the MuJoCo backend and the robot adapters.

``ROBOTS[name](scene, start_pose_world)`` returns a ready robot in a built scene. The
names, their aliases and task axes are declared in ``chamfer/robots.py`` (which the
loader reads without importing this package); ``ROBOTS`` holds the factories it names.
"""

from importlib import import_module

from chamfer.robots import ROBOTS as SPECS
from chamfer.robots import resolve

from .adeptone import AdeptOne, ScaraKinematics, describe_adeptone, make_adeptone
from .adeptone_plant import AdeptOnePlant
from .mujoco_backend import MujocoRobot, RobotDescription
from .robot import Robot, RobotState, SimView


def _factory(path: str):
    module, _, name = path.partition(":")
    return getattr(import_module(f"{__name__}.{module}"), name)


ROBOTS = {name: _factory(spec.factory) for name, spec in SPECS.items()}

__all__ = ["ROBOTS", "AdeptOne", "AdeptOnePlant", "MujocoRobot", "Robot", "RobotDescription", "RobotState",
           "ScaraKinematics", "SimView", "describe_adeptone", "make_adeptone", "resolve"]
