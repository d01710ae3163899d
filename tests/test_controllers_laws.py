"""Each law against its theory, on pinocchio arms simulated with ABA (no MuJoCo).

Step responses vs the designed mass-spring-damper (ωn, ζ within 5 %), stiffness slopes
(2 %), hybrid force regulation on a 10 kN/m wall, the An–Hollerbach instability of the
J⁻¹S hybrid form, the dynamically consistent nullspace, friction compensation modes.
"""

import numpy as np
import pinocchio as pin
import pytest

from chamfer.controllers import REGISTRY, Behaviour, Kinematics
from chamfer.controllers.plants import Plant, one_axis, six_dof, two_link, wall

DT = 1e-3
IMPEDANCE_LAWS = ["nac", "implicit", "impedance", "stiffness", "impedance_ff", "opspace",
                  "external"]


def make(name, arm, q0, friction=None, **params):
    model, fid, rows = arm
    plant = Plant(model, fid, rows, q0, friction=friction)
    kin = Kinematics(model, fid, rows)
    ctrl = REGISTRY[name](model, kin, DT, np.zeros(model.nv) if friction is None else friction,
                          np.full(model.nv, 1e6), **params)
    kin.update(plant.q, plant.dq)
    ctrl.reset(plant.q, plant.dq)
    return plant, kin, ctrl


def task_inertia(model, kin, q):
    return np.linalg.inv(kin.J @ np.linalg.inv(pin.crba(model, model.createData(), q)) @ kin.J.T)


def step_response(name, arm, q0, axis, amp, k, b, steps=1000, **params):
    """1 s of a step: the fitted ωn and ζ are 2 s's to 2.6e-3, to 1.0e-2 for inertia
    shaping on the coupled arm, against a 5 % tolerance and designed errors of 1.4 % at
    most (measured on every case below)."""
    plant, kin, ctrl = make(name, arm, q0, **params)
    n = len(arm[2])
    x0 = kin.pose.copy()
    att = x0.copy()
    att[axis] += amp
    beh = Behaviour(att, np.zeros(n), np.full(n, k), np.full(n, b), np.zeros(n))
    lam = task_inertia(arm[0], kin, plant.q)
    xs = np.empty(steps)
    for i in range(steps):  # kin is at the plant's state: make() and the end of each tick
        plant.step(ctrl.compute(plant.q, plant.dq, plant.wrench, beh))
        kin.update(plant.q, plant.dq)
        xs[i] = kin.pose[axis] - x0[axis]
    return xs, lam


def fit_second_order(x, amp):
    """(ωn, ζ, worst residual / amp) of the best-fitting underdamped step response."""
    from scipy.optimize import least_squares  # here: half a second of import for each worker

    t = np.arange(1, len(x) + 1) * DT

    def model(p):
        wn, z = p
        wd = wn * np.sqrt(1 - z * z)
        return amp * (1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z * wn / wd * np.sin(wd * t)))

    r = least_squares(lambda p: model(p) - x, [10.0, 0.3], bounds=([0.1, 0.01], [1e3, 0.99]))
    return r.x[0], r.x[1], np.max(np.abs(model(r.x) - x)) / abs(amp)


def check_designed(x, amp, k, b, m):
    wn, zeta, resid = fit_second_order(x, amp)
    wn_d, zeta_d = np.sqrt(k / m), b / (2 * np.sqrt(k * m))
    assert wn == pytest.approx(wn_d, rel=0.05), (wn, wn_d)
    assert zeta == pytest.approx(zeta_d, rel=0.05), (zeta, zeta_d)
    assert resid < 0.03  # and it *is* a second-order response, not just a fit
    return wn / wn_d - 1, zeta / zeta_d - 1


@pytest.mark.parametrize("name", IMPEDANCE_LAWS)
def test_one_axis_step_is_the_designed_mass_spring_damper(name):
    k, b, m = 2000.0, 60.0, 18.0  # ωn 10.5 rad/s, ζ 0.16
    x, _ = step_response(name, one_axis(m), np.zeros(1), 0, 0.01, k, b)
    check_designed(x, 0.01, k, b, m)


