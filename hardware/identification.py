"""Identification of the AdeptOne in motor space, as 004 ch. 3 did it.

Every routine talks to an ``AdeptOne`` adapter through its motor-space interface only
(``read_motors``, ``write_motors``, the compensation switch, the pinocchio model for
turning the wrist wrench into motor torques); the plant's true values are never read.
The one piece of apparatus is a *drag rig* (``DragRig``: something that moves the tool
along a motor's path at constant speed while the F/T sensor measures the force it takes),
the role 004's fixtures and JR3 lever arm played in §3.1.

1. ``characterise``: each motor gets constant raw commands c (compensation off), and once
   no power at all (amplifier disabled), while the rig drags it both ways at constant
   speed; torque balance (eqs. 3.1.1–3.1.5)
       p(c) - F sgn(v) - g + tau_env = 0  =>  p(c) = mean_v tau_env(off) - mean_v tau_env(c)
   gives the produced torque p(c) (the power-off run is the zero: a motor's offset shows
   at c = 0, so c = 0 cannot be it); a fit of the actuator model (hardware/actuators.py) to
   the (c, p) pairs gives dead band, scale, offset, saturation.
2. ``friction_gravity``: PD tracking of a constant-velocity sweep in both directions,
   other motors locked, compensation on: F = (tau+ - tau-) / 2, g = (tau+ + tau-) / 2.
3. ``inertia``: PD tracking of w = w0 + wa sin(W t) (eqs. 3.3.2–3.3.5, w0 > wa so friction
   keeps one sign and feeds forward as a constant); the position fit gives the
   acceleration, the torque is regressed on the acceleration and its quadrature
   (eq. 3.3.6) and I = tau_accel / alpha (eq. 3.3.7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .actuators import Actuator, ActuatorSet

# Locking gains per motor (N m/rad, N/m; N m s/rad, N s/m): stiff holds for the others.
KP = np.array([4000.0, 3000.0, 2e5, 40.0])
KD = np.array([300.0, 150.0, 3000.0, 1.5])
_KP, _KD = KP.tolist(), KD.tolist()


@dataclass
class Identified:
    actuators: ActuatorSet | None = None
    friction: np.ndarray = field(default_factory=lambda: np.zeros(4))
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(4))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros(4))
    produced: dict = field(default_factory=dict)   # motor -> (commands, produced)


class DragRig:
    """Simulated rig: a stiff spring-damper from a moving target pose to the tool point,
    applied to the tool's body (below the F/T sensor, so the sensor measures it).

    The target is where the tool would be if only motor k moved by s(t): computed from the
    adapter's own kinematic model, not the plant's. Real hardware would use a fixture and
    a slide; the estimators only see the wrench it causes."""

    def __init__(self, robot, k_lin=3e4, d_lin=3000.0, k_rot=60.0, d_rot=3.0):
        import mujoco

        self.robot = robot
        plant = robot.motors
        self.m, self.d = plant.mj_model, plant.mj_data
        self.site = plant._tool_site
        # Damping acts on the sensor plate's velocity, not the light part's: explicit
        # damping D on the 0.3 kg part below the wrist compliance is unstable at 1 ms
        # once D dt / m > 2, on the 18 kg (reflected) arm it is not.
        self.flange = plant._ft_site
        self.body = int(self.m.site_bodyid[self.site])
        self.k, self.dl, self.kr, self.dr = k_lin, d_lin, k_rot, d_rot
        self._v = np.zeros(6)
        self._mujoco = mujoco
        self.pin_data = robot.model.createData()   # the adapter's model's workspace, reused

    def apply(self, target_q, target_dq):
        """Pull the tool towards the pose of joints ``target_q`` (moving at ``target_dq``)."""
        self.pull(*self.target(target_q, target_dq))

    def target(self, target_q, target_dq):
        """The pose (x, y, z, rz) of joints ``target_q`` and its velocity at ``target_dq``,
        as lists: the rig's path, which the arm's state does not change."""
        p_t = self.robot.kinematics.forward(target_q)
        J = _jacobian(self.robot, target_q, self.pin_data)
        return p_t.tolist(), (J[[0, 1, 2, 5]] @ target_dq).tolist()

    def pull(self, p_t, v_t):
        """Pull the tool towards pose ``p_t`` moving at ``v_t`` (``target``'s lists): the
        spring-damper on plain floats, the same arithmetic as on 3-vectors."""
        d = self.d
        px, py, pz = d.site_xpos[self.site].tolist()
        R = d.site_xmat[self.site]
        rz = math.atan2(R[3], R[0])
        self._mujoco.mj_objectVelocity(self.m, d, self._mujoco.mjtObj.mjOBJ_SITE, self.flange,
                                       self._v, 0)
        _, _, w, vx, vy, vz = self._v.tolist()
        k, dl = self.k, self.dl
        fx = k * (p_t[0] - px) + dl * (v_t[0] - vx)
        fy = k * (p_t[1] - py) + dl * (v_t[1] - vy)
        fz = k * (p_t[2] - pz) + dl * (v_t[2] - vz)
        tz = self.kr * math.remainder(p_t[3] - rz, 2 * math.pi) + self.dr * (v_t[3] - w)
        # the force's moment about the body's centre of mass, (p - com) x f, plus tz
        cx, cy, cz = d.xipos[self.body].tolist()
        rx, ry, rz_ = px - cx, py - cy, pz - cz
        d.xfrc_applied[self.body] = (fx, fy, fz, ry * fz - rz_ * fy, rz_ * fx - rx * fz,
                                     (rx * fy - ry * fx) + tz)

    def release(self):
        self.d.xfrc_applied[self.body] = 0.0


def _jacobian(robot, q, data):
    """The tool's Jacobian at ``q`` (pinocchio's workspace ``data`` of ``robot.model``)."""
    return pin.computeFrameJacobian(robot.model, data, np.asarray(q, float), robot.tool_frame,
                                    pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)


def motor_env_torque(robot, q, wrench, data):
    """The environment's wrench at the tool as motor torques: T^T J^T w (unclipped)."""
    return robot.Tt @ (_jacobian(robot, q, data).T @ wrench)


