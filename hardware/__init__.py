"""Robots behind one interface (``Robot``): the MuJoCo backend and the robot adapters.

``ROBOTS[name](scene, start_pose_world)`` returns a ready robot in a built scene.
"""

from .adeptone import AdeptOne, ScaraKinematics, describe_adeptone, make_adeptone
from .adeptone_plant import AdeptOnePlant
from .kinova import make_kinova
from .mujoco_backend import MujocoRobot, RobotDescription
from .robot import Robot, RobotState

ROBOTS = {
    "adeptone": make_adeptone,
    "kinova": make_kinova,
}

__all__ = ["ROBOTS", "AdeptOne", "AdeptOnePlant", "MujocoRobot", "Robot", "RobotDescription", "RobotState",
           "ScaraKinematics", "describe_adeptone", "make_adeptone"]