@pytest.mark.parametrize("name", IMPEDANCE_LAWS)
@pytest.mark.parametrize("axis", [0, 1])
def test_two_link_step_is_the_designed_mass_spring_damper(name, axis):
    # at q2 ≈ 90° the arm's task inertia is nearly diagonal (coupling 3 %), so each axis
    # is one mass-spring-damper with m = Λ_ii; the law must not add dynamics of its own
    k, b = 300.0, 8.0
    x, lam = step_response(name, two_link(), np.array([0.0, 1.58]), axis, 0.01, k, b)
    check_designed(x, 0.01, k, b, lam[axis, axis])


@pytest.mark.parametrize("axis", [0, 1])
def test_inertia_shaping_decouples_and_sets_the_designed_inertia(axis):
    """impedance_ff (15.13/15.16): with Λ = 3 kg on both axes, where the arm's own task
    inertia is strongly coupled, each axis responds as 3 kg on the spring; the law
    without force feedback (opspace) does not, which is what shaping buys."""
    arm, q0, k, b = two_link(), np.array([0.3, 0.8]), 300.0, 8.0
    x, lam = step_response("impedance_ff", arm, q0, axis, 0.01, k, b, inertia=[3.0, 3.0])
    assert abs(lam[0, 1]) > 0.3 * np.sqrt(lam[0, 0] * lam[1, 1])  # really coupled here
    check_designed(x, 0.01, k, b, 3.0)
    x, _ = step_response("opspace", arm, q0, axis, 0.01, k, b)
    assert fit_second_order(x, 0.01)[2] > 0.1  # not one mass-spring-damper


def test_one_axis_inertia_shaping_to_a_lighter_mass():
    k, b = 2000.0, 60.0
    x, _ = step_response("impedance_ff", one_axis(18.0), np.zeros(1), 0, 0.01, k, b, inertia=5.0)
    check_designed(x, 0.01, k, b, 5.0)


@pytest.mark.parametrize("name", ["stiffness", "impedance", "opspace"])
@pytest.mark.parametrize("axis", [0, 1])
def test_stiffness_slope_equals_commanded(name, axis):
    """Push the end point with a constant force, let it settle: Δf / Δx = K (2 %)."""
    K = np.array([1500.0, 600.0])
    slopes = []
    for force in (5.0, 10.0):
        def env(pose, vel, force=force):
            w = np.zeros(2)
            w[axis] = force
            return w
        arm = two_link()
        plant, kin, ctrl = make(name, arm, np.array([0.3, 1.9]))
        plant.environment = env
        x0 = kin.pose.copy()
        beh = Behaviour(x0.copy(), np.zeros(2), K, np.array([80.0, 80.0]), np.zeros(2))
        # settled by 1.5 s (the slope within 1e-4 of its 4-s value in every case): 2 s,
        # and the arm at rest at the end, so a law that is still moving cannot pass
        for _ in range(2000):
            kin.update(plant.q, plant.dq)
            plant.step(ctrl.compute(plant.q, plant.dq, plant.wrench, beh))
        kin.update(plant.q, plant.dq)
        assert np.abs(kin.velocity).max() < 1e-5
        slopes.append((force, kin.pose[axis] - x0[axis]))
    (f1, d1), (f2, d2) = slopes
    assert (f2 - f1) / (d2 - d1) == pytest.approx(K[axis], rel=0.02)


def hybrid_on_wall(projection, q0, T=3.0, fd=10.0, speed=0.01, wall_k=1e4):
    """Two-link arm pressing a 10 kN/m wall (normal x) with fd while its attractor slides
    along y at ``speed``. Returns sensed normal force and y tracking error per tick.
    3 s: the (SJ)⁺ form is at 10 N within 2 mN by 2 s (over its last 2 s of 3, force
    within 1 mN of 10 N, the seconds' means 1.4 mN apart) and J⁻¹S loses contact half
    the time from 1 s on (measured over 10 s: the same figures in every second after)."""
    arm = two_link()
    plant, kin, ctrl = make("hybrid", arm, np.array(q0), projection=projection)
    plant.environment = wall(0, kin.pose[0], wall_k)
    beh = Behaviour(kin.pose.copy(), np.zeros(2), np.array([2000.0, 2000.0]),
                    np.array([60.0, 60.0]), np.array([fd, 0.0]), np.array([True, False]))
    y0 = kin.pose[1]
    n = int(T / DT)
    force, err = np.full(n, np.nan), np.full(n, np.nan)
    for i in range(n):  # kin is at the plant's state: make() and the end of each tick
        beh.attractor[1] = y0 + speed * i * DT
        beh.attractor_velocity[1] = speed
        plant.step(ctrl.compute(plant.q, plant.dq, plant.wrench, beh))
        if not np.all(np.abs(plant.q) < 50):
            break  # diverged
        kin.update(plant.q, plant.dq)
        force[i] = -plant.wrench[0]
        err[i] = kin.pose[1] - beh.attractor[1]
    return force, err


