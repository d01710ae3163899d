"""Kinova in current mode (002 ch. 3-4): the hidden plant, the adapter's
currents, the wrench estimated from currents, and peg-in-hole on this arm."""

import mujoco
import numpy as np
import pytest

from chamfer.controllers import REGISTRY, Behaviour, Kinematics, TaskFrame
from chamfer.hardware import ROBOTS
from chamfer.hardware.kinova import load_calibration
from chamfer.hardware.kinova_plant import TABLE_FRICTION, TABLE_RATIO, ArmTruth, KinovaPlant
from chamfer.scenes import build_scene
from chamfer.scenes.base import robot_path

ORIGIN = (0.55, 0.25, 0.40)
START = (0.55, 0.25, 0.45, 0.0)


def test_truth_differs_from_nominal_like_002():
    a, b = ArmTruth.draw(1), ArmTruth.draw(2)
    assert not np.allclose(a.ratio, b.ratio)
    for t in (a, b):
        rel = t.ratio / TABLE_RATIO
        assert np.all(np.abs(rel - 1) < 0.09) and np.any(np.abs(rel - 1) > 0.005)
        assert np.all((t.friction > 0.79 * TABLE_FRICTION) & (t.friction < 1.21 * TABLE_FRICTION))
        mm = np.abs(np.concatenate(list(t.com_offset.values()))) * 1e3
        assert mm.max() < 45 and np.sort(mm)[-6] > 3  # six coordinates, 002 Table 6.1 sizes
        # same-size actuators share their ratio (002 §2.4) to 0.1 %
        assert abs(t.ratio[0] / t.ratio[2] - 1) < 0.005 and abs(t.ratio[5] / t.ratio[3] - 1) < 0.005


def test_plant_torque_is_current_over_true_ratio_and_reports_noisy_current():
    m = mujoco.MjModel.from_xml_path(str(robot_path("kinova_gen3_lite")))
    truth = ArmTruth.draw(3, noise=0.05)
    plant = KinovaPlant(m, np.zeros(6), truth, tool_site="tool_frame")
    plant.start()
    c = np.array([0.5, -0.2, 0.3, 0.1, -0.1, 0.05])
    plant.write(c)
    assert plant.sim._ctrl == pytest.approx(c / truth.ratio)
    plant.write(np.full(6, 100.0))  # far beyond the effort limits: clipped
    assert plant.sim._ctrl == pytest.approx(plant.limit)
    reads = np.array([plant.read().current for _ in range(400)])
    assert reads.mean(axis=0) == pytest.approx(np.full(6, 100.0), abs=0.02)
    assert reads.std(axis=0) == pytest.approx(np.full(6, 0.05), rel=0.2)
    assert np.array_equal(plant.read().dq, plant.sim._qvel)  # velocities exact by default
    truth.velocity_noise = 0.003
    dq = np.array([plant.read().dq - plant.sim._qvel for _ in range(400)])
    assert dq.std(axis=0) == pytest.approx(np.full(6, 0.003), rel=0.2)
    # joint friction is the truth's, as torque
    assert m.dof_frictionloss == pytest.approx(truth.friction_torque)
    plant.stop()
    plant.stop()  # idempotent


def test_the_plants_noise_is_its_generators_draws_in_order_a_batch_at_a_time():
    """The noise is drawn NOISE_BATCH ticks at once: the same numbers, bit for bit, as
    one draw of six per reading, also when the truth starts drawing velocity noise
    in the middle of a batch, and across a batch's end."""
    from chamfer.hardware.kinova_plant import NOISE_BATCH

    m = mujoco.MjModel.from_xml_path(str(robot_path("kinova_gen3_lite")))
    truth = ArmTruth.draw(3, noise=0.05)
    plant = KinovaPlant(m, np.zeros(6), truth, seed=7, tool_site="tool_frame")
    plant.write(np.array([0.5, -0.2, 0.3, 0.1, -0.1, 0.05]))
    rng = np.random.default_rng([80, 7])
    current = plant._current
    for k in range(NOISE_BATCH + 120):
        if k == 100:
            truth.velocity_noise = 0.003
        fb = plant.read()
        assert fb.current.tobytes() == (current + rng.normal(0.0, truth.noise, 6)).tobytes()
        dq = plant.sim._qvel.copy()
        if truth.velocity_noise > 0:
            dq += rng.normal(0.0, truth.velocity_noise, 6)
        assert fb.dq.tobytes() == dq.tobytes()


@pytest.fixture(scope="module")
def held_arm():
    scene = build_scene("peg_in_hole", {}, 1, ORIGIN)
    robot = ROBOTS["kinova"](scene, START)
    kin = Kinematics(robot.model, robot.tool_frame, robot.axis_rows, TaskFrame(ORIGIN))
    ctrl = REGISTRY["current_impedance"](robot.model, kin, robot.dt, robot.friction, robot.effort_limit)
    s = robot.read()
    kin.update(s.q, s.dq)
    ctrl.reset(s.q, s.dq)
    return robot, kin, ctrl


