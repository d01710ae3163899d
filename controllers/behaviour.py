"""The controller's input for one tick, ``Behaviour``: defined in ``chamfer/behaviour.py``
(no robot model needed), so the task program can build it without the laws."""

from chamfer.behaviour import Behaviour

__all__ = ["Behaviour"]
