"""Natural admittance control (Newman; 004 §4.1–4.2).

An ideal robot model — identified inertias, no friction, no gravity, no Coriolis — is
simulated in the loop. It is driven by the virtual spring-damper forces of the behaviour
plus the sensed environment force:

    τ_model = Jᵀ (f_vir + f_env)              (4.2)
    α_model = H⁻¹ τ_model                     (4.3)

and the real robot tracks it under stiff joint PD with the virtual force, friction and
gravity fed forward:

    τ = Kp (θ_model − θ) + Kv (ω_model − ω) + Jᵀ f_vir + τ_friction + τ_gravity   (4.4)

In the *adapted* form (eq. 4.5, the default) the springs connect the attractor to the
model, not to the robot, so poor tracking under Coulomb friction cannot drag the model
off a steady attractor; the model stays responsive to sensed force. ``springs="robot"``
gives the original eq. 4.1.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from chamfer.jit import arrays, kernel

from .base import Controller, Param
from .scara_kinematics import ScaraTaskKinematics, task_kinematics


class NAC(Controller):
    name = "nac"
    cite = "004 eq. 4.1-4.5"
    params = {
        "springs": Param("choice", "model", "springs from the attractor to the model (eq. 4.5) or the robot (eq. 4.1)",
                         ("model", "robot")),
        "servo_bandwidth": Param("frequency", 8.0, "joint servo to the model: each joint a critically "
                                 "damped loop at this bandwidth (eq. 4.4)"),
        "servo_damping": Param("number", 1.0, "the joint servo's damping ratio"),
        "friction_velocity": Param("number", 0.01, "the Coulomb feed-forward's smoothing velocity (rad/s, m/s)"),
        "max_model_lead": Param("number", 0.05, "how far the model may lead the robot (rad, m): anti wind-up"),
        "exact_model_lead": Param("number", 5e-3, "model lead (rad, m) beyond which its kinematics are "
                                  "evaluated exactly, not to first order"),
    }

    def __init__(self, model, kin, dt, friction, effort_limit, *,
                 springs: str = "model", servo_bandwidth: float = 8.0,
                 servo_damping: float = 1.0, friction_velocity: float = 0.01,
                 max_model_lead: float = 0.05, exact_model_lead: float = 5e-3, **params):
        super().__init__(model, kin, dt, friction, effort_limit, **params)
        if springs not in ("model", "robot"):
            raise ValueError("springs must be 'model' (eq. 4.5) or 'robot' (eq. 4.1)")
        self.springs = springs
        self.model_kin = task_kinematics(model, kin.fid, tuple(kin.rows), kin.frame)
        self.servo_bandwidth = servo_bandwidth
        self.servo_damping = servo_damping
        # Coulomb feed-forward F·sign(ω_model), smoothed below friction_velocity (rad/s, m/s)
        self._inv_friction_velocity = 1.0 / friction_velocity
        self.max_model_lead = max_model_lead  # rad (m): the model may not run off the robot
        self.exact_model_lead = exact_model_lead  # rad (m): see _model_kinematics
        # the model's q and dq, and (a SCARA's kernel) its task pose: rows of one array
        self._st = np.zeros((3, model.nv))
        self.q_model, self.dq_model = self._st[0], self._st[1]
        self._model_pose = [0.0] * len(kin.rows)
        self.kp = self.kv = None
        # a SCARA in closed form on both sides (the robot's kinematics and the model's):
        # the law as one kernel over four named joints (``nac_step``; chamfer/jit.py)
        self._scara = (isinstance(kin, ScaraTaskKinematics) and isinstance(self.model_kin, ScaraTaskKinematics)
                       and self._gravity_values is not None)
        if self._scara:
            self._step = STEP.resolve()
            self._compiled = STEP.compiled
            self._par = [dt, self._inv_friction_velocity, max_model_lead, exact_model_lead,
                         1.0 if springs == "model" else 0.0]
            self._geo = self.model_kin.geometry + inertia_values(model)
            self._out = [0.0] * 4
            if self._compiled:
                self._par, self._geo, self._out = np.array(self._par), np.array(self._geo), np.zeros(4)
                # the robot's kinematics as the kernel reads them: its block (J, pose,
                # velocity), which it rewrites in place at each update (ScaraTaskKinematics)

    def reset(self, q, dq):
        self.q_model[:] = q
        self.dq_model[:] = dq
        self._model_pose = self.kin.pose.copy()
        if self._scara:
            self._st[2] = self._model_pose
        # Joint servo gains from the model's inertia at the start: each joint a critically
        # damped second-order loop at servo_bandwidth (Hz). Stiff, as NAC requires.
        H = pin.crba(self.model, self.data, q)
        w = 2.0 * np.pi * self.servo_bandwidth
        h = np.diag(H)
        self.kp = h * w * w
        self.kv = 2.0 * self.servo_damping * h * w
        self._kp, self._kv = self.kp.tolist(), self.kv.tolist()
        self._friction, self._limit = self.friction.tolist(), self.effort_limit.tolist()
        if self._scara:
            self._jp = [self._kp, self._kv, self._friction, self._gravity_values, self._limit]
            if self._compiled:
                self._jp = np.array(self._jp)

    @property
    def model_pose(self):
        return self._st[2].copy() if self._scara else np.array(self._model_pose)

    def _model_kinematics(self, lead: list, dq_model: list):
        """Task pose and velocity (as lists) of the model, and the kinematics whose
        Jacobian is the model's (``lead`` = q_model - q).

        The robot tracks the model under stiff PD (on the default task the model leads by
        0.8 mrad median, 2 mrad at most), so the model's kinematics follow from the robot's
        (computed this tick anyway) to first order: pose_m = pose + J (q_m - q),
        v_m = J dq_m, J_m = J. What that neglects is O(|q_m - q|^2 * arm length): 2e-5 m
        at the 5 mrad default of exact_model_lead, 0.04 N through a 2000 N/m spring.
        Beyond it (a jam, a saturated motor) they are evaluated exactly. Saves a second
        evaluation of the kinematics per tick.
        """
        kin = self.kin
        if max(lead) > self.exact_model_lead or -min(lead) > self.exact_model_lead:
            self._model_follows()
            mk = self.model_kin
            return mk.pose_values, mk.velocity_values, mk
        return [p + d for p, d in zip(kin.pose_values, kin.J_dot(lead))], kin.J_dot(dq_model), kin

    def compute(self, q, dq, wrench, b, load=None):
        """On a SCARA by ``nac_step`` (arrays to numba's compilation, lists to Python's);
        again with the model's own kinematics when it leads the robot by more than
        exact_model_lead (``_model_kinematics``). Any other arm: ``_compute_general``."""
        if not self._scara:
            return self._compute_general(q, dq, wrench, b)
        kin, out = self.kin, self._out
        if self._compiled:
            K = kin.block
            att, attv, stiff, damp, force, mask = (b.attractor, b.attractor_velocity, b.stiffness, b.damping,
                                                   b.force, b.force_axis)
            st, par, jp, geo = self._st, self._par, self._jp, self._geo
            # the call written out (no argument tuple): it runs every tick
            if self._step(q, dq, wrench, K, att, attv, stiff, damp, force, mask, K, False, st, par, jp, geo, out):
                self._model_follows()
                self._step(q, dq, wrench, K, att, attv, stiff, damp, force, mask, self.model_kin.block, True,
                           st, par, jp, geo, out)
            out = out.copy()
            return out if self._max_step is None else self.clip(out)
        K = [*kin.J_values, kin.pose_values, kin.velocity_values]   # the block, as lists
        args = [q.tolist(), dq.tolist(), wrench.tolist(), K, b.attractor.tolist(), b.attractor_velocity.tolist(),
                b.stiffness.tolist(), b.damping.tolist(), b.force.tolist(), b.force_axis.tolist()]
        st = self._st.tolist()
        if self._step(*args, K, False, st, self._par, self._jp, self._geo, out):
            self._model_follows()
            mk = self.model_kin
            self._step(*args, [*mk.J_values, mk.pose_values, mk.velocity_values], True, st, self._par, self._jp,
                       self._geo, out)
        self._st[:] = st
        out = np.array(out)
        return out if self._max_step is None else self.clip(out)

    def _model_follows(self) -> None:
        """The model's own kinematics at its state."""
        mk = self.model_kin
        # rz is kept continuous against the last pose it computed: seed it with the
        # robot's, or a model evaluated rarely reads a turn of 200° as -160°
        mk.follow(self.kin)
        mk.update(self.q_model, self.dq_model)

    def _compute_general(self, q, dq, wrench, behaviour):
        """``compute`` on any arm."""
        # In plain floats over lists wherever the arithmetic is elementwise (a handful of
        # joints, where each numpy call costs more than its arithmetic); the Jacobian's
        # products are the kinematics' own (closed form on a SCARA), the model's inverse
        # mass matrix pinocchio's.
        dt, qv, kin = self.dt, q.tolist(), self.kin
        qm, dqm = self.q_model.tolist(), self.dq_model.tolist()
        lead = [a - b for a, b in zip(qm, qv)]
        pose_m, vel_m, mk = self._model_kinematics(lead, dqm)
        self._model_pose = pose_m
        if self.springs == "model":
            f_vir = behaviour.virtual_force_values(pose_m, vel_m)
        else:
            f_vir = behaviour.virtual_force_values(kin.pose_values, kin.velocity_values)

        # Model dynamics (4.2)-(4.3), integrated semi-implicitly (velocity first).
        Minv = pin.computeMinverse(self.model, self.data, self.q_model)
        acc = Minv.dot(mk.JT_dot([f + w for f, w in zip(f_vir, wrench.tolist())])).tolist()
        dqm = [v + a * dt for v, a in zip(dqm, acc)]
        qm = [x + v * dt for x, v in zip(qm, dqm)]
        # Anti wind-up: a robot held back (a jam, a saturated motor) must not let the
        # model run away, or it would lunge when released.
        lead = [a - b for a, b in zip(qm, qv)]
        m = self.max_model_lead
        if max(lead) > m or min(lead) < -m:
            qm = [b + (m if x > m else -m if x < -m else x) for x, b in zip(lead, qv)]
            lead = [a - b for a, b in zip(qm, qv)]
        self.q_model[:] = qm
        self.dq_model[:] = dqm

        # Robot servo (4.4): Coulomb feed-forward F tanh(w_model / friction_velocity)
        ff = kin.JT_dot(f_vir)
        inv = self._inv_friction_velocity
        g = self.gravity_values(q)
        fric = np.tanh(self.dq_model * inv).tolist()
        tau = [kp * x + kv * (w - v) + f + fr * th + gk
               for kp, x, kv, w, v, f, fr, th, gk in zip(
                   self._kp, lead, self._kv, dqm, dq.tolist(), ff, self._friction, fric, g)]
        if self._max_step is not None:
            return self.clip(np.array(tau))
        return np.array([lim if t > lim else -lim if t < -lim else t
                         for t, lim in zip(tau, self._limit)])


