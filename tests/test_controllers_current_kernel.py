"""The Kinova current law's plain-float kernel (``law_step``, the fixture tasks' case:
both tilts held, as many task rows as joints, the friction blend along the sensed load,
no torque rate) against the same law's array form (002 §3.2-3.3), on pinocchio's sample
6-DOF arm with CHAMFER_JIT's Python fallback: a torque-rate limit that never binds makes
the law take its array form, which must give the kernel's torques, tick after tick of a
closed loop, through the held load's dead band, the torque direction's blend and the
effort limits' scaling. (tests/test_kinova_kernels.py holds numba's compilation equal
to the Python kernel; this holds the kernel equal to the law it stands for.)"""

import numpy as np
import pytest

from chamfer import jit
from chamfer.controllers import REGISTRY, Behaviour, Kinematics
from chamfer.controllers.current_impedance import law_step
from chamfer.controllers.plants import Plant, six_dof

DT = 1e-3
Q0 = np.array([0.1, -0.4, 0.6, 0.2, 0.5, -0.3])


def _law(model, fid, rows, limit, **params):
    kin = Kinematics(model, fid, rows)
    law = REGISTRY["current_impedance"](model, kin, DT, np.full(model.nv, 0.4), np.full(model.nv, limit),
                                        friction_mode="blend", **params)
    return kin, law


@pytest.mark.parametrize("limit", [1e3, 3.0], ids=["free", "at_the_limits"])
@pytest.mark.parametrize("seed", [0, 1])
def test_the_kernel_gives_the_array_forms_torques_in_a_closed_loop(monkeypatch, limit, seed):
    monkeypatch.setenv(jit.ENV, "0")
    model, fid, rows = six_dof()
    kin, fast = _law(model, fid, rows, limit)
    rkin, ref = _law(model, fid, rows, limit, torque_rate=1e12)  # never binds: the array form
    assert fast._kernel and not ref._kernel   # the two forms this compares
    rng = np.random.default_rng(seed)
    plant = Plant(model, fid, rows, Q0)
    for k in (kin, rkin):
        k.update(plant.q, plant.dq)
    fast.reset(plant.q, plant.dq)
    ref.reset(plant.q, plant.dq)
    start = kin.pose.copy()
    b = Behaviour(start + [0.02, -0.01, 0.0, 0.1], np.array([0.05, 0.0, 0.0, 0.2]),
                  np.array([800.0, 800.0, 500.0, 10.0]), np.array([60.0, 60.0, 40.0, 1.0]),
                  np.array([0.0, 0.0, -5.0, 0.0]), np.array([False, False, True, False]))
    plant.dq = 0.3 * rng.normal(size=model.nv)
    load = rng.normal(size=model.nv)
    for tick in range(300):
        for k in (kin, rkin):
            k.update(plant.q, plant.dq)
        if tick % 50 == 0:   # the sensed load changes, at rest and moving joints alike
            load = rng.normal(size=model.nv)
        tau = fast.compute(plant.q, plant.dq, np.zeros(4), b, load)
        want = ref.compute(plant.q, plant.dq, np.zeros(4), b, load)
        assert tau == pytest.approx(want, rel=1e-9, abs=1e-9), tick
        assert np.all(np.abs(tau) <= limit * (1 + 1e-12))
        plant.step(tau)
    assert np.isfinite(plant.q).all()