def _push_at_tip(d, peg, tip, f):
    """A force ``f`` at the peg's tip: xfrc_applied acts at the body's COM, so add the
    moment (r x f written out: numpy's cross costs more than a tick of the law here)."""
    r, f = (d.site_xpos[tip] - d.xipos[peg]).tolist(), f.tolist()
    d.xfrc_applied[peg, :3] = f
    d.xfrc_applied[peg, 3:] = (r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0])


def _circle(pose, radius, w, dt, ticks):
    """The attractor's x-y, velocity and acceleration on a circle of ``radius`` at ``w``
    rad/s through ``pose``, one row a tick (computed once, not per tick)."""
    a = w * np.arange(ticks) * dt
    c, s = np.cos(a), np.sin(a)
    return (pose[:2] + radius * np.stack([c - 1, s], axis=1), radius * w * np.stack([-s, c], axis=1),
            -radius * w * w * np.stack([c, s], axis=1))


def _hold(robot, kin, ctrl, ticks, pose, push=None, circle=0.0):
    """Hold the tool at ``pose`` (or circle it there, radius ``circle``, 1 rad/s)."""
    m, d = robot.mj_model, robot.mj_data
    peg = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "peg")
    tip = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")
    b = Behaviour.hold(pose, [2000, 2000, 2000, 20], [300, 300, 300, 2])
    xy, vxy, _ = _circle(pose, circle, 1.0, robot.dt, ticks)
    est, tru = [], []
    for k in range(ticks):
        b.attractor[:2] = xy[k]
        b.attractor_velocity[:2] = vxy[k]
        s = robot.read()
        kin.update(s.q, s.dq)
        if push is not None:
            _push_at_tip(d, peg, tip, push)
        robot.write(ctrl.compute(s.q, s.dq, s.wrench[[0, 1, 2, 5]], b))
        est.append(s.wrench)
        tru.append(robot.arm.true_wrench())
    d.xfrc_applied[:] = 0
    return np.array(est), np.array(tru)


def test_adapter_currents_are_calibrated_ratio_times_torque(held_arm):
    robot, kin, ctrl = held_arm
    cal = load_calibration()
    tau = np.array([0.1, 2.0, 1.0, 0.2, 0.1, 0.05])
    robot.write(tau)
    assert robot.arm._current == pytest.approx(cal["ratio"] * tau)
    assert robot.friction == pytest.approx(cal["friction"] / cal["ratio"])


def test_wrench_from_currents_at_rest_and_under_a_known_push(held_arm):
    robot, kin, ctrl = held_arm
    pose = kin.pose.copy()
    est, tru = _hold(robot, kin, ctrl, 600, pose)
    assert np.abs(tru[-100:, :3]).max() < 0.5             # nothing touches the peg
    assert np.abs(est[-100:, :3].mean(axis=0)).max() < 2.0  # and the estimate says so
    # A known push while the tool circles (joints moving: friction is -F sign(dq), known
    # up to its calibration). At rest the friction is anywhere in [-F, F] and the
    # estimate can only be the least force consistent with the currents.
    push = np.array([4.0, -3.0, -12.0])
    est, tru = _hold(robot, kin, ctrl, 2500, pose, push, circle=0.02)
    got = est[500:, :3].mean(axis=0)
    assert got == pytest.approx(push, abs=2.0)
    assert np.linalg.norm(got - push) < 0.15 * np.linalg.norm(push)
    assert np.linalg.norm(tru[500:, :3].mean(axis=0) - push) < 0.5  # the push is what we think
    # and at the tool point, where it acts: no moment there (the push's r x f at the COM
    # with its sign wrong reads 0.18-0.24 N·m)
    assert np.abs(tru[500:, 3:].mean(axis=0)).max() < 0.02


def test_peg_in_hole_accepts_on_the_kinova():
    from chamfer.automata import load_task
    from chamfer.run import Run

    task = load_task("tasks/peg_in_hole.yaml")
    result = Run(task, seed=2, robot="kinova").execute()
    assert result.outcome == "accept", result.events
    assert result.visited[:2] == ["approach", "search"] and result.visited[-1] == "accept"
    assert result.controller == "current_impedance"
    assert result.peak_force < 80


