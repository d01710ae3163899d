"""The AdeptOne's plain-float kernels (NAC's tick, the SCARA's kinematics, the F/T
conversion, the motor commands, the plant's actuator faults, the signal stage, the
supervisor's limits and the command guard's pass): numba's compilation
gives Python's numbers to the bit on a real run's inputs and on the branches a nominal
run seldom takes; NAC's closed-form H⁻¹ is pinocchio's to rounding."""

import copy
import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from chamfer import guard, jit, safety, signal_stage
from chamfer.automata import load_task
from chamfer.controllers import nac, scara_kinematics
from chamfer.hardware import actuators, adeptone, mujoco_backend
from chamfer.run import Run
from chamfer.skills import spiral

numba = pytest.importorskip("numba")
TASK = Path(__file__).resolve().parent.parent / "tasks" / "peg_in_hole.yaml"
KERNELS = {"nac": nac.STEP, "pose": scara_kinematics.POSE, "wrench": mujoco_backend.WRENCH,
           "commands": actuators.COMMANDS, "produced": actuators.PRODUCED, "joint_state": adeptone.COUPLE,
           "stage": signal_stage.STAGE, "limits": safety.BROKEN, "guard": guard.PASS}


def _arrays(x):
    """A kernel argument as numba takes it: lists of floats (or bools) become arrays."""
    if isinstance(x, np.ndarray):
        return x.copy()
    if isinstance(x, list):
        kind = type(x[0]) if x else float
        return np.array(x, dtype=bool if kind is bool else np.intp if kind is int else float)
    return x