def _hold(robot, psi_ref, s, k, tau_k):
    """Motor commands (a list): motor k gets tau_k, the others stiff PD to ``psi_ref`` (a
    list), ``KP * (psi_ref - q) - KD * dq`` per motor in plain floats."""
    tau = [kp * (r - q) - kd * v for kp, kd, r, q, v in zip(_KP, _KD, psi_ref, s.q.tolist(), s.dq.tolist())]
    tau[k] = tau_k
    return tau


def _path(robot, rig, k, speed, stroke, psi0):
    """Motor k's drag path, +stroke and back at ``speed`` from ``psi0``: per leg, per tick,
    the motor references and the rig's target (``DragRig.target``). The same for every
    command on motor k, so computed once for all of them."""
    T, dt = robot.T, robot.dt
    leg = int(round(stroke / speed / dt))
    legs = []
    for sign in (+1, -1):
        ticks = []
        for i in range(leg):
            off = stroke * (i / leg if sign > 0 else 1 - i / leg)
            psi_t = psi0.copy()
            psi_t[k] += off
            dpsi_t = np.zeros(4)
            dpsi_t[k] = sign * speed
            ticks.append((psi_t.tolist(), *rig.target(T @ psi_t, T @ dpsi_t)))
        legs.append(ticks)
    return legs