def _soft_stiffness_under_push(push, friction_load, K=40.0, ticks=4000):
    """Commanded K / measured: the tool circles (30 mm, 2 rad/s, so the joints move and
    the observer sees the load) on a 40 N/m spring while a known push comes on."""
    scene = build_scene("peg_in_hole", {}, 1, ORIGIN)
    robot = ROBOTS["kinova"](scene, START)
    kin = Kinematics(robot.model, robot.tool_frame, robot.axis_rows, TaskFrame(ORIGIN))
    ctrl = REGISTRY["current_impedance"](robot.model, kin, robot.dt, robot.friction, robot.effort_limit,
                                         friction_load=friction_load)
    s = robot.read()
    kin.update(s.q, s.dq)
    ctrl.reset(s.q, s.dq)
    m, d = robot.mj_model, robot.mj_data
    peg = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "peg")
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")
    pose = kin.pose.copy()
    b = Behaviour.hold(pose, [K, K, K, 2.0], [3, 3, 3, 0.05])
    push = np.asarray(push, float)
    u = push / np.linalg.norm(push)
    xy, vxy, axy = _circle(pose, 0.03, 2.0, robot.dt, ticks)
    ramp = np.minimum(np.arange(ticks) / 1000, 1.0)[:, None] * push
    deflection = []
    for k in range(ticks):
        b.attractor[:2] = xy[k]
        b.attractor_velocity[:2] = vxy[k]
        b.attractor_acceleration[:2] = axy[k]
        s = robot.read()
        kin.update(s.q, s.dq)
        _push_at_tip(d, peg, site, ramp[k])
        robot.write(ctrl.compute(s.q, s.dq, s.wrench[[0, 1, 2, 5]], b, s.load))
        if k > 1500:
            deflection.append((kin.pose[:3] - b.attractor[:3]) @ u)
    robot.close()
    return np.linalg.norm(push) / K / np.mean(deflection)


def test_soft_impedance_gives_the_commanded_stiffness_under_a_load():
    """002's experiment 2 in small (bench/kinova_experiment2.py is the full one): with
    friction compensated along the net load the arm yields K; along the law's torque
    alone stiction holds it near the attractor, here ~1.8 x stiffer."""
    for push in ([1.2, 0, 0], [0, 0, 1.2]):
        assert _soft_stiffness_under_push(push, True) == pytest.approx(1.0, abs=0.1)
    assert _soft_stiffness_under_push([1.2, 0, 0], False) > 1.4


def test_law_limits_gains_to_what_the_1khz_loop_keeps_stable(held_arm):
    """An AdeptOne-sized rz damping on the Kinova's light wrist roll would diverge: the
    law limits every direction, and their coupling, to dt rho(A D) <= 2 kappa."""
    robot, kin, ctrl = held_arm
    s = robot.read()
    kin.update(s.q, s.dq)
    import pinocchio as pin

    J6 = pin.computeFrameJacobian(robot.model, ctrl.data, s.q, kin.fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    Jc = np.vstack([kin.J, J6[[3, 4]]])
    A = Jc @ pin.computeMinverse(robot.model, ctrl.data, s.q) @ Jc.T
    b = Behaviour.hold(kin.pose, [2000, 2000, 2000, 20], [300, 300, 1500, 2])
    k, d = ctrl._gains(A, b)
    rho = np.abs(np.linalg.eigvals(A @ np.diag(d))).max()
    assert rho * robot.dt <= 2 * ctrl.kappa + 1e-9
    assert d[3] < 0.2 < 2   # the yaw damping is the one cut hardest
    assert k[0] == 2000 and k[4] == ctrl.kh  # stiffness within its limits is left alone


def test_the_fused_friction_pass_is_the_held_load_then_the_blend(held_arm):
    """The law's one pass over held load, net-load direction and blend (``_blend_kept``)
    gives, bit for bit, gravity + friction_values(τ, q̇, held_load_values(load, q̇)),
    and holds the same loads after it."""
    _, _, ctrl = held_arm
    rng = np.random.default_rng(5)
    for _ in range(200):
        g, tau, load = (rng.normal(0.0, 1.0, 6).tolist() for _ in range(3))
        dq = (rng.normal(0.0, 0.02, 6) * rng.integers(0, 2, 6)).tolist()  # some joints at rest
        before = list(ctrl._load)
        fused = ctrl._blend_kept(g, tau, dq, load)
        after, ctrl._load = ctrl._load, before
        fc = ctrl.friction_values(tau, dq, ctrl.held_load_values(np.array(load), np.array(dq)))
        assert np.array(fused).tobytes() == np.array([a + c for a, c in zip(g, fc)]).tobytes()
        assert after == ctrl._load


def test_a_kortex_link_builds_the_real_arm_behind_the_same_adapter():
    """--link kortex://IP swaps the simulated arm for hardware/kinova_kortex.py; without
    kortex_api that is the backend's one-line install message, and a wrong link is named."""
    import importlib.util

    from chamfer.hardware.kinova import make_kinova

    scene = build_scene("peg_in_hole", {}, 1, ORIGIN)
    with pytest.raises(ValueError, match="expected kortex://"):
        make_kinova(scene, START, link="udp://127.0.0.1:5")
    if importlib.util.find_spec("kortex_api") is None:
        with pytest.raises(RuntimeError, match="kortex_api"):
            make_kinova(scene, START, link="kortex://192.0.2.1")