def _same(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


REPLAYED = 5    # every fifth call of a run is copied, and replayed compiled
BRANCHED = 97   # every 97th plain NAC tick (no model handed in, no model asked for) is varied


@pytest.fixture(scope="module")
def recorded():
    """Every call of the kernels in a second and a half of a peg-in-hole run (the approach
    and the first contact) as Python, counted; every fifth copied: inputs before the call,
    the call's result and its mutable arguments after it. And the inputs of every 97th
    plain NAC tick (a result False, ``args[11]`` False), with how many there were."""
    calls, counts, plain = {}, {}, {"count": 0, "inputs": []}
    mp = pytest.MonkeyPatch()
    for name, kern in KERNELS.items():
        counts[name] = 0

        def spy(*args, fn=kern.fn, name=name, log=calls.setdefault(name, [])):
            counts[name] += 1
            keep = (counts[name] - 1) % REPLAYED == 0
            # copied in case it is the 97th plain tick: known after the call (its result)
            branch = name == "nac" and not args[11] and plain["count"] % BRANCHED == 0
            before = copy.deepcopy(args) if keep or branch else None
            r = fn(*args)
            if keep:
                log.append((before, r, copy.deepcopy(args)))
            if name == "nac" and r is False and not args[11]:
                if branch:
                    plain["inputs"].append(before)
                plain["count"] += 1
            return r

        mp.setattr(kern, "_resolved", spy)
        mp.setattr(kern, "compiled", False)
    mp.setenv(jit.ENV, "0")
    try:
        Run(load_task(TASK), seed=1, max_time=1.5).execute()
    finally:
        mp.undo()
    return calls, counts, plain


_JITTED = {}


def _replay(kern, args):
    """``args`` (Python's lists) as arrays through numba's compilation of ``kern``, made
    once per kernel: each ``jitted()`` is a new dispatcher that loads the compilation
    again (about a tenth of a second a call)."""
    if kern not in _JITTED:
        _JITTED[kern] = kern.jitted()
    out = [_arrays(copy.deepcopy(a)) for a in args]
    return _JITTED[kern](*out), out


def _check(kern, before, result, after):
    got, out = _replay(kern, before)
    assert got == result
    for x, y in zip(after, out):
        if isinstance(x, (list, np.ndarray)):
            assert _same(x, y)


@pytest.mark.parametrize("name", list(KERNELS))
def test_numba_gives_pythons_numbers_on_a_runs_inputs(recorded, name):
    calls, counts, _ = recorded
    assert counts[name] > 1000 and len(calls[name]) == (counts[name] + REPLAYED - 1) // REPLAYED
    for before, result, after in calls[name]:
        _check(KERNELS[name], before, result, after)


@pytest.mark.parametrize("case", ["exact", "wind_up", "limits", "robot_springs", "nan"])
def test_nac_kernel_branches_give_the_same_numbers_compiled(recorded, case):
    """The model far ahead (first the request for its own kinematics, then the tick with
    them), held back by max_model_lead, torques at the effort limits, the springs on the
    robot, a non-finite wrench (NaN reaches the torques, for the command guard)."""
    rng = np.random.default_rng(11)
    step = nac.nac_step
    _, _, plain = recorded
    assert plain["count"] > 1000 and len(plain["inputs"]) == (plain["count"] + BRANCHED - 1) // BRANCHED
    for before in plain["inputs"]:
        args = copy.deepcopy(list(before))
        st, par, jp = args[12], args[13], args[14]
        if case == "exact":
            st[0] = [x + 0.02 * rng.normal() for x in args[0]]
            r = step(*copy.deepcopy(args))
            assert r is True                       # nothing done: it asks for the model's
            assert _replay(nac.STEP, args)[0] is True
            K = [list(row) for row in args[3]]   # the model's block: J's rows, the pose, the velocity
            K[0] = [x + 1e-3 for x in K[0]]
            K[4] = [p + 0.01 for p in K[4]]
            args[10], args[11] = K, True
        elif case == "wind_up":
            st[1] = [x + 100.0 * (1.0 if rng.random() < 0.5 else -1.0) for x in st[1]]
        elif case == "limits":
            jp[4] = [0.01] * 4
        elif case == "robot_springs":
            par[4] = 0.0
        else:
            args[2] = [math.nan] + args[2][1:]
        python = copy.deepcopy(args)
        r = step(*python)
        assert r is False
        _check(nac.STEP, args, r, python)
        tau = np.array(python[-1])
        if case == "nan":
            assert np.isnan(tau).any()
        else:
            assert np.all(np.abs(tau) <= np.array(jp[4]))
        if case == "wind_up":
            assert np.abs(np.subtract(python[12][0], args[0])) == pytest.approx(np.full(4, par[2]), rel=1e-9)


def _scara_models():
    from chamfer.controllers.plants import scara
    from chamfer.hardware import describe_adeptone
    from chamfer.scenes import build_scene

    yield describe_adeptone(build_scene("peg_in_hole", {}, 3, (0.55, 0.25, 0.40))).model
    model, _, _ = scara()  # with its links and centres of mass moved sideways, armatures set
    for j, dy in zip(range(1, 5), (0.03, -0.02, 0.015, 0.01)):
        model.jointPlacements[j].translation[1] += dy
        I = model.inertias[j]
        model.inertias[j] = pin.Inertia(I.mass, I.lever + np.array([0.01, dy, 0.02]), I.inertia)
    model.armature = np.array([0.3, 0.2, 5.0, 0.01])
    yield model


@pytest.mark.parametrize("which", [0, 1], ids=["adeptone", "offsets"])
def test_nac_s_closed_form_inverse_inertia_is_pinocchio_s(which):
    model = list(_scara_models())[which]
    geo = [x for p in model.jointPlacements[1:] for x in p.translation.tolist()] + [0.0] * 6
    geo += nac.inertia_values(model)
    data = model.createData()
    rng = np.random.default_rng(5)
    for _ in range(300):
        q = rng.uniform(-3.0, 3.0, 4)
        q[2] *= 0.05
        tau = rng.normal(scale=10.0, size=4)
        ref = pin.computeMinverse(model, data, q) @ tau
        got = nac.scara_accel(q[1], q[3], geo, *tau.tolist())
        assert got == pytest.approx(ref.tolist(), rel=1e-11, abs=1e-11 * np.abs(ref).max())
        assert np.linalg.solve(pin.crba(model, data, q), tau) == pytest.approx(ref, rel=1e-11, abs=1e-11)


def test_the_nearest_integer_is_python_s_round_compiled_too():
    xs = [0.5, 1.5, 2.5, -0.5, -1.5, -2.5, 0.49999999999999994, 2.5000000000000004, -3.7, 1e15 + 0.5, 0.0, -0.0]
    nearest = numba.njit(scara_kinematics.nearest_integer)
    for x in xs:
        assert scara_kinematics.nearest_integer(x) == round(x) == nearest(x)


@pytest.mark.parametrize("case", ["raw_nan", "raw_force", "force_nan", "joints_nan", "force", "position", "speed",
                                  "pose_nan", "workspace", "ok"])
def test_the_supervisor_kernel_finds_each_limit_compiled_too(case):
    """Each limit ``limits_broken`` looks for, broken alone (and none): numba's
    compilation and Python find the same one."""
    raw, q, dq = [1.0, -2.0, 3.0, 0.1, 0.0, -0.1], [0.1, -0.2, 0.01, 0.3], [0.01, 0.0, -0.02, 0.5]
    f, x, y, z = 4.0, 0.01, -0.02, 0.03
    lo, hi, vmax = [-1.0] * 4, [1.0] * 4, [2.0] * 4
    if case == "raw_nan":
        raw[4] = math.nan
    elif case == "raw_force":
        raw[2] = 500.0
    elif case == "force_nan":
        f = math.inf
    elif case == "joints_nan":
        dq[3] = math.nan
    elif case == "force":
        f = 250.0
    elif case == "position":
        q[1] = -1.5
    elif case == "speed":
        dq[2] = 3.0
    elif case == "pose_nan":
        z = math.nan
    elif case == "workspace":
        y = -0.3
    args = (raw, q, dq, f, x, y, z, 400.0, 200.0, 0.25, lo, hi, [-v for v in vmax], vmax)
    code = safety.limits_broken(*args)
    assert (code == safety.OK) == (case == "ok")
    assert _replay(safety.BROKEN, args)[0] == code


def test_the_spiral_kernel_gives_pythons_numbers():
    """The default spiral's tick (``spiral_out``) from its start (θ = 0) past a turn and
    out to its end: numba's compilation gives Python's θ, point and velocity to the bit."""
    a, speed, th = 0.0015 / (2 * math.pi), 0.01, 0.0
    origin = [0.01, -0.02, 0.03, 0.4]
    for k in range(0, 3000, 7):
        s = speed * k * 1e-3
        pose, vel = np.array(origin), np.zeros(4)
        got = _replay(spiral.OUT, [s, a, speed, th, list(origin), [0.0] * 4])
        th = spiral.spiral_out(s, a, speed, th, pose, vel)
        assert got[0] == th and _same(got[1][4], pose) and _same(got[1][5], vel)