def _coupled_damping_case(corr, dq, share=None, scale=(1.0, 2.0, 0.5, 3.0)):
    """law_step with every direction damped (force axes, setpoint 0, no spring, no
    friction, no gravity, limits far off, the tool on its held axis): its torques are
    -Jcᵀ D Jc q̇. ``corr`` is the correlation of the directions' inverse inertias
    A = Jc M⁻¹ Jcᵀ (M = I): each D_i at its own limit κ/(dt A_ii) makes D½ A D½ =
    (κ/dt) corr, so the coupled limit of _gains binds where ρ(corr) > 2. ``share``: the
    task rows' damping asked as that share of their own limits (the tilts' at theirs),
    so D½ A D½ = (κ/dt) W½ corr W½ with unlike diagonal entries. Also returns the
    kernel's scratch ``e``, D½ A D½ after its Jacobi rotations. ``scale``: the square
    roots of the directions' inverse inertias A_ii."""
    corr = np.asarray(corr, float)
    m = nv = len(corr)
    scale = np.array(scale[:m])                     # directions of unlike inertias
    Jc = np.linalg.cholesky(corr * np.outer(scale, scale))   # Jc Jcᵀ = S corr S
    n = m - 2                                   # the task's rows; the last two the tilts'
    J6 = np.zeros((6, nv))
    J6[3:5] = Jc[n:]
    r = 0.3 / DT
    par = [r, 0.25 * r * r, 0.0, 1e12, 0.02, 1.0 / 0.007]
    jp = [[0.0] * nv, [1.0] * nv, [0.0] * nv, [1e12] * nv]
    vel = (Jc[:n] @ dq).tolist()
    A = Jc @ Jc.T
    d = r / A.diagonal()
    damp = [1e12] * n if share is None else (np.asarray(share) * d[:n]).tolist()
    scratch = [[[0.0] * c for _ in range(rw)] for rw, c in ((m, nv), (nv, m), (m, m), (m, m), (5, m))]
    out = [0.0] * nv
    law_step(Jc[:n].tolist(), J6.tolist(), np.eye(nv).tolist(), list(dq), [0.0] * n, vel, [0.0] * n,
             [0.0] * n, [0.0] * n, [True] * n, [0.0] * n, damp, np.eye(3).tolist(), [0.0, 0.0, 1.0],
             [0.0] * nv, [0.0] * nv, [0.0] * nv, par, jp, *scratch, out)
    d[:n] = np.minimum(d[:n], damp)
    sd = np.sqrt(d)
    rho = np.linalg.eigvalsh(sd[:, None] * A * sd[None, :])[-1]
    return np.array(out), Jc, d, rho, r, np.array(scratch[3])


@pytest.mark.parametrize("corr", [
    [[1.0, 0.9, 0.9], [0.9, 1.0, 0.9], [0.9, 0.9, 1.0]],             # ρ(corr) = 2.8
    [[1.0, 0.7, 0.5, 0.3], [0.7, 1.0, 0.6, 0.4], [0.5, 0.6, 1.0, 0.8], [0.3, 0.4, 0.8, 1.0]],
], ids=["three", "four"])
def test_the_kernels_coupled_damping_cut_is_the_largest_eigenvalues(corr):
    """002 §3.2's explicit-loop bound dt ρ(A D) < 2κ with the directions coupled: law_step
    finds ρ by its Jacobi rotations and scales D by 2κ/(dt ρ), as eigvalsh gives it."""
    dq = np.array([0.3, -0.2, 0.5, 0.1][:len(corr)])
    tau, Jc, d, rho, r, _ = _coupled_damping_case(corr, dq)
    assert rho > 2.0 * r * 1.05      # the case binds
    want = -Jc.T @ ((d * 2.0 * r / rho) * (Jc @ dq))
    assert tau == pytest.approx(want, rel=1e-10, abs=1e-12)
    assert _array_forms_damping(Jc, r) == pytest.approx(d * 2.0 * r / rho, rel=1e-10)


