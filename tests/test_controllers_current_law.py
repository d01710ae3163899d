"""The Kinova's current-based impedance law (controllers/current_impedance.py, 002 §3.2-3.3)
on pinocchio's sample 6-DOF arm, without MuJoCo: the explicit loop's gain limit when the
task directions are coupled, the posture damper of a redundant task (002 eq. 3.14), the
held load's dead band, a non-finite reading, and the parameters' messages."""

import numpy as np
import pinocchio as pin
import pytest

from chamfer.controllers import REGISTRY, Behaviour, Kinematics
from chamfer.controllers.plants import Plant, six_dof

DT = 1e-3
# A configuration whose five task directions (x, y, z, rz and the held rx, ry) are
# strongly coupled through the arm's inertia: the largest eigenvalue of the task
# mobility's correlation matrix A_ij / sqrt(A_ii A_jj) is about 3 (asserted below).
Q_COUPLED = np.array([0.32, -0.97, 0.59, -3.0, 0.74, -0.41])


def current_law(model, fid, rows, **params):
    kin = Kinematics(model, fid, rows)
    law = REGISTRY["current_impedance"](model, kin, DT, np.zeros(model.nv), np.full(model.nv, 1e6),
                                        friction_mode="none", **params)
    return kin, law


def task_mobility(model, kin, law, q):
    """A = Jc M⁻¹ Jcᵀ over the law's task rows (x, y, z, rz, then the held rx, ry)."""
    data = model.createData()
    J6 = pin.computeFrameJacobian(model, data, q, kin.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    Jc = np.vstack([kin.J, J6[law.held]])
    return Jc @ pin.computeMinverse(model, data, q) @ Jc.T


def test_coupled_directions_share_the_explicit_loops_damping_limit():
    """Each direction's damper alone is limited to κ / (A_ii dt); on coupled directions
    those limits together still give dt ρ(A D) up to κ λ_max(C), past 2 (the explicit
    loop's bound) at κ = 0.9 here. The law cuts them together to dt ρ(A D) ≤ 2κ, so a kick
    dies out under a damper asked far beyond the limit instead of growing tick by tick."""
    model, fid, rows = six_dof()
    kin, law = current_law(model, fid, rows, stability=0.9, hold_stiffness=0.0, hold_damping=1e5)
    kin.update(Q_COUPLED, np.zeros(6))
    A = task_mobility(model, kin, law, Q_COUPLED)
    C = A / np.sqrt(np.outer(A.diagonal(), A.diagonal()))
    assert 0.9 * np.linalg.eigvalsh(C)[-1] > 2.2   # each limit on its own would diverge
    plant = Plant(model, fid, rows, Q_COUPLED)
    kin.update(plant.q, plant.dq)
    law.reset(plant.q, plant.dq)
    b = Behaviour.hold(kin.pose.copy(), np.zeros(4), np.full(4, 1e5))
    plant.dq = 0.05 * np.ones(6)
    speeds = []   # of the tool, in the five damped directions and the held ones
    for _ in range(100):
        kin.update(plant.q, plant.dq)
        plant.step(law.compute(plant.q, plant.dq, np.zeros(4), b))
        speeds.append(np.abs(np.concatenate([kin.velocity, kin.J6[law.held] @ plant.dq])).max())
    assert np.all(np.isfinite(speeds)) and max(speeds) < 0.1
    assert speeds[-1] < 0.03 * speeds[0]   # damped, not merely bounded


def test_a_redundant_tasks_posture_damper_slows_null_space_motion():
    """Position and yaw only (``hold_rotations: false``) leave two joints' worth of null
    space on a 6-DOF arm; 002 eq. 3.14's damper D_n q̇ slows a joint velocity that moves
    no task axis, which keeps going without it, and the tool stays where it is held."""
    def after(damping):
        model, fid, rows = six_dof()
        q0 = np.array([0.1, -0.4, 0.6, 0.2, 0.5, -0.3])
        kin, law = current_law(model, fid, rows, hold_rotations=False, nullspace_stiffness=0.0,
                               nullspace_damping=damping)
        plant = Plant(model, fid, rows, q0)
        kin.update(plant.q, plant.dq)
        law.reset(plant.q, plant.dq)
        assert law.redundant and not law.held
        plant.dq = 0.5 * np.linalg.svd(kin.J)[2][-1]   # a joint velocity no task axis sees
        hold = kin.pose.copy()
        b = Behaviour.hold(hold, np.full(4, 1000.0), [60.0, 60.0, 60.0, 0.5])
        for _ in range(400):
            kin.update(plant.q, plant.dq)
            plant.step(law.compute(plant.q, plant.dq, np.zeros(4), b))
        kin.update(plant.q, plant.dq)
        return np.linalg.norm(plant.dq), np.abs(kin.pose[:3] - hold[:3]).max()

    slow, off = after(2.0)
    free, _ = after(0.0)
    assert slow < 0.5 * free and free > 0.3
    assert off < 2e-3


def test_a_held_load_within_its_dead_band_sets_no_direction():
    """``held_load``: the environment's joint torque as last seen moving, less the dead
    band (load_deadband x F, the estimate's error in free motion); a load inside the band
    is none, in either direction, and a larger one keeps its sign."""
    model, fid, rows = six_dof()
    kin = Kinematics(model, fid, rows)
    F = np.full(6, 2.0)
    law = REGISTRY["current_impedance"](model, kin, DT, F, np.full(6, 1e6), load_deadband=0.05)
    q = np.zeros(6)
    kin.update(q, q)
    law.reset(q, q)
    band = 0.05 * 2.0
    moving = np.full(6, 0.1)   # faster than load_speed: the load is taken as it is
    load = np.array([0.5 * band, -0.5 * band, 0.0, band + 0.3, -(band + 0.2), 0.99 * band])
    held = law.held_load(load, moving)
    assert held == pytest.approx([0.0, 0.0, 0.0, 0.3, -0.2, 0.0], abs=1e-12)
    # at rest the last moving load is kept, whatever the estimate reads now
    assert law.held_load(np.full(6, 5.0), np.zeros(6)) == pytest.approx(held, abs=1e-12)
    assert law.held_load(None, moving) is None


def test_a_non_finite_gain_gives_a_non_finite_command_not_an_exception():
    """A NaN damping (a skill's bug) passes through the gain limit, as a NaN passes
    through ``within_limits``, for the command guard to fault on (chamfer/guard.py)."""
    model, fid, rows = six_dof()
    kin, law = current_law(model, fid, rows)
    kin.update(Q_COUPLED, np.zeros(6))
    law.reset(Q_COUPLED, np.zeros(6))
    b = Behaviour.hold(kin.pose.copy(), np.full(4, 1000.0), [50.0, np.nan, 50.0, 0.5])
    tau = law.compute(Q_COUPLED, np.full(6, 0.01), np.zeros(4), b)
    assert tau.shape == (6,) and not np.all(np.isfinite(tau))


@pytest.mark.parametrize("name,value", [("nullspace_stiffness", [1.0, 2.0]),
                                        ("nullspace_damping", [0.1, 0.2, 0.3]),
                                        ("posture", [0.0] * 5), ("torque_rate", [1.0, 2.0])])
def test_a_per_joint_parameter_of_the_wrong_length_is_named(name, value):
    model, fid, rows = six_dof()
    with pytest.raises(ValueError, match=rf"^{name}: expected 1 or 6 values, got {len(value)}$"):
        current_law(model, fid, rows, **{name: value})


@pytest.mark.parametrize("q", [[0.1, -0.4, 0.6, 0.2, 0.5, -0.3], [0.32, -0.97, 0.59, -3.0, 0.74, -0.41]])
def test_an_arm_that_cannot_carry_itself_gets_at_most_its_effort_limit(q):
    """Gravity alone beyond a joint's limit (14 N·m on joint 2 in the first pose, -15 N·m
    on joint 4 in the second, against 8 N·m): no scale of the law's torque brings it back
    (``within_limits``), and the clip still keeps every joint within ±limit."""
    model, fid, rows = six_dof()
    q = np.array(q)
    kin = Kinematics(model, fid, rows)
    limit = np.full(6, 8.0)
    law = REGISTRY["current_impedance"](model, kin, DT, np.zeros(6), limit, friction_mode="none")
    kin.update(q, np.zeros(6))
    law.reset(q, np.zeros(6))
    g = pin.computeGeneralizedGravity(model, model.createData(), q)
    assert np.abs(g).max() > 12.0 and np.abs(g).min() < 8.0   # the case is not degenerate
    tau = law.compute(q, np.zeros(6), np.zeros(4), Behaviour.hold(kin.pose.copy(), np.full(4, 500.0),
                                                                     np.full(4, 20.0)))
    assert np.all(np.abs(tau) <= limit)
    over = np.abs(g) > 8.0
    assert tau[over] == pytest.approx(8.0 * np.sign(g[over]))


def test_the_current_law_keeps_its_torque_rate():
    """``torque_rate`` (N·m/s) bounds the change per tick, as for every other law."""
    model, fid, rows = six_dof()
    kin, law = current_law(model, fid, rows, torque_rate=1000.0)
    q = Q_COUPLED
    kin.update(q, np.zeros(6))
    law.reset(q, np.zeros(6))
    b = Behaviour.hold(kin.pose.copy(), np.full(4, 2000.0), np.full(4, 20.0))
    first = law.compute(q, np.zeros(6), np.zeros(4), b).copy()
    b.attractor[:3] += 0.05   # a step of tens of N·m
    step = law.compute(q, np.zeros(6), np.zeros(4), b) - first
    assert np.abs(step).max() == pytest.approx(1.0, rel=1e-9)   # 1000 N·m/s x 1 ms


def test_torque_mode_compensates_along_the_sensed_load():
    """friction_mode torque with a sensed load (002 eq. 3.15 with τ + τ_ext): each joint
    is compensated the way the net load would move it, here the environment's push that
    outweighs the spring, not the spring's direction alone."""
    model, fid, rows = six_dof()
    q = np.array([0.1, -0.4, 0.6, 0.2, 0.5, -0.3])
    dq = np.full(6, 0.05)   # moving: the load is taken as the estimate reads it
    F = np.array([2.0, 2.0, 1.5, 1.0, 1.0, 0.5])
    push = np.array([60.0, -60.0, 60.0, -60.0, 60.0, -60.0])
    out = {}
    for name, friction, load in (("spring", F, None), ("load", F, push), ("none", 0 * F, push)):
        kin = Kinematics(model, fid, rows)
        law = REGISTRY["current_impedance"](model, kin, DT, friction, np.full(6, 1e6), friction_mode="torque")
        kin.update(q, dq)
        law.reset(q, dq)
        b = Behaviour.hold(kin.pose + [0.01, -0.01, 0.01, 0.05], np.full(4, 1000.0), np.full(4, 20.0))
        out[name] = law.compute(q, dq, np.zeros(4), b, load)
    spring = out["none"] - pin.computeGeneralizedGravity(model, model.createData(), q)
    assert np.all(np.abs(spring) > 0.01) and np.all(np.abs(spring) < 50.0)
    assert out["spring"] - out["none"] == pytest.approx(F * np.sign(spring), rel=1e-6)
    assert out["load"] - out["none"] == pytest.approx(F * np.sign(push), rel=1e-6)


@pytest.mark.parametrize("feed", [False, True], ids=["kernel", "array_form"])
def test_a_non_finite_load_on_a_moving_joint_reaches_its_command(feed):
    """A NaN in the load estimate (``RobotState.load``) of a joint moving past
    ``load_speed`` becomes that joint's torque direction (002 eq. 3.15 with τ + τ_ext),
    so its command is NaN, for the command guard to fault on (chamfer/guard.py), not a
    finite torque that dropped the reading; the other joints' stay finite. Both forms:
    the kernel, and the array form an acceleration feed-forward takes."""
    model, fid, rows = six_dof()
    q, dq = np.array([0.1, -0.4, 0.6, 0.2, 0.5, -0.3]), np.full(6, 0.05)
    kin = Kinematics(model, fid, rows)
    law = REGISTRY["current_impedance"](model, kin, DT, np.full(6, 0.5), np.full(6, 1e6), friction_mode="blend")
    kin.update(q, dq)
    law.reset(q, dq)
    b = Behaviour.hold(kin.pose.copy(), np.full(4, 1000.0), np.full(4, 20.0))
    if feed:
        b.attractor_acceleration[0] = 0.1
    load = np.full(6, 1.0)
    load[2] = np.nan
    tau = law.compute(q, dq, np.zeros(4), b, load)
    assert np.isnan(tau[2]) and np.isfinite(np.delete(tau, 2)).all()
