"""Calibration against gravity (002 ch. 2): the fits on synthetic data,
and the whole plan on one hidden simulated arm (the 10-arm table is
`chamfer calibrate --robot kinova --check 1-10`)."""

import math

import numpy as np
import pytest

from chamfer.hardware.calibration import Sweep, fit_phase, fit_ratio_friction
from chamfer.hardware.kinova import kinova_model, load_calibration

from cli_helpers import chamfer


# the rising leg and the falling one, as joint-4 angles: a symmetric sweep covers -90..90
# deg both ways; an asymmetric one falls back only to -30 deg, so friction no longer
# averages out of the mean of the two directions (the direction term has to be fitted)
LEGS = {"symmetric": ((-90, 90, 500), (90, -90, 500)),
        "asymmetric": ((-90, 90, 600), (90, -30, 300))}


def _sweep(legs, r, f, delta, s=2.0, noise=0.0, seed=0):
    up, down = (np.linspace(math.radians(a), math.radians(b), n) for a, b, n in LEGS[legs])
    th = np.concatenate([up, down])
    q = np.zeros((th.size, 6))
    q[:, 2] = math.pi / 2  # forearm level: joint 3 carries gravity torque
    q[:, 3] = th
    d = np.concatenate([np.ones(up.size), -np.ones(down.size)])
    cur = r * s * np.sin(th + delta) + f * d + np.random.default_rng(seed).normal(0, noise, th.size)
    return Sweep(3, np.zeros(6), q, cur, d)


@pytest.mark.parametrize("legs, noise, tol", [("symmetric", 0.02, 2e-3), ("asymmetric", 0.0, 1e-9)])
def test_phase_fit_recovers_shift_and_separates_friction(legs, noise, tol):
    sc, dl = fit_phase(_sweep(legs, 1.5, 0.6, math.radians(-10), noise=noise))
    assert dl == pytest.approx(math.radians(-10), abs=tol)
    assert sc == pytest.approx(3.0, rel=tol)


@pytest.mark.parametrize("legs", LEGS)
def test_ratio_and_friction_least_squares_on_the_models_gravity_torque(legs):
    model, _ = kinova_model()
    import pinocchio as pin

    sw = _sweep(legs, 1.0, 0.0, 0.0)
    data = model.createData()
    tau = np.array([pin.computeGeneralizedGravity(model, data, q)[3] for q in sw.q])
    sw.current = 1.9 * tau + 0.3 * sw.direction
    assert fit_ratio_friction(model, [sw]) == pytest.approx((1.9, 0.3), rel=1e-9)
    assert fit_ratio_friction(model, [sw], ratio=1.9)[1] == pytest.approx(0.3, rel=1e-9)


ARM = 7  # the hidden arm calibrated below


@pytest.fixture(scope="module")
def calibrated():
    """`chamfer calibrate`'s plan on hidden arm ARM, run once for the tests below."""
    from chamfer.calibrate import run_once

    return run_once(ARM)


def test_calibrating_a_hidden_arm_recovers_it(calibrated):
    from chamfer.calibrate import LIMITS, errors

    arm, cal = calibrated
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


def test_calibrate_writes_to_the_user_data_dir_not_the_package(calibrated, user_data, tmp_path, monkeypatch):
    """`chamfer calibrate --robot kinova --seed ARM`: the file goes to the user's data
    directory, the installed package is left as it was, and the package refuses to be
    written into. The calibration is the one above (the same arm, the same sweeps)."""
    from chamfer import calibrate
    from chamfer.hardware.calibration_files import package_root

    real = calibrate.run_once
    monkeypatch.setattr(calibrate, "run_once",
                        lambda seed, speed: calibrated if (seed, speed) == (ARM, 0.5) else real(seed, speed))
    r = chamfer("calibrate", "--robot", "kinova", "--seed", ARM, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert user_data.package_unchanged()
    assert [p.name for p in user_data.calibration.iterdir()] == ["kinova_calibration.yaml"]
    r = chamfer("calibrate", "--out", package_root() / "scenes", cwd=tmp_path)
    assert r.returncode == 2 and "read-only" in r.stderr


def test_the_servos_plain_float_pid_is_its_array_form_to_the_bit():
    """JointServo.current works per joint on plain floats (160k ticks a calibration): the
    same numbers as ratio * (kp e + kd (dq_ref - dq) + ki integral + g(q)) on arrays."""
    import pinocchio as pin

    from chamfer.hardware.calibration import JointServo
    from chamfer.hardware.kinova_calibration import RATIO_GUESS

    model, _ = kinova_model()
    servo, data = JointServo(model, RATIO_GUESS, 0.001), model.createData()
    rng = np.random.default_rng(4)
    integral = np.zeros(6)
    for _ in range(50):
        q, dq, q_ref, dq_ref = (rng.normal(0.0, 1.0, 6) for _ in range(4))
        got = servo.current(q, dq, q_ref.tolist(), dq_ref.tolist())
        e = q_ref - q
        integral += e * servo.dt
        tau = servo.kp * e + servo.kd * (dq_ref - dq) + servo.ki * integral
        tau += pin.computeGeneralizedGravity(model, data, q)
        assert np.array(got).tobytes() == (servo.ratio * tau).tobytes()
    assert servo.integral.tobytes() == integral.tobytes()