def inertia_values(model) -> list:
    """``scara_accel``'s inertias from the pinocchio model: per body (joints 1-4) its
    mass, centre of mass (its joint's frame) and moment about the vertical through it,
    then each joint's armature."""
    out = []
    for I in model.inertias[1:]:
        out += [I.mass, *I.lever.tolist(), float(I.inertia[2, 2])]
    return out + np.asarray(model.armature, float).tolist()


def scara_accel(q2, q4, geo, e1, e2, e3, e4):
    """H⁻¹ τ (eq. 4.3) of a SCARA at elbow angle ``q2`` and wrist angle ``q4`` for joint
    torques ``e1..e4`` (004 ch. 2: j1, j2, j4 turn about z, j3 strokes; every axis
    vertical). H in closed form, in joint 1's frame (it does not depend on q1 or q3):
    for turning joints i, j, H_ij = Σ_k m_k (c_k − o_i)·(c_k − o_j) + Izz_k over the
    bodies k at or beyond both (horizontal components), H_33 the mass the stroke carries,
    the stroke uncoupled from the turns, each joint's armature on the diagonal; then
    the turns' 3 x 3 system by its cofactors. ``geo``: scara_pose's (joint placements),
    then per body its mass, centre of mass (three numbers, its joint's frame) and Izz,
    then the armatures."""
    c2, s2, c4, s4 = math.cos(q2), math.sin(q2), math.cos(q4), math.sin(q4)
    cc, ss = c2 * c4 - s2 * s4, s2 * c4 + c2 * s4            # Rz(q2) Rz(q4)
    o2x, o2y = geo[3], geo[4]                                  # j2's axis (o1 the origin)
    o3x, o3y = o2x + (c2 * geo[6] - s2 * geo[7]), o2y + (s2 * geo[6] + c2 * geo[7])
    o4x, o4y = o3x + (c2 * geo[9] - s2 * geo[10]), o3y + (s2 * geo[9] + c2 * geo[10])
    b = 18    # the bodies' inertia: mass, centre of mass x, y, z, Izz
    k1, a1x, a1y, i1 = geo[b], geo[b + 1], geo[b + 2], geo[b + 4]
    k2, i2 = geo[b + 5], geo[b + 9]
    a2x, a2y = o2x + (c2 * geo[b + 6] - s2 * geo[b + 7]), o2y + (s2 * geo[b + 6] + c2 * geo[b + 7])
    k3, i3 = geo[b + 10], geo[b + 14]
    a3x, a3y = o3x + (c2 * geo[b + 11] - s2 * geo[b + 12]), o3y + (s2 * geo[b + 11] + c2 * geo[b + 12])
    k4, i4 = geo[b + 15], geo[b + 19]
    a4x, a4y = o4x + (cc * geo[b + 16] - ss * geo[b + 17]), o4y + (ss * geo[b + 16] + cc * geo[b + 17])
    u4x, u4y, v4x, v4y, w4x, w4y = a4x, a4y, a4x - o2x, a4y - o2y, a4x - o4x, a4y - o4y
    u3x, u3y, v3x, v3y = a3x, a3y, a3x - o2x, a3y - o2y
    u2x, u2y, v2x, v2y = a2x, a2y, a2x - o2x, a2y - o2y
    r = b + 20  # the armatures
    h44 = k4 * (w4x * w4x + w4y * w4y) + i4 + geo[r + 3]
    h24 = k4 * (v4x * w4x + v4y * w4y) + i4
    h14 = k4 * (u4x * w4x + u4y * w4y) + i4
    h22 = (k2 * (v2x * v2x + v2y * v2y) + i2) + (k3 * (v3x * v3x + v3y * v3y) + i3) + (k4 * (v4x * v4x + v4y * v4y) + i4)
    h22 = h22 + geo[r + 1]
    h12 = ((k2 * (u2x * v2x + u2y * v2y) + i2) + (k3 * (u3x * v3x + u3y * v3y) + i3)
           + (k4 * (u4x * v4x + u4y * v4y) + i4))
    h11 = ((k1 * (a1x * a1x + a1y * a1y) + i1) + (k2 * (u2x * u2x + u2y * u2y) + i2)
           + (k3 * (u3x * u3x + u3y * u3y) + i3) + (k4 * (u4x * u4x + u4y * u4y) + i4)) + geo[r]
    h33 = (k3 + k4) + geo[r + 2]
    A, B, C = h22 * h44 - h24 * h24, h14 * h24 - h12 * h44, h12 * h24 - h22 * h14
    D, E, F = h11 * h44 - h14 * h14, h12 * h14 - h11 * h24, h11 * h22 - h12 * h12
    det = h11 * A + h12 * B + h14 * C
    return ((A * e1 + B * e2 + C * e4) / det, (B * e1 + D * e2 + E * e4) / det, e3 / h33,
            (C * e1 + E * e2 + F * e4) / det)