def _drag(robot, rig, k, command, path):
    """Motor k at a constant command while the rig drags it along ``path`` (``_path``).
    Returns the mean motor-k environment torque over the constant-speed part of each leg."""
    T = robot.T
    means = []
    for ticks in path:
        acc = []
        start = len(ticks) // 3
        for i, (psi_t, p_t, v_t) in enumerate(ticks):
            s = robot.read_motors()
            rig.pull(p_t, v_t)
            if i > start:             # past the start-up transient
                q = T @ s.q
                acc.append(motor_env_torque(robot, q, s.wrench, rig.pin_data)[k])
            robot.write_motors(_hold(robot, psi_t, s, k, command))
        means.append(float(np.mean(acc)))
    return means


def characterise(robot, rig, ranges, speeds, strokes, n=6) -> tuple[ActuatorSet, dict]:
    """Produced torque for raw commands on each motor, and the fitted actuator model."""
    robot.compensate = False
    psi0 = robot.read_motors().q.copy()
    produced, models = {}, []
    for k in range(4):
        R = ranges[k]
        cmds = np.concatenate([-R * np.linspace(1, 1 / n, n), [0.0], R * np.linspace(1 / n, 1, n)])
        off = np.ones(4, bool)
        off[k] = False
        robot.set_enabled(off)
        path = _path(robot, rig, k, speeds[k], strokes[k], psi0)
        zero = 0.5 * sum(_drag(robot, rig, k, 0.0, path))
        robot.set_enabled(np.ones(4, bool))
        p = np.array([zero - 0.5 * sum(_drag(robot, rig, k, float(c), path)) for c in cmds])
        produced[k] = (cmds, p)
        models.append(fit_actuator(cmds, p, R))
    rig.release()
    robot.compensate = True
    return ActuatorSet(models), produced


def fit_actuator(c, p, R) -> Actuator:
    """Fit produced = clip(s * deadzone(c, b) + o, +-sat) to (command, produced) pairs.

    Saturation: a plateau of at least two of the largest commands on one side, equal
    within 1 % of the range. Points in the dead band (|p - o| small) and on the plateau
    are left out of the linear fit p = s c + o - s b sgn(c)."""
    c, p = np.asarray(c, float), np.asarray(p, float)
    sat = 0.0
    for side in (+1, -1):
        idx = np.argsort(side * c)[-2:]
        if np.all(side * c[idx] > 0) and abs(p[idx[0]] - p[idx[1]]) < 0.01 * R:
            sat = max(sat, float(np.mean(np.abs(p[idx]))))
    keep = (c != 0)
    if sat:
        keep &= np.abs(p) < sat - 0.01 * R
    o0 = float(p[c == 0][0]) if np.any(c == 0) else 0.0
    keep &= np.abs(p - o0) > 0.02 * R
    A = np.column_stack([c[keep], np.ones(keep.sum()), np.sign(c[keep])])
    (s, o, sb), *_ = np.linalg.lstsq(A, p[keep], rcond=None)
    b = max(-sb / s, 0.0)
    # a dead band below 1 % of the range is noise: the fit then drops the sgn term
    if b < 0.01 * R:
        A = A[:, :2]
        (s, o), *_ = np.linalg.lstsq(A, p[keep], rcond=None)
        b = 0.0
    return Actuator(dead_band=float(b), scale=float(s), offset=float(o), saturation=sat)


def friction_gravity(robot, speeds, strokes) -> tuple[np.ndarray, np.ndarray]:
    """Constant-velocity PD sweeps both ways per motor, the others locked (§3.2)."""
    psi0 = robot.read_motors().q.copy()
    F, g = np.zeros(4), np.zeros(4)
    for k in range(4):
        legs = []
        for sign in (+1, -1):
            n = int(round(strokes[k] / speeds[k] / robot.dt))
            start = robot.read_motors().q[k]
            acc = []
            for i in range(n):
                s = robot.read_motors()
                ref = psi0.copy()
                ref[k] = start + sign * speeds[k] * i * robot.dt
                vref = np.zeros(4)
                vref[k] = sign * speeds[k]
                tau = KP * (ref - s.q) + KD * (vref - s.dq)
                if i > n // 3:
                    acc.append(tau[k])
                robot.write_motors(tau)
            legs.append(float(np.mean(acc)))
        F[k] = 0.5 * (legs[0] - legs[1])
        g[k] = 0.5 * (legs[0] + legs[1])
        _settle(robot, psi0, g, 300)
    return F, g