def test_hybrid_regulates_force_on_a_stiff_wall_while_tracking_along_it():
    force, err = hybrid_on_wall("pinv", [0.0, 1.5])
    late = force[-2000:]  # the last 2 s of 3
    assert np.all(np.isfinite(force))
    assert abs(late.mean() - 10.0) < 0.2  # < 2 % of the setpoint
    assert late.std() < 0.2               # steady: no oscillation
    assert abs(late[1000:].mean() - late[:1000].mean()) < 0.02  # and no drift between its seconds
    assert np.all(force[1000:] > 5.0)     # contact kept throughout
    assert np.abs(err[-2000:]).max() < 1e-3  # tracks the sliding attractor within 1 mm


def test_an_hollerbach_jinv_hybrid_unstable_where_pinv_is_stable():
    """Same arm, wall, gains, configuration: the J⁻¹S position loop (Raibert–Craig)
    oscillates and loses contact; the weighted (SJ)⁺ form (Fisher–Mujtaba) holds."""
    # 2 s, judged from 1 s on: by then J⁻¹S loses contact half the time (std 12 N, as
    # over 10 s) and (SJ)⁺ is within 2 mN of 10 N
    f_pinv, _ = hybrid_on_wall("pinv", [0.0, 1.0], T=2.0)
    f_jinv, _ = hybrid_on_wall("jinv", [0.0, 1.0], T=2.0)
    assert f_pinv[1000:].std() < 0.1 and abs(f_pinv[1000:].mean() - 10.0) < 0.2
    late = f_jinv[1000:]
    assert not np.all(np.isfinite(late)) or late.std() > 5.0
    assert not np.all(np.isfinite(late)) or (late < 0.5).mean() > 0.1  # repeated loss of contact


def test_nullspace_torque_is_dynamically_consistent():
    """002 eq. C.7: J M⁻¹ N τ₂ = 0 for any τ₂ on the redundant 6-DOF arm."""
    model, fid, rows = six_dof()
    kin = Kinematics(model, fid, rows)
    ctrl = REGISTRY["opspace"](model, kin, DT, np.zeros(6), np.full(6, 1e6))
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(-1, 1, 6)
        kin.update(q, np.zeros(6))
        lam, minv = ctrl.task_inertia(q, kin.J)
        tau2 = rng.normal(size=6)
        ntau = ctrl.nullspace(kin.J, lam, minv, tau2)
        assert np.abs(kin.J @ minv @ ntau).max() < 1e-9 * np.abs(tau2).max()
        assert np.abs(ntau).max() > 1e-3  # and it is not trivially zero


def test_opspace_posture_task_returns_a_redundant_arm_without_disturbing_the_task():
    """6-DOF arm, 3-axis position task at rest, joints kicked at 0.3 rad/s: with the
    nullspace posture task (002 eq. 3.14) the joints come back near q0 while the tool
    stays on the attractor; without it they wander off."""
    model, fid, _ = six_dof()
    model.gravity.linear[:] = 0.0
    arm = (model, fid, (0, 1, 2))  # position only: the yaw of a tilted tool is not ∫ω_z
    q0 = pin.neutral(model) + 0.4
    out = {}
    for kn, dn in ((0.0, 0.0), (20.0, 2.0)):
        plant, kin, ctrl = make("opspace", arm, q0, nullspace_stiffness=kn, nullspace_damping=dn)
        beh = Behaviour(kin.pose.copy(), np.zeros(3), np.full(3, 400.0), np.full(3, 40.0),
                        np.zeros(3))
        plant.dq[:] = 0.3
        task_err = 0.0
        for i in range(3000):
            kin.update(plant.q, plant.dq)
            plant.step(ctrl.compute(plant.q, plant.dq, plant.wrench, beh))
            if i > 1000:
                task_err = max(task_err, np.abs(kin.pose - beh.attractor).max())
        out[kn] = (task_err, np.abs(plant.q - q0).max())
    assert out[20.0][0] < 2e-3
    assert out[20.0][1] < 0.15
    assert out[0.0][1] > 0.5


