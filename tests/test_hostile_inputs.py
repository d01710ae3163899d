"""Hostile input: every malformed task file or command line is one located line, exit 2."""

from chamfer.automata.context import FORCE_LIMIT
from chamfer.safety import Limits


def test_the_loaders_force_limit_is_the_supervisors():
    assert FORCE_LIMIT == Limits().max_force
