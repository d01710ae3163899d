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

from math import tanh

import numpy as np
import pinocchio as pin

from .base import Controller, Param
from .scara_kinematics import task_kinematics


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
        self.q_model = np.zeros(model.nq)
        self.dq_model = np.zeros(model.nv)
        self._model_pose = np.zeros(len(kin.rows))
        self.kp = self.kv = None

    def reset(self, q, dq):
        self.q_model[:] = q
        self.dq_model[:] = dq
        self._model_pose = self.kin.pose.copy()
        # Joint servo gains from the model's inertia at the start: each joint a critically
        # damped second-order loop at servo_bandwidth (Hz). Stiff, as NAC requires.
        H = pin.crba(self.model, self.data, q)
        w = 2.0 * np.pi * self.servo_bandwidth
        h = np.diag(H)
        self.kp = h * w * w
        self.kv = 2.0 * self.servo_damping * h * w
        self._kp, self._kv = self.kp.tolist(), self.kv.tolist()
        self._friction, self._limit = self.friction.tolist(), self.effort_limit.tolist()

    @property
    def model_pose(self):
        return np.array(self._model_pose)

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
            mk = self.model_kin
            # rz is kept continuous against the last pose it computed: seed it with the
            # robot's, or a model evaluated rarely reads a turn of 200° as -160°
            mk.follow(kin)
            mk.update(self.q_model, self.dq_model)
            return mk.pose_values, mk.velocity_values, mk
        return [p + d for p, d in zip(kin.pose_values, kin.J_dot(lead))], kin.J_dot(dq_model), kin

    def compute(self, q, dq, wrench, behaviour, load=None):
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
        self.q_model = np.array(qm)  # new arrays: cheaper than writing the old ones in place
        self.dq_model = np.array(dqm)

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
