"""Kinova Gen3 Lite: the controller's pinocchio model, from the same MJCF as the plant.

Issue 8, item 1 (the model) only. The robot is not in ``ROBOTS`` yet: there is no
current-mode plant, calibration or adapter (items 2-6).
"""

from __future__ import annotations

import os
from pathlib import Path

import mujoco
import pinocchio as pin

from chamfer.scenes.base import HERE as SCENES_DIR

from .adeptone import pinocchio_from_mjcf_text, repair_site_frames

XML_PATH = SCENES_DIR / "kinova_gen3_lite.xml"
JOINTS = tuple(f"joint_{i}" for i in range(1, 7))
EE_BODY = "end_effector_link"
TOOL_FRAME = "tool_frame"  # the published tool frame; scenes' "tool" site is the part's tip


def _is_path(source) -> bool:
    if isinstance(source, Path):
        return True
    return "<" not in source and os.path.exists(source)


def kinova_model(xml_text_or_path: str | Path = XML_PATH,
                 tool_frame: str = TOOL_FRAME) -> tuple[pin.Model, int]:
    """Pinocchio model of the arm (and whatever the MJCF holds below tool_mount) and the
    id of ``tool_frame``. Accepts a file path or MJCF text (e.g. a scene's robot_xml).

    Site frames are re-placed from MuJoCo's kinematics at q = 0 (pin 4.1's importer
    misplaces sites two fixed bodies below a joint, e.g. a peg's tip under tool_mount)."""
    if _is_path(xml_text_or_path):
        path = str(xml_text_or_path)
        model = pin.buildModelFromMJCF(path)
        m = mujoco.MjModel.from_xml_path(path)
    else:
        model = pinocchio_from_mjcf_text(xml_text_or_path)
        m = mujoco.MjModel.from_xml_string(xml_text_or_path)
    repair_site_frames(model, m)
    names = tuple(model.names[i] for i in range(1, model.njoints))
    if names != JOINTS:
        raise ValueError(f"pinocchio joints {names}, expected {JOINTS}")
    if not model.existFrame(tool_frame):
        raise ValueError(f"pinocchio model has no frame {tool_frame!r}")
    return model, model.getFrameId(tool_frame)
