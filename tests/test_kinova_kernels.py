"""The Kinova's plain-float kernels (the model's terms, the momentum observer's tick, the
current law's, the adapter's currents, the plant's feedback and produced torques): numba's compilation gives Python's numbers to the bit on a real run's
inputs and on the branches a nominal run seldom takes (a Jacobian near a singularity, coupled gains cut by
their largest eigenvalue, torques scaled at the effort limits, non-finite inputs)."""

import copy
import math
from pathlib import Path

import numpy as np
import pytest

from chamfer import jit, model_terms
from chamfer.automata import load_task
from chamfer.controllers import current_impedance
from chamfer.hardware import kinova, kinova_plant, kinova_wrench
from chamfer.run import Run

numba = pytest.importorskip("numba")
TASK = Path(__file__).resolve().parent.parent / "tasks" / "peg_in_hole.yaml"
REPLAYED = 5   # every fifth call of a run is copied, and replayed compiled
KERNELS = (kinova_wrench.OBSERVER, current_impedance.LAW, model_terms.TERMS, kinova.CURRENTS,
           kinova_plant.FEEDBACK, kinova_plant.TORQUES)


def _arrays(x):
    """A kernel argument as numba takes it: nested lists of floats become arrays."""
    if isinstance(x, list):
        return np.array(x, dtype=bool if x and isinstance(x[0], bool) else float)
    return x


@pytest.fixture(scope="module")
def recorded():
    """Every fifth call of each kernel in a second and a half of a Kinova peg-in-hole run
    (the approach and the first contact), Python's inputs (copied before the call) and
    outputs (its mutable arguments after it), and how many calls there were."""
    calls, counts = {}, {}
    mp = pytest.MonkeyPatch()
    for kern in KERNELS:
        name = kern.fn.__name__
        counts[name] = 0

        def spy(*args, fn=kern.fn, name=name, log=calls.setdefault(name, [])):
            counts[name] += 1
            if (counts[name] - 1) % REPLAYED:
                fn(*args)
                return
            before = copy.deepcopy(args)
            fn(*args)
            log.append((before, copy.deepcopy(args)))

        mp.setattr(kern, "_resolved", spy)
        mp.setattr(kern, "compiled", False)
    mp.setenv(jit.ENV, "0")
    try:
        Run(load_task(TASK), seed=1, robot="kinova", max_time=1.5).execute()
    finally:
        mp.undo()
    return calls, counts


