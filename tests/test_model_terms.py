"""The model's terms a tick shares (chamfer/model_terms.py): a serial chain's kernel
agrees with pinocchio within 1e-12 on every term, numba's compilation gives Python's
numbers to the bit, and any other model takes pinocchio's own calls."""

import math

import numpy as np
import pinocchio as pin
import pytest

from chamfer.controllers import Kinematics, TaskFrame
from chamfer.hardware.kinova import describe_kinova, load_calibration, kinova_model
from chamfer.model_terms import TERMS, ModelTerms, chain_geometry


def _kinova():
    """The controller's Kinova model as a run has it: calibrated COMs, on its pedestal."""
    d = describe_kinova(str(kinova_model.__defaults__[0]), "tool_frame", load_calibration(), (0.25, 0.25, 0.2))
    return d.model, d.tool_frame


def _sample():
    """pinocchio's sample arm (joints about x, y and z), with rotor armature."""
    model = pin.buildSampleModelManipulator()
    model.armature[:] = np.linspace(0.01, 0.06, model.nv)
    return model, model.nframes - 1


def _reference(model, fid, q, dq):
    data = model.createData()
    J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    pl = data.oMf[fid]
    g = pin.computeGeneralizedGravity(model, data, q)
    p = pin.rnea(model, data, q, np.zeros(model.nv), dq) - g
    C = pin.computeCoriolisMatrix(model, data, q, dq)
    return {"J": J, "R": pl.rotation.copy(), "t": pl.translation.copy(), "g": g, "p": p, "ctq": C.T @ dq,
            "Minv": pin.computeMinverse(model, data, q)}


def _terms(T, q, dq):
    p, ctq = T.momentum(q, dq)
    out = {"p": p, "ctq": ctq, "J": T.jacobian(q), "g": T.gravity(q), "Minv": T.minverse(q),
           "R": T.rotation, "t": T.translation}
    return {k: np.array(v) for k, v in out.items()}


@pytest.mark.parametrize("build", [_kinova, _sample], ids=["kinova", "sample"])
def test_a_chains_terms_are_pinocchios_within_1e_12(build):
    model, fid = build()
    T = ModelTerms(model, fid)
    assert T.chain
    rng = np.random.default_rng(7)
    for _ in range(50):
        q, dq = rng.uniform(-3.0, 3.0, model.nv), rng.uniform(-3.0, 3.0, model.nv)
        got, ref = _terms(T, q, dq), _reference(model, fid, q, dq)
        for k, v in ref.items():
            scale = max(1.0, float(np.abs(v).max()))
            assert np.abs(got[k] - v).max() <= 1e-12 * scale, k


def test_the_terms_follow_the_state_and_a_later_phase_reads_them_again():
    model, fid = _kinova()
    T = ModelTerms(model, fid)
    q, dq = np.full(6, 0.3), np.full(6, 0.2)
    p = T.momentum(q, dq)[0].copy()
    J = T.jacobian(q)
    assert T.jacobian(q.copy()) is J                      # the same state: not recomputed
    assert np.abs(T.momentum(q, 2 * dq)[0] - 2 * p).max() < 1e-12   # linear in q̇
    g = T.gravity(q).copy()
    T.jacobian(q + 0.1)                                   # a new q: every term anew
    assert not np.array_equal(T.gravity(q + 0.1), g)
    ref = pin.computeMinverse(model, model.createData(), q + 0.1)
    assert np.abs(T.minverse(q + 0.1) - ref).max() < 1e-12 * np.abs(ref).max()


def test_numba_gives_pythons_numbers_and_a_non_finite_state_gives_nan():
    pytest.importorskip("numba")
    model, fid = _kinova()
    T = ModelTerms(model, fid)
    jitted = TERMS.jitted()
    # ModelTerms keeps its arrays as lists when kernels run as Python (CHAMFER_JIT=0)
    geo = np.asarray(T._geo, dtype=float)
    rng = np.random.default_rng(11)
    states = [rng.uniform(-3.0, 3.0, (2, 6)) for _ in range(20)]
    states.append(np.array([[0.1, math.nan, 0.2, 0.3, 0.4, 0.5], [0.0] * 6]))
    states.append(np.array([[0.1, math.inf, 0.2, 0.3, 0.4, 0.5], [0.0] * 6]))
    for q, dq in states:
        for level in (0, 1, 2):
            out, s = np.zeros_like(T._out), np.zeros_like(T._s)
            jitted(q, dq, geo, out, s, level)
            out_l, s_l = np.zeros_like(T._out).tolist(), np.zeros_like(T._s).tolist()
            TERMS.fn(q.tolist(), dq.tolist(), geo.tolist(), out_l, s_l, level)
            assert np.array_equal(np.array(out_l).view(np.int64), out.view(np.int64))
    # NaN in, NaN out, no error: the tool's placement, its Jacobian's linear rows, g, M⁻¹
    assert np.isnan(out[15:, :3]).all() and np.isnan(out[:3]).all() and np.isnan(out[6]).all()
    assert np.isnan(out[9:15]).all()


def test_a_model_that_is_not_such_a_chain_takes_pinocchios_calls():
    model = pin.buildSampleModelHumanoidRandom()          # a free flyer and branches
    fid = model.nframes - 1
    assert chain_geometry(model, fid) is None
    T = ModelTerms(model, fid)
    assert not T.chain
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    dq = np.linspace(-0.5, 0.5, model.nv)
    got, ref = _terms(T, q, dq), _reference(model, fid, q, dq)
    for k, v in ref.items():
        assert np.array_equal(got[k], v), k


@pytest.mark.parametrize("yaw", [0.0, 2.5])
def test_kinematics_over_a_chains_terms_is_pinocchios(yaw):
    """The task rows' kernel (task_step) against the array form over pinocchio's terms,
    the yaw continuous through ±180°."""
    model, fid = _kinova()
    frame = TaskFrame((0.55, 0.25, 0.40), yaw)
    fast, ref = Kinematics(model, fid, (0, 1, 2, 5), frame), Kinematics(model, fid, (0, 1, 2, 5), frame)
    ref.terms.chain, ref._task = False, None              # pinocchio's calls and numpy's products
    ref.terms._placement, ref.terms._gq, ref.terms._mq = ref.terms.data.oMf[fid], None, None
    q, dq = np.array([-0.16, -0.18, 1.38, 1.57, 1.58, 1.41]), np.full(6, 0.1)
    for k in range(160):
        q = q + np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.1])    # the wrist turns the tool 2.5 times round
        fast.update(q, dq)
        ref.update(q, dq)
        for a, b in ((fast.pose, ref.pose), (fast.velocity, ref.velocity), (fast.J, ref.J)):
            assert np.abs(a - b).max() < 1e-12
    assert abs(fast.pose[3] - ref.pose[3]) < 1e-12 and abs(fast.pose[3]) > 4 * math.pi
