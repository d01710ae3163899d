"""Chamfer: force-guided robotic assembly programmed as hybrid automata."""

__version__ = "0.1.0"
