"""The hardware interface every backend implements (simulation or a real machine).

One tick reads the robot, computes, and writes a command. On hardware ``read`` paces the
loop; in simulation ``write`` advances physics by one step, so simulated time is
independent of wall time.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


@dataclass
class RobotState:
    """What the robot senses at one tick.

    ``wrench`` is the force and moment the *environment* exerts on the tool, at the tool
    point, in world axes: [fx, fy, fz, tx, ty, tz] (N, N·m). Pressing the tool down on a
    table gives fz > 0. The tool's own weight is already removed.

    ``load`` is the environment's torque on each joint (N·m), for a robot that senses
    force through its joints rather than a wrist sensor (the Gen3 Lite's momentum
    observer); None otherwise. It holds the moments ``wrench``'s task rows leave out.
    """

    t: float
    q: np.ndarray
    dq: np.ndarray
    wrench: np.ndarray
    load: np.ndarray | None = None


@dataclass(frozen=True)
class SimView:
    """The simulated world behind a robot (MuJoCo's model and data), for a viewer only:
    telemetry draws it; nothing that decides what the robot does may read it."""

    mj_model: object
    mj_data: object


class Robot(ABC):
    """A robot as the controller sees it: ``read()`` its state, ``write(tau)`` joint
    torques, once per tick. ``chamfer.hardware.ROBOTS[name](scene, start)`` builds one
    (``Run`` does; then ``start()`` as the loop begins, ``close()`` at its end); a new
    backend (another simulator, a real arm's driver) implements this class.

    Attributes every backend sets:
      model:        pinocchio Model of the arm and its tool (inertias as identified)
      tool_frame:   pinocchio frame id of the tool point (e.g. the peg tip)
      axes:         names of the task axes the arm controls, e.g. ("x", "y", "z", "rz")
      axis_rows:    rows of the 6-D spatial Jacobian (LOCAL_WORLD_ALIGNED) for those axes
      dt:           control period (s)
      effort_limit: joint torque/force limits (N·m or N)
      friction:     identified Coulomb friction per joint, for feed-forward
    """

    model: "object"
    tool_frame: int
    axes: tuple[str, ...]
    axis_rows: tuple[int, ...]
    dt: float
    effort_limit: np.ndarray
    friction: np.ndarray
    # Why the robot itself cannot go on (a lost servo link, a drive fault), or None. The
    # run loop faults with this reason; a simulation never sets it.
    fault: str | None = None
    # The tool Jacobian and g(q) the robot already takes in ``read`` (a ModelTerms of
    # controllers/kinematics.py), for the loop's kinematics and law to read at the same
    # q instead of computing them again; None when it takes none.
    terms = None

    @abstractmethod
    def read(self) -> RobotState:
        """This tick's sensed state (on hardware it waits for the next period)."""

    @abstractmethod
    def write(self, tau: np.ndarray) -> None:
        """Command joint torques (N·m, or N on prismatic joints) for the next period."""

    def start(self) -> None:
        """The loop begins: hardware enters the mode in which it takes ``write``'s
        commands (and its watchdog on them starts), right before the first ``read``. Until
        then a real robot is connected and checked but holds itself. A robot that cannot
        start sets ``fault`` (the loop faults with it). A simulation does nothing."""

    def close(self) -> None:
        """Leave the robot safe and release resources, started or not. Must be
        idempotent."""

    def sim_view(self) -> SimView | None:
        """The simulated world this robot moves in, or None (on hardware)."""
        return None
