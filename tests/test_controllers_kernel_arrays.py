"""The laws' plain-float kernels called as numba's compilation is (arrays in, arrays
written), but run by Python: each caller's compiled branch (NAC's on a SCARA, 004 eq.
4.2-4.5; the SCARA's closed-form kinematics; the current law, 002 §3.2-3.3) must give its
list branch's numbers, tick after tick of a closed loop. The compiled branch is what a
run takes when numba imports; tests/test_kinova_kernels.py compiles it, which takes
seconds, so this holds its arguments (their order, the state written back, the second
call past exact_model_lead) in milliseconds."""

import numpy as np
import pytest

from chamfer.controllers import REGISTRY, Behaviour, current_impedance, nac, scara_kinematics
from chamfer.controllers.plants import Plant, scara, six_dof
from chamfer.controllers.scara_kinematics import task_kinematics

DT = 1e-3
KERNELS = (nac.STEP, scara_kinematics.POSE, current_impedance.LAW)


def _built(monkeypatch, compiled, make):
    """``make()`` with every kernel resolved to its Python function, told it is compiled
    (arrays) or not (lists)."""
    for k in KERNELS:
        monkeypatch.setattr(k, "_resolved", k.fn)
        monkeypatch.setattr(k, "compiled", compiled)
    return make()


def _pair(monkeypatch, make):
    return _built(monkeypatch, False, make), _built(monkeypatch, True, make)


def test_nac_on_a_scara_gives_the_same_torques_from_arrays_as_from_lists(monkeypatch):
    model, fid, rows = scara()
    q0 = np.array([0.3, 1.2, -0.05, 1.6])   # rz 3.1 rad: the step below turns it past π

    def make():
        kin = task_kinematics(model, fid, rows)
        return kin, REGISTRY["nac"](model, kin, DT, np.array([8.0, 4.5, 12.0, 0.4]),
                                    np.array([20.0, 10.0, 250.0, 1.0]))   # low: the model runs ahead
    (kl, ll), (ka, la) = _pair(monkeypatch, make)
    assert ll._scara and not ll._compiled and la._compiled and ka._compiled
    plants = [Plant(model, fid, rows, q0, friction=np.array([8.0, 4.5, 12.0, 0.4])) for _ in range(2)]
    for (k, law), p in zip(((kl, ll), (ka, la)), plants):
        k.update(p.q, p.dq)
        law.reset(p.q, p.dq)
    start = kl.pose.copy()
    b = Behaviour(start.copy(), np.zeros(4), np.array([2000.0, 2000.0, 3000.0, 20.0]),
                  np.array([200.0, 200.0, 300.0, 2.0]), np.array([0.0, 0.0, -20.0, 0.0]),
                  np.array([False, False, True, False]))
    wrench = np.array([1.5, -2.0, 5.0, 0.1])
    leads, last = 0, None
    for tick in range(100):
        if tick == 20:   # a step far enough that the model leads past exact_model_lead
            b.attractor[:2] += [0.03, -0.02]
            b.attractor[3] += 0.5
        taus = []
        for (k, law), p in zip(((kl, ll), (ka, la)), plants):
            k.update(p.q, p.dq)
            taus.append(law.compute(p.q, p.dq, wrench, b))
        assert np.array_equal(taus[0], taus[1]), tick
        if last is not None:    # the torque handed out is the caller's: the next tick leaves it
            assert np.array_equal(last[0], last[1]), tick
        last = taus[1], taus[1].copy()
        assert np.array_equal(ll._st, la._st) and np.array_equal(ll.model_pose, la.model_pose), tick
        assert ka.pose_values == kl.pose_values and ka.J_values == kl.J_values
        leads += np.abs(ll.q_model - plants[0].q).max() > ll.exact_model_lead
        for tau, p in zip(taus, plants):
            p.step(tau)
    assert 10 < leads < 80   # the kernel's second call, on the model's own kinematics, taken
    assert kl.pose_values[3] > np.pi   # rz continuous through π


@pytest.mark.parametrize("limit", [1e3, 3.0], ids=["free", "at_the_limits"])
def test_the_current_law_gives_the_same_torques_from_arrays_as_from_lists(monkeypatch, limit):
    model, fid, rows = six_dof()
    q0 = np.array([0.1, -0.4, 0.6, 0.2, 0.5, -0.3])

    def make():
        from chamfer.controllers import Kinematics
        kin = Kinematics(model, fid, rows)
        return kin, REGISTRY["current_impedance"](model, kin, DT, np.full(model.nv, 0.4),
                                                  np.full(model.nv, limit), friction_mode="blend")
    (kl, ll), (ka, la) = _pair(monkeypatch, make)
    assert ll._kernel and not ll._compiled and la._compiled
    plant = Plant(model, fid, rows, q0)
    plant.dq = np.array([0.3, -0.2, 0.1, 0.0, 0.4, -0.1])
    for k, law in ((kl, ll), (ka, la)):
        k.update(plant.q, plant.dq)
        law.reset(plant.q, plant.dq)
    b = Behaviour(kl.pose + [0.02, -0.01, 0.0, 0.1], np.array([0.05, 0.0, 0.0, 0.2]),
                  np.array([800.0, 800.0, 500.0, 10.0]), np.array([60.0, 60.0, 40.0, 1.0]),
                  np.array([0.0, 0.0, -5.0, 0.0]), np.array([False, False, True, False]))
    rng = np.random.default_rng(3)
    for tick in range(40):
        if tick % 10 == 0:   # the sensed load changes, moving joints and resting alike
            load = rng.normal(size=model.nv)
        for k in (kl, ka):
            k.update(plant.q, plant.dq)
        tau = ll.compute(plant.q, plant.dq, np.zeros(4), b, load)
        assert np.array_equal(la.compute(plant.q, plant.dq, np.zeros(4), b, load), tau), tick
        assert np.array_equal(la._load, ll._load), tick   # the held loads written back
        plant.step(tau)


def test_a_chains_task_rows_from_arrays_are_its_lists(monkeypatch):
    """``Kinematics.update`` on a chain (the Gen3 Lite's case, chamfer/model_terms.py):
    ``task_step`` handed the arrays, as compiled, gives the pose, velocity and Jacobian
    its list branch gives, tick after tick."""
    from chamfer import model_terms
    from chamfer.controllers import Kinematics, kinematics

    model, fid, rows = six_dof()
    kins = []
    for compiled in (False, True):
        for k in (kinematics.TASK, model_terms.TERMS):
            monkeypatch.setattr(k, "_resolved", k.fn)
            monkeypatch.setattr(k, "compiled", compiled)
        kins.append(Kinematics(model, fid, rows))
    assert kins[0].terms.chain and not kins[0]._task_compiled and kins[1]._task_compiled
    q, dq = np.array([0.1, -0.4, 0.6, 0.2, 0.5, -0.3]), np.array([0.3, -0.2, 0.1, 0.0, 0.4, 3.0])
    for _ in range(5):
        for k in kins:
            k.update(q, dq)
        assert np.array_equal(kins[0].pose, kins[1].pose) and np.array_equal(kins[0].J, kins[1].J)
        assert np.array_equal(kins[0].velocity, kins[1].velocity)
        q = q + 0.1 * dq