@pytest.mark.parametrize("case", ["below_one", "none"])
def test_the_kernels_coupled_cut_counts_a_direction_damped_below_one_or_not_at_all(case):
    """The Gen3 Lite's yaw is one light wrist joint: its damping limit κ/(dt A_ii) is
    0.06 N·m·s/rad (module doc), below 1. The coupled bound must count such a direction
    like any other (its √D_i is a number, not a NaN that drops every row's sum): here
    the lightest direction's own limit is 0.19; or one direction asks for no damping at
    all (√0 = 0) and the other three still bind together."""
    if case == "below_one":
        corr = [[1.0, 0.9, 0.9], [0.9, 1.0, 0.9], [0.9, 0.9, 1.0]]         # ρ(corr) = 2.8
        dq = np.array([0.3, -0.2, 0.5])
        tau, Jc, d, rho, r, _ = _coupled_damping_case(corr, dq, scale=(1.0, 2.0, 40.0))
        assert 0.0 < d.min() < 1.0
    else:
        corr = [[1.0, 0.9, 0.8, 0.7], [0.9, 1.0, 0.9, 0.8], [0.8, 0.9, 1.0, 0.9], [0.7, 0.8, 0.9, 1.0]]
        dq = np.array([0.3, -0.2, 0.5, 0.1])
        tau, Jc, d, rho, r, _ = _coupled_damping_case(corr, dq, share=[0.0, 1.0])
        assert d[0] == 0.0
    assert rho > 2.0 * r * 1.05
    want = -Jc.T @ ((d * 2.0 * r / rho) * (Jc @ dq))
    assert tau == pytest.approx(want, rel=1e-10, abs=1e-12)


@pytest.mark.parametrize("share", [[1.0, 0.3], [0.3, 1.0]], ids=["theta_negative", "theta_positive"])
def test_the_kernels_jacobi_rotations_diagonalize_unlike_directions(share):
    """The rotation that zeroes e_pq solves t² + 2θt - 1 = 0 for t = tan φ with θ =
    (e_qq - e_pp) / 2e_pq; its smaller root is sign(θ) / (|θ| + √(θ² + 1)). With the
    first pair's diagonal entries unlike (the first task row damped at its own limit,
    the second at 0.3 of it), θ starts negative or positive: either way the rotations
    leave eigvalsh's eigenvalues on the diagonal, and the cut is the largest one's."""
    corr = [[1.0, 0.9, 0.8, 0.7], [0.9, 1.0, 0.9, 0.8], [0.8, 0.9, 1.0, 0.9], [0.7, 0.8, 0.9, 1.0]]
    dq = np.array([0.3, -0.2, 0.5, 0.1])
    tau, Jc, d, rho, r, e = _coupled_damping_case(corr, dq, share)
    sd = np.sqrt(d)
    e0 = sd[:, None] * (Jc @ Jc.T) * sd[None, :]
    theta = (e0[1, 1] - e0[0, 0]) / (2.0 * e0[0, 1])
    assert (theta < 0) == (share[0] > share[1]) and abs(theta) > 0.1
    assert rho > 2.0 * r * 1.05      # the case binds
    # rows 0 and 1 of the scratch hold the torques' two parts afterwards; rows 2 and 3 are
    # the rotated matrix's: off-diagonal zero, eigenvalues on the diagonal
    ev = np.linalg.eigvalsh(e0)
    for i in (2, 3):
        assert np.abs(np.delete(e[i], i)).max() < 1e-10 * rho
        assert np.abs(ev - e[i, i]).min() < 1e-10 * rho
    want = -Jc.T @ ((d * 2.0 * r / rho) * (Jc @ dq))
    assert tau == pytest.approx(want, rel=1e-10, abs=1e-12)


def test_the_kernels_stiffness_is_limited_by_each_directions_inverse_inertia():
    """002 §3.2's explicit-loop limit on a spring: K_i ≤ (κ/dt)² / (4 A_ii). On position
    axes at rest, no damping, no friction, no gravity, the tool on its held axis, the
    torque is Jᵀ K (x_d - x): the first direction asks for far more than its limit, the
    second for less."""
    corr = np.array([[1.0, 0.3, 0.2, 0.1], [0.3, 1.0, 0.2, 0.1], [0.2, 0.2, 1.0, 0.1], [0.1, 0.1, 0.1, 1.0]])
    scale = np.array([2.0, 0.5, 1.0, 3.0])
    Jc = np.linalg.cholesky(corr * np.outer(scale, scale))
    m = nv = 4
    n = 2
    J6 = np.zeros((6, nv))
    J6[3:5] = Jc[n:]
    r = 0.3 / DT
    rr = 0.25 * r * r
    A = Jc @ Jc.T
    stiff = [1e12, 0.5 * rr / A[1, 1]]
    att = [0.01, -0.02]
    scratch = [[[0.0] * c for _ in range(rw)] for rw, c in ((m, nv), (nv, m), (m, m), (m, m), (5, m))]
    out = [0.0] * nv
    law_step(Jc[:n].tolist(), J6.tolist(), np.eye(nv).tolist(), [0.0] * nv, [0.0] * n, [0.0] * n, att,
             [0.0] * n, [0.0] * n, [False] * n, stiff, [0.0] * n, np.eye(3).tolist(), [0.0, 0.0, 1.0],
             [0.0] * nv, [0.0] * nv, [0.0] * nv, [r, rr, 0.0, 0.0, 0.02, 1.0 / 0.007],
             [[0.0] * nv, [1.0] * nv, [0.0] * nv, [1e12] * nv], *scratch, out)
    k = np.array([rr / A[0, 0], stiff[1]])
    assert out == pytest.approx(Jc[:n].T @ (k * np.array(att)), rel=1e-12, abs=1e-15)



