"""Calibration against gravity (002 ch. 2): the fits on synthetic data,
and the whole plan on one hidden simulated arm (the 10-arm table is
`chamfer calibrate --robot kinova --check 1-10`)."""

import math

import numpy as np
import pytest

from chamfer.hardware.calibration import Sweep, fit_phase, fit_ratio_friction
from chamfer.hardware.kinova import kinova_model, load_calibration


def _synthetic(r, f, delta, s=2.0, noise=0.0, seed=0):
    th = np.linspace(-math.pi / 2, math.pi / 2, 500)
    rng = np.random.default_rng(seed)
    q = np.zeros((1000, 6))
    q[:, 2] = math.pi / 2  # forearm level: joint 3 carries gravity torque
    q[:, 3] = np.concatenate([th, th[::-1]])
    d = np.concatenate([np.ones(500), -np.ones(500)])
    cur = r * s * np.sin(q[:, 3] + delta) + f * d + rng.normal(0, noise, 1000)
    return Sweep(3, np.zeros(6), q, cur, d)


def test_phase_fit_recovers_shift_and_ignores_friction():
    sc, dl = fit_phase(_synthetic(1.5, 0.4, -10 * math.pi / 180, noise=0.02))
    assert dl == pytest.approx(-10 * math.pi / 180, abs=2e-3)
    assert sc == pytest.approx(3.0, rel=2e-3)


def test_ratio_and_friction_least_squares_on_the_models_gravity_torque():
    model, _ = kinova_model()
    import pinocchio as pin

    base = _synthetic(1.0, 0.0, 0.0)
    data = model.createData()
    tau = np.array([pin.computeGeneralizedGravity(model, data, q)[3] for q in base.q])
    base.current = 1.9 * tau + 0.3 * base.direction
    r, f = fit_ratio_friction(model, [base])
    assert r == pytest.approx(1.9, rel=1e-9) and f == pytest.approx(0.3, rel=1e-9)
    r, f = fit_ratio_friction(model, [base], ratio=1.9)
    assert f == pytest.approx(0.3, rel=1e-9)


def test_calibrating_a_hidden_arm_recovers_it():
    from chamfer.calibrate import LIMITS, errors, run_once

    arm, cal = run_once(7)
    e = errors(cal, arm.truth)
    assert e["ratio"].max() < LIMITS["ratio"]
    assert e["friction"].max() < LIMITS["friction"]
    assert e["com"].max() < LIMITS["com"]
    assert len(e["com"]) == 6
    # the servo only knew 002's table values; the answer is the arm's, not the table's
    assert np.abs(cal.ratio / np.array([1.028, 0.307, 1.028, 1.907, 2.037, 1.972]) - 1).max() > 0.01


def test_the_shipped_calibration_loads():
    cal = load_calibration()
    assert cal["ratio"].shape == (6,) and np.all(cal["ratio"] > 0)
    assert set(cal["com_offset"]) == {"upper_wrist", "lower_wrist", "forearm", "arm"}


def test_bad_calibration_file_is_one_clear_error(tmp_path):
    p = tmp_path / "cal.yaml"
    p.write_text("ratio: [1, 2, 3]\nfriction: [0, 0, 0, 0, 0, 0]\n")
    with pytest.raises(ValueError, match="'ratio' must be 6 finite numbers"):
        load_calibration(p)
    with pytest.raises(FileNotFoundError, match="chamfer calibrate"):
        load_calibration(tmp_path / "missing.yaml")
