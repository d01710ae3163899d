"""The thesis task files' robot-relative values: what the task asks of a small arm,
and that the AdeptOne they were written for gets the same numbers as before."""

import pytest

from chamfer.automata import load_task
from chamfer.run import Run


def _search_radius(robot):
    run = Run(load_task("tasks/forward_clutch.yaml"), seed=1, robot=robot, max_time=0.4)
    run.execute()
    assert run.executor.state == "shallow.search"
    return run.executor._skill.p["max_radius"], run.executor.env["hold_xy"]


def test_the_clutch_spiral_reaches_further_by_the_lag_of_an_arm_that_holds_less_spring():
    radius, k = _search_radius("adeptone")
    assert k > 50000 and radius == 0.0016 + 0.0004          # play + 0.4 mm, to the bit
    radius, k = _search_radius("kinova")
    assert k < 50000
    assert radius == pytest.approx(0.002 + 10.0 * (1 / k - 1 / 50000), rel=1e-12)
    assert 0.0026 < radius < 0.003                           # 0.8 mm more on the Gen3 Lite
