"""The truth's audit of outcomes (chamfer/scenarios.py): every fixture declares what
"assembled" means in its ground truth, and the run's start is not it."""

import mujoco
import pytest

from chamfer.scenes import FIXTURES, build_scene


@pytest.mark.parametrize("fixture", sorted(FIXTURES))
def test_every_fixture_declares_assembled_and_the_start_is_not(fixture):
    scene = build_scene(fixture, {}, 1, (0.55, 0.25, 0.40))
    assert scene.assembled is not None, f"{fixture} declares no assembled test"
    d = mujoco.MjData(scene.mj_model)
    mujoco.mj_forward(scene.mj_model, d)
    ok, why = scene.assembled(scene.mj_model, d)
    assert not ok and why