def _settle(robot, psi_ref, g, n):
    for _ in range(n):
        s = robot.read_motors()
        robot.write_motors(g + KP * (psi_ref - s.q) - KD * s.dq)


def inertia(robot, friction, gravity, freq, w_amp, seconds=2.0) -> np.ndarray:
    """Apparent motor inertia from a small sinusoidal velocity, fitted in phase and
    quadrature (eqs. 3.3.2–3.3.7)."""
    psi0 = robot.read_motors().q.copy()
    I = np.zeros(4)
    dt = robot.dt
    for k in range(4):
        W = 2 * math.pi * freq[k]
        w0 = 1.5 * w_amp[k]        # never reverses: friction keeps one sign
        n = int(round(seconds / dt))
        t_log, th, tq = [], [], []
        theta = psi0[k]
        for i in range(n):
            t = i * dt
            s = robot.read_motors()
            w_des = w0 + w_amp[k] * math.sin(W * t)                       # (3.3.2)
            ref = psi0.copy()
            ref[k] = theta                                                # (3.3.3)
            vref = np.zeros(4)
            vref[k] = w_des
            tau = gravity + KP * (ref - s.q) + KD * (vref - s.dq)         # (3.3.4)
            tau[k] += friction[k] * np.sign(w_des)                        # (3.3.5)
            robot.write_motors(tau)
            theta += w_des * dt
            if t > 0.5:            # past the PD transient
                t_log.append(t)
                th.append(s.q[k])
                tq.append(tau[k] - gravity[k] - friction[k])
        I[k] = fit_inertia(np.array(t_log), np.array(th), np.array(tq), W)
        _settle(robot, robot.read_motors().q.copy(), gravity, 300)
    return I


def fit_inertia(t, theta, tau, W) -> float:
    """theta = a sin + b cos + c0 + c1 t  ->  alpha = -W^2 (a sin + b cos); tau regressed on
    alpha, its quadrature and a constant; I = the in-phase coefficient."""
    s, c = np.sin(W * t), np.cos(W * t)
    A = np.column_stack([s, c, np.ones_like(t), t])
    (a, b, *_), *_ = np.linalg.lstsq(A, theta, rcond=None)
    alpha = -W * W * (a * s + b * c)
    quad = -W * W * (a * c - b * s)
    B = np.column_stack([alpha, quad, np.ones_like(t)])
    (i_acc, *_), *_ = np.linalg.lstsq(B, tau, rcond=None)
    return float(i_acc)


# Experiment settings for the AdeptOne (SI; motor units: rad, m for the nut).
ADEPTONE = dict(
    char_ranges=[20.0, 15.0, 50.0, 4.0],
    char_speeds=[0.1, 0.1, 0.01, 0.5],
    char_strokes=[0.06, 0.06, 0.006, 0.3],
    sweep_speeds=[0.2, 0.2, 0.02, 1.0],
    sweep_strokes=[0.15, 0.15, 0.02, 1.0],
    freq=[5.0, 5.0, 5.0, 8.0],
    w_amp=[0.05, 0.08, 0.005, 0.5],
)


def identify(robot, rig, settings=ADEPTONE) -> Identified:
    out = Identified()
    out.actuators, out.produced = characterise(robot, rig, settings["char_ranges"],
                                               settings["char_speeds"], settings["char_strokes"])
    robot.actuators = out.actuators          # what follows runs through the new compensation
    out.friction, out.gravity = friction_gravity(robot, settings["sweep_speeds"],
                                                 settings["sweep_strokes"])
    out.inertia = inertia(robot, out.friction, out.gravity, settings["freq"], settings["w_amp"])
    return out