def test_a_task_direction_the_arm_cannot_move_keeps_its_gains_in_both_forms():
    """A task row of the Jacobian that is zero (a singular pose: no joint moves the tool
    along that axis) has A_ii = 0, no inertia to limit its gains by (002 §3.2's D_i ≤
    κ/(dt A_ii) is no limit): the direction keeps the behaviour's gains, and the torques
    are the other directions' alone, in the kernel and in the array form's ``_gains``,
    with no division by zero."""
    m = nv = 4
    n = 2
    J = np.array([[1.0, 0.5, 0.2, 0.1], [0.0, 0.0, 0.0, 0.0]])
    J6 = np.zeros((6, nv))
    J6[3:5] = [[0.0, 0.0, 1.0, 0.2], [0.0, 0.0, 0.0, 1.0]]
    r = 0.3 / DT
    stiff, damp, att = [500.0, 700.0], [3.0, 4.0], [0.01, -0.02]
    scratch = [[[0.0] * c for _ in range(rw)] for rw, c in ((m, nv), (nv, m), (m, m), (m, m), (5, m))]
    out = [0.0] * nv
    law_step(J.tolist(), J6.tolist(), np.eye(nv).tolist(), [0.0] * nv, [0.0] * n, [0.0] * n, att,
             [0.0] * n, [0.0] * n, [False] * n, stiff, damp, np.eye(3).tolist(), [0.0, 0.0, 1.0],
             [0.0] * nv, [0.0] * nv, [0.0] * nv, [r, 0.25 * r * r, 0.0, 0.0, 0.02, 1.0 / 0.007],
             [[0.0] * nv, [1.0] * nv, [0.0] * nv, [1e12] * nv], *scratch, out)
    assert out == pytest.approx(J[0] * stiff[0] * att[0], rel=1e-12, abs=1e-15)
    model, fid, rows = six_dof()
    _, law = _law(model, fid, rows, 1e3)
    Jc = np.vstack([J, J6[3:5]])
    b = Behaviour(np.zeros(n), np.zeros(n), np.array(stiff), np.array(damp), np.zeros(n))
    k, d = law._gains(Jc @ Jc.T, b)
    assert np.isfinite(k + d).all() and k[1] == stiff[1] and d[1] == damp[1]