def _same(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


_JITTED = {}


def _replay(kern, args):
    """``args`` (Python's lists) as arrays through numba's compilation of ``kern``."""
    if kern not in _JITTED:
        _JITTED[kern] = kern.jitted()
    out = [_arrays(copy.deepcopy(a)) for a in args]
    _JITTED[kern](*out)
    return out


@pytest.mark.parametrize("kern", KERNELS, ids=["observer", "law", "terms", "currents", "feedback", "torques"])
def test_numba_gives_pythons_numbers_on_a_runs_inputs(recorded, kern):
    calls, counts = recorded
    assert counts[kern.fn.__name__] > 1000
    for before, after in calls[kern.fn.__name__]:
        got = _replay(kern, before)
        for x, y in zip(after, got):
            if isinstance(x, list):
                assert _same(x, y)


def _observer_case(J, r=None, seed=0):
    rng = np.random.default_rng(seed)
    n = 6
    par = [1e-3, 40.0, 500.0, *rng.uniform(0.1, 1.0, n)]
    st = [rng.normal(size=n).tolist() for _ in range(3)]
    if r is not None:
        st[1] = list(r)
    vec = lambda: rng.normal(size=n).tolist()  # noqa: E731
    return [vec(), rng.uniform(0.3, 2.0, n).tolist(), vec(), vec(), vec(), (0.01 * rng.normal(size=n)).tolist(),
            J, par, st, [[0.0] * n for _ in range(n)], [0.0] * n, True]


def test_observer_kernel_solves_and_damps_near_a_singularity():
    rng = np.random.default_rng(3)
    J = rng.normal(size=(6, 6))
    case = _observer_case(J.tolist())
    kinova_wrench.observer_step(*case)
    w, r = np.array(case[10]), np.array(case[8][1])
    assert J.T @ w == pytest.approx(r, abs=1e-9)                    # Jᵀ w = r
    Js = J.copy()
    Js[5] = Js[4] * (1 + 1e-12)                                     # singular: damped
    case = _observer_case(Js.tolist())
    kinova_wrench.observer_step(*case)
    w, r = np.array(case[10]), np.array(case[8][1])
    assert np.linalg.solve(Js @ Js.T + 1e-6 * np.eye(6), Js @ r) == pytest.approx(w, rel=1e-6)
    for J_ in (J, Js, np.full((6, 6), np.nan)):
        case = _observer_case(J_.tolist(), seed=5)
        got = _replay(kinova_wrench.OBSERVER, case)
        kinova_wrench.observer_step(*case)
        assert _same(case[10], got[10]) and _same(case[8], got[8])
    assert not np.isfinite(case[10]).any()                            # NaN in, NaN out


def _law_case(scale=1.0, gains=1.0, seed=0, limit=10.0):
    rng = np.random.default_rng(seed)
    n, nv = 4, 6
    M = rng.normal(size=(nv, nv))
    Minv = np.linalg.inv(M @ M.T + nv * np.eye(nv)) * scale
    J6 = rng.normal(size=(6, nv))
    J = J6[[0, 1, 2, 5]]
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    v = lambda k=n: rng.normal(size=k).tolist()  # noqa: E731
    par = [300.0, 0.25 * 300.0 ** 2, 100.0 * gains, 1.0 * gains, 0.02, 1 / 0.007]
    jp = [[0.02] * nv, [1000.0] * nv, [0.5] * nv, [limit] * nv]
    m = n + 2
    scratch = [[[0.0] * c for _ in range(rw)] for rw, c in ((m, nv), (nv, m), (m, m), (m, m), (5, m))]
    return [J.tolist(), J6.tolist(), Minv.tolist(), (0.05 * rng.normal(size=nv)).tolist(), v(), v(), v(), v(), v(),
            [False, False, True, False], [3000.0 * gains] * n, [300.0 * gains] * n, R.tolist(), [0.0, 0.0, 1.0],
            [math.nan] * nv if math.isnan(scale) else v(nv), v(nv), v(nv), par, jp, *scratch, [0.0] * nv]


@pytest.mark.parametrize("scale, gains, limit", [(1.0, 1.0, 1e3), (50.0, 1e4, 1e3), (1.0, 1.0, 0.05),
                                                 (math.nan, 1.0, 1e3)])
def test_law_kernel_branches_give_the_same_numbers_compiled(scale, gains, limit):
    """Plain gains; stiff ones on a light task (the bound, then the eigenvalue, cut the
    dampers); a low limit (the law's torque scaled); a non-finite model (its NaN
    gravity reaches the torques, for the command guard to fault on)."""
    for seed in range(3):
        case = _law_case(scale, gains, seed, limit)
        got = _replay(current_impedance.LAW, case)
        current_impedance.law_step(*case)
        assert _same(case[-1], got[-1]) and _same(case[16], got[16])
        tau = np.array(case[-1])
        if math.isnan(scale):
            assert np.isnan(tau).all()
        else:
            assert np.all(np.abs(tau) <= limit)


def test_coupled_dampers_are_cut_to_the_stable_bound_by_the_largest_eigenvalue():
    """Stiff dampers on a light task: after the cut ρ(D½ A D½) is 2κ/dt, by LAPACK's
    eigenvalue to 1e-12 (the kernel's own is Jacobi's)."""
    for seed in range(3):
        case = _law_case(50.0, 1e4, seed)
        current_impedance.law_step(*case)
        d, A = np.sqrt(np.array(case[23][0])), np.array(case[21])     # v[0]: the dampers; a: A
        assert np.linalg.eigvalsh(d[:, None] * A * d[None, :])[-1] == pytest.approx(2 * 300.0, rel=1e-12)


@pytest.mark.parametrize("s, sv", [(0.02, 0.0), (0.0, 0.003), (0.05, 0.003), (0.0, 0.0)])
def test_the_plants_feedback_gives_the_same_numbers_compiled_with_either_noise(s, sv):
    rng = np.random.default_rng(5)
    n = 6
    vec = lambda: rng.normal(size=n).tolist()  # noqa: E731
    args = [vec(), rng.normal(size=n * ((s > 0) + (sv > 0))).tolist(), s, sv, vec(), vec(),
            [0.0] * n, [0.0] * n, [0.0] * n]
    want = copy.deepcopy(args)
    kinova_plant.FEEDBACK.fn(*want)
    got = _replay(kinova_plant.FEEDBACK, args)
    assert all(_same(x, y) for x, y in zip(want[6:], got[6:]))
    assert want[7] != args[5] if sv > 0 else want[7] == args[5]


def test_the_currents_and_torques_clipped_at_the_limits_give_the_same_numbers_compiled():
    """Torques beyond the effort limits either way (a nominal run seldom reaches them)."""
    n = 6
    tau, limit = [30.0, -30.0, 1.0, -1.0, 7.0, float("nan")], [20.0, 20.0, 20.0, 7.0, 7.0, 7.0]
    ratio = [1.03, 0.31, 1.03, 1.91, 2.04, 1.97]
    for kern, args in ((kinova.CURRENTS, [tau, limit, ratio, [0.0] * n, [0.0] * n]),
                       (kinova_plant.TORQUES, [[r * t for r, t in zip(ratio, tau)], [1 / r for r in ratio],
                                               limit, [0.0] * n, [0.0] * n])):
        want = copy.deepcopy(args)
        kern.fn(*want)
        got = _replay(kern, args)
        assert all(_same(x, y) for x, y in zip(want[3:], got[3:]))
        assert want[3][:2] == [20.0, -20.0] and math.isnan(want[3][5])