def nac_step(q, dq, wrench, K, att, attv, stiff, damp, force, mask, mK, exact, st, par, jp, geo, out):
    """One tick of NAC on a SCARA (``NAC.compute``, eqs. 4.2-4.5) in plain floats, over
    its four joints and task axes x, y, z, rz: the torques into ``out``, the model
    (``st``: its q, dq and task pose) advanced. ``K``: the robot's kinematics' block (J's
    rows, the pose, the velocity; ``ScaraTaskKinematics.block``); ``mK`` the model's when
    ``exact``, else ignored (the model's follow from the robot's to first order). Returns True, having done
    nothing, when the model leads the robot by more than exact_model_lead and its own
    kinematics were not given. ``par``: dt, 1 / friction_velocity, max_model_lead,
    exact_model_lead, the springs on the model (1) or the robot (0); ``jp``'s rows, per
    joint: Kp, Kv, F, g, the effort limit; ``geo``: ``scara_accel``'s."""
    dt, inv, m, e = par[0], par[1], par[2], par[3]
    J, pose, vel, mJ, mpose, mvel = K, K[4], K[5], mK, mK[4], mK[5]
    q1, q2, q3, q4 = q[0], q[1], q[2], q[3]
    qm, wm = st[0], st[1]
    m1, m2, m3, m4 = qm[0], qm[1], qm[2], qm[3]
    w1, w2, w3, w4 = wm[0], wm[1], wm[2], wm[3]
    l1, l2, l3, l4 = m1 - q1, m2 - q2, m3 - q3, m4 - q4
    if max(l1, l2, l3, l4) > e or -min(l1, l2, l3, l4) > e:
        if not exact:
            return True
        p1, p2, p3, p4 = mpose[0], mpose[1], mpose[2], mpose[3]
        v1, v2, v3, v4 = mvel[0], mvel[1], mvel[2], mvel[3]
        x1, x2, x4, y1, y2, y4 = mJ[0][0], mJ[0][1], mJ[0][3], mJ[1][0], mJ[1][1], mJ[1][3]
    else:
        # to first order from the robot's: pose + J lead, J dq_model (J_dot's order)
        x1, x2, x4, y1, y2, y4 = J[0][0], J[0][1], J[0][3], J[1][0], J[1][1], J[1][3]
        p1 = pose[0] + (x1 * l1 + (x2 * l2 + x4 * l4))
        p2 = pose[1] + (y1 * l1 + (y2 * l2 + y4 * l4))
        p3, p4 = pose[2] + l3, pose[3] + (l1 + (l2 + l4))
        v1, v2 = x1 * w1 + (x2 * w2 + x4 * w4), y1 * w1 + (y2 * w2 + y4 * w4)
        v3, v4 = w3, w1 + (w2 + w4)
    mp = st[2]
    mp[0], mp[1], mp[2], mp[3] = p1, p2, p3, p4
    if par[4] == 0.0:  # eq. 4.1: the springs on the robot
        p1, p2, p3, p4 = pose[0], pose[1], pose[2], pose[3]
        v1, v2, v3, v4 = vel[0], vel[1], vel[2], vel[3]
    # f_vir (eq. 4.1/4.5): spring-damper to the attractor, or on a force axis the
    # setpoint with the damper on the velocity (Behaviour.virtual_force_values)
    g1 = force[0] - damp[0] * v1 if mask[0] else stiff[0] * (att[0] - p1) + damp[0] * (attv[0] - v1)
    g2 = force[1] - damp[1] * v2 if mask[1] else stiff[1] * (att[1] - p2) + damp[1] * (attv[1] - v2)
    g3 = force[2] - damp[2] * v3 if mask[2] else stiff[2] * (att[2] - p3) + damp[2] * (attv[2] - v3)
    g4 = force[3] - damp[3] * v4 if mask[3] else stiff[3] * (att[3] - p4) + damp[3] * (attv[3] - v4)
    # model dynamics (4.2)-(4.3): tau_model = J_m^T (f_vir + f_env), alpha = H^-1 tau_model,
    # integrated semi-implicitly (velocity first)
    e1, e2, e3, e4 = g1 + wrench[0], g2 + wrench[1], g3 + wrench[2], g4 + wrench[3]
    c1, c2, c3, c4 = scara_accel(m2, m4, geo, x1 * e1 + (y1 * e2 + e4), x2 * e1 + (y2 * e2 + e4), e3,
                                 x4 * e1 + (y4 * e2 + e4))
    w1, w2, w3, w4 = w1 + c1 * dt, w2 + c2 * dt, w3 + c3 * dt, w4 + c4 * dt
    m1, m2, m3, m4 = m1 + w1 * dt, m2 + w2 * dt, m3 + w3 * dt, m4 + w4 * dt
    # anti wind-up: the model may lead the robot by max_model_lead at most
    l1, l2, l3, l4 = m1 - q1, m2 - q2, m3 - q3, m4 - q4
    if max(l1, l2, l3, l4) > m or min(l1, l2, l3, l4) < -m:
        n = -m
        m1 = q1 + (m if l1 > m else n if l1 < n else l1)
        m2 = q2 + (m if l2 > m else n if l2 < n else l2)
        m3 = q3 + (m if l3 > m else n if l3 < n else l3)
        m4 = q4 + (m if l4 > m else n if l4 < n else l4)
        l1, l2, l3, l4 = m1 - q1, m2 - q2, m3 - q3, m4 - q4
    qm[0], qm[1], qm[2], qm[3] = m1, m2, m3, m4
    wm[0], wm[1], wm[2], wm[3] = w1, w2, w3, w4
    # robot servo (4.4): tau = Kp lead + Kv (w_model - w) + J^T f_vir + F tanh(w_model / v_f) + g,
    # clipped to the effort limits (NaN stays NaN, for the command guard)
    jx, jy, kp, kv, fr, gr, lim = J[0], J[1], jp[0], jp[1], jp[2], jp[3], jp[4]
    t = kp[0] * l1 + kv[0] * (w1 - dq[0]) + (jx[0] * g1 + (jy[0] * g2 + g4)) + fr[0] * math.tanh(w1 * inv) + gr[0]
    out[0] = lim[0] if t > lim[0] else -lim[0] if t < -lim[0] else t
    t = kp[1] * l2 + kv[1] * (w2 - dq[1]) + (jx[1] * g1 + (jy[1] * g2 + g4)) + fr[1] * math.tanh(w2 * inv) + gr[1]
    out[1] = lim[1] if t > lim[1] else -lim[1] if t < -lim[1] else t
    t = kp[2] * l3 + kv[2] * (w3 - dq[2]) + g3 + fr[2] * math.tanh(w3 * inv) + gr[2]
    out[2] = lim[2] if t > lim[2] else -lim[2] if t < -lim[2] else t
    t = kp[3] * l4 + kv[3] * (w4 - dq[3]) + (jx[3] * g1 + (jy[3] * g2 + g4)) + fr[3] * math.tanh(w4 * inv) + gr[3]
    out[3] = lim[3] if t > lim[3] else -lim[3] if t < -lim[3] else t
    return False


STEP = kernel(nac_step, helpers=(scara_accel,), signature=lambda t: t.boolean(*arrays(t, "r1 r1 r1 r2 r1 r1 r1 r1 r1 b1 r2"),
                                                      t.boolean, *arrays(t, "w2 r1 r2 r1 w1")))