@pytest.mark.parametrize("mode", ["none", "torque", "velocity", "blend"])
def test_friction_compensation_modes_against_coulomb_friction(mode):
    """One axis, 18 kg, 12 N Coulomb friction that sticks below F, spring 2000 N/m and
    300 N·s/m (ζ 0.79) to a 10 mm step; each mode comes to rest where its theory says.

    At rest the spring plus the compensation cannot exceed F (002 Fig. 3.1), so:
    uncompensated the rest band is |e| ≤ F/K = 6 mm, and the axis, sliding against F,
    settles about e = F/K with the step's overshoot: it stops at the first turn,
    F/K − (e0 − F/K)·OS, OS = exp(−πζ/√(1−ζ²)) (5.93 mm). Torque and blended
    compensation (at rest the blend is the torque's) leave the smoothed sign's band,
    K e + F tanh(K e / (0.05 F)) ≤ F: e ≤ 0.0796 F/K = 0.478 mm, 12.6 times narrower,
    reached from above. Velocity-direction compensation cancels friction only while
    moving: the step runs frictionless and sticks at its first turn, e0·OS past."""
    from scipy.optimize import brentq

    F, K, B, m, e0 = 12.0, 2000.0, 300.0, 18.0, 0.01
    plant, kin, ctrl = make("impedance", one_axis(m), np.zeros(1), friction=np.array([F]),
                            friction_mode=mode)
    beh = Behaviour(np.array([e0]), np.zeros(1), np.array([K]), np.array([B]), np.zeros(1))
    for _ in range(3000):
        kin.update(plant.q, plant.dq)
        plant.step(ctrl.compute(plant.q, plant.dq, plant.wrench, beh))
    kin.update(plant.q, plant.dq)
    err = e0 - kin.pose[0]
    assert abs(plant.dq[0]) < 1e-6   # at rest: the bands below are rest bands
    zeta = B / (2.0 * np.sqrt(K * m))
    overshoot = np.exp(-np.pi * zeta / np.sqrt(1.0 - zeta * zeta))
    # the turns: the continuous step's overshoot, which the 1 kHz law meets to 2 %
    if mode == "none":   # stalled by friction inside its band, not crept home
        assert err <= F / K
        assert (F / K - err) / ((e0 - F / K) * overshoot) == pytest.approx(1.0, abs=0.1)
    elif mode == "velocity":
        assert -err / (e0 * overshoot) == pytest.approx(1.0, abs=0.1)
    else:   # the band's edge, approached from above (to 1e-11 m after 3 s)
        band = brentq(lambda x: x + np.tanh(x / 0.05) - 1.0, 0.0, 1.0) * F / K
        assert err == pytest.approx(band, rel=1e-3)


def test_friction_compensation_follows_the_net_load_when_one_is_given():
    """At rest the torque direction is sign(tau + load): a joint the environment pushes
    harder than the law pulls is compensated the environment's way (002's sign(tau)
    would push back against it and let stiction hold the joint off its equilibrium)."""
    model, fid, rows = one_axis(1.0)
    kin = Kinematics(model, fid, rows)
    ctrl = REGISTRY["impedance"](model, kin, DT, [2.0], [1e6], friction_mode="blend")
    rest, tau = np.zeros(1), np.array([1.0])
    assert ctrl.friction_compensation(tau, rest)[0] == pytest.approx(2.0, rel=1e-3)
    assert ctrl.friction_compensation(tau, rest, np.array([-1.5]))[0] == pytest.approx(-2.0, rel=1e-3)
    assert ctrl.friction_compensation(tau, rest, np.array([-0.5]))[0] == pytest.approx(2.0, rel=1e-3)
    # moving, the velocity direction rules whatever the load
    assert ctrl.friction_compensation(tau, np.array([-1.0]), np.array([0.8]))[0] == pytest.approx(-2.0, rel=1e-3)