def test_the_kernels_held_load_counts_by_its_excess_over_the_dead_band():
    """At rest on the attractor (no spring, no damper, no gravity) each joint's torque is
    F tanh(sign(h) (|h| - band) / (0.05 F)) of the load h held from when it last moved
    (002 eq. 3.16 smoothed, the dead band taken off): loads just past the band, where
    the tanh is far from ±1, each on its own side."""
    m = nv = 4
    n = 2
    J = np.array([[1.0, 0.5, 0.2, 0.1], [0.0, 1.0, 0.4, 0.3]])
    J6 = np.zeros((6, nv))
    J6[3:5] = [[0.0, 0.0, 1.0, 0.2], [0.0, 0.0, 0.0, 1.0]]
    F, band = 0.4, 0.02
    held = [0.03, -0.05, 0.5, -0.021]
    scratch = [[[0.0] * c for _ in range(rw)] for rw, c in ((m, nv), (nv, m), (m, m), (m, m), (5, m))]
    out = [0.0] * nv
    law_step(J.tolist(), J6.tolist(), np.eye(nv).tolist(), [0.0] * nv, [0.0] * n, [0.0] * n, [0.0] * n,
             [0.0] * n, [0.0] * n, [False] * n, [0.0] * n, [0.0] * n, np.eye(3).tolist(), [0.0, 0.0, 1.0],
             [0.0] * nv, [0.0] * nv, list(held), [0.3 / DT, 0.0, 0.0, 0.0, 0.02, 1.0 / 0.007],
             [[band] * nv, [1.0 / (0.05 * F)] * nv, [F] * nv, [1e12] * nv], *scratch, out)
    h = np.array(held)
    assert out == pytest.approx(F * np.tanh(np.sign(h) * (np.abs(h) - band) / (0.05 * F)), rel=1e-12)

def _array_forms_damping(Jc, r):
    """The array form's ``_gains`` (a redundant arm's, a feed-forward's) on the same
    inverse inertia, every direction asking for far more damping than it can have."""
    model, fid, rows = six_dof()
    kin, law = _law(model, fid, rows, 1e3, stability=r * DT)
    n = len(Jc) - 2
    b = Behaviour(np.zeros(n), np.zeros(n), np.zeros(n), np.full(n, 1e12), np.zeros(n))
    law._dh = [1e12, 1e12]
    return law._gains(Jc @ Jc.T, b)[1]


def test_the_kernel_does_not_cut_where_only_gershgorins_bound_exceeds_the_limit():
    """Rows of |corr| summing past 2 (Gershgorin's bound above 2κ/dt) with ρ(corr) below 2:
    the directions' own limits stand."""
    corr = [[1.0, 0.5, 0.55], [0.5, 1.0, 0.0], [0.55, 0.0, 1.0]]     # ρ 1.74, a row of 2.05
    dq = np.array([0.3, -0.2, 0.5])
    tau, Jc, d, rho, r, _ = _coupled_damping_case(corr, dq)
    assert rho < 2.0 * r and np.abs(corr).sum(axis=1).max() > 2.0
    assert tau == pytest.approx(-Jc.T @ (d * (Jc @ dq)), rel=1e-10, abs=1e-12)
    assert _array_forms_damping(Jc, r) == pytest.approx(d, rel=1e-12)


def test_the_kernel_at_rest_compensates_no_friction_for_a_held_load_inside_the_dead_band(monkeypatch):
    """At rest on the attractor the law's torque is gravity plus F tanh(...) along the
    load held from when each joint last moved, less the dead band (load_deadband x F):
    a held load inside the band counts as none (no compensation), one beyond it gives
    F in its direction (module doc; 002 eq. 3.16)."""
    import pinocchio as pin

    monkeypatch.setenv(jit.ENV, "0")
    model, fid, rows = six_dof()
    kin, law = _law(model, fid, rows, 1e3)
    assert law._kernel
    band = 0.05 * 0.4                                  # load_deadband x F
    load = np.array([0.5 * band, -0.9 * band, 0.5, -0.5, 0.95 * band, -3 * band])
    q = Q0.copy()
    kin.update(q, np.zeros(6))
    law.reset(q, np.zeros(6))
    b = Behaviour(kin.pose.copy(), np.zeros(4), np.array([800.0, 800.0, 500.0, 10.0]),
                  np.array([60.0, 60.0, 40.0, 1.0]), np.zeros(4))
    moving = np.full(6, 0.05)                          # above load_speed: each joint takes the load
    kin.update(q, moving)
    law.compute(q, moving, np.zeros(4), b, load)
    kin.update(q, np.zeros(6))
    tau = law.compute(q, np.zeros(6), np.zeros(4), b, np.zeros(6))   # at rest: the held load
    g = pin.computeGeneralizedGravity(model, model.createData(), q)
    beyond = np.abs(load) > band
    assert tau - g == pytest.approx(np.where(beyond, 0.4 * np.sign(load), 0.0), abs=1e-6)
