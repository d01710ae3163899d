"""A joint-current-driven arm, the way the Kinova Gen3 Lite is servoed at low level.

The Gen3 Lite has no joint torque sensors and no wrist F/T sensor; in low-level servoing
each actuator takes a motor current and reports position, velocity and current back
(002 ch. 4). Everything above that (the current/torque ratios, friction compensation,
the impedance law, the estimate of the external wrench) lives in the adapter, so the
same adapter runs on either side of this interface:

- the simulated arm (a MuJoCo plant whose true ratios, friction and COM offsets are
  hidden from the adapter), and
- the real arm through Kinova's ``kortex_api`` (BaseCyclic at 1 kHz).

Units are SI and joint-space: rad, rad/s, A. Conversions to the vendor's units (degrees,
positions in [0, 360)) belong to the backend that talks to the vendor.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


@dataclass
class ActuatorFeedback:
    """One cycle of feedback from every actuator."""

    t: float              # s, the device's clock (simulated time, or monotonic on hardware)
    q: np.ndarray         # rad, unwrapped (continuous joints are not folded into [0, 2 pi))
    dq: np.ndarray        # rad/s
    current: np.ndarray   # A, measured motor current (what was driven, with its noise)


class CurrentModeArm(ABC):
    """n actuators servoed by motor current at period ``dt``.

    Lifecycle: ``connect()`` reaches the arm and checks it, leaving it in the vendor's
    own position hold (when the run is built: what can fail, fails before anything is
    commanded); ``start()`` enters low-level servoing with every actuator in current
    mode (as the loop begins), or raises a one-line RuntimeError having handed the arm
    back; then each cycle one ``read()`` and one ``write()``; ``stop()`` returns the arm
    to high-level servoing (the vendor's own position hold) and closes what ``connect``
    opened, and must be idempotent and safe to call from a fault handler, on Ctrl-C, or
    without ``start()``.
    """

    n: int
    dt: float

    def connect(self) -> None:
        """Reach the arm and check it, commanding nothing (a simulated arm: nothing)."""

    @abstractmethod
    def start(self) -> None: ...

    @abstractmethod
    def read(self) -> ActuatorFeedback: ...

    @abstractmethod
    def write(self, current) -> None:
        """Command motor currents (A, n numbers: an array or a list) for the next period."""

    @abstractmethod
    def stop(self) -> None: ...
