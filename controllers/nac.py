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

import numpy as np
import pinocchio as pin

from .base import Controller
from .kinematics import Kinematics


class NAC(Controller):
    name = "nac"

    def __init__(self, model, kin, dt, friction, effort_limit, *,
                 springs: str = "model", servo_bandwidth: float = 8.0,
                 servo_damping: float = 1.0, friction_velocity: float = 0.01,
                 max_model_lead: float = 0.05, **params):
        super().__init__(model, kin, dt, friction, effort_limit, **params)
        if springs not in ("model", "robot"):
            raise ValueError("springs must be 'model' (eq. 4.5) or 'robot' (eq. 4.1)")
        self.springs = springs
        self.model_kin = Kinematics(model, kin.fid, tuple(kin.rows), kin.frame)
        self.servo_bandwidth = servo_bandwidth
        self.servo_damping = servo_damping
        # Coulomb feed-forward F·sign(ω_model), smoothed below friction_velocity (rad/s, m/s)
        self._inv_friction_velocity = 1.0 / friction_velocity
        self.max_model_lead = max_model_lead  # rad (m): the model may not run off the robot
        self.q_model = np.zeros(model.nq)
        self.dq_model = np.zeros(model.nv)
        self.kp = self.kv = None

    def reset(self, q, dq):
        self.q_model[:] = q
        self.dq_model[:] = dq
        # Joint servo gains from the model's inertia at the start: each joint a critically
        # damped second-order loop at servo_bandwidth (Hz). Stiff, as NAC requires.
        H = pin.crba(self.model, self.data, q)
        w = 2.0 * np.pi * self.servo_bandwidth
        h = np.diag(H)
        self.kp = h * w * w
        self.kv = 2.0 * self.servo_damping * h * w

    @property
    def model_pose(self):
        return self.model_kin.pose

    def compute(self, q, dq, wrench, behaviour):
        mk = self.model_kin
        mk.update(self.q_model, self.dq_model)
        at = mk if self.springs == "model" else self.kin
        f_vir = behaviour.virtual_force(at.pose, at.velocity)

        # Model dynamics (4.2)-(4.3), integrated semi-implicitly (velocity first).
        Minv = pin.computeMinverse(self.model, self.data, self.q_model)
        self.dq_model += Minv @ (mk.J.T @ (f_vir + wrench)) * self.dt
        self.q_model += self.dq_model * self.dt
        # Anti wind-up: a robot held back (a jam, a saturated motor) must not let the
        # model run away, or it would lunge when released.
        lead = self.q_model - q
        if lead.max() > self.max_model_lead or lead.min() < -self.max_model_lead:
            self.q_model[:] = q + np.clip(lead, -self.max_model_lead, self.max_model_lead)
            lead = self.q_model - q

        # Robot servo (4.4).
        tau = self.kp * lead
        tau += self.kv * (self.dq_model - dq)
        tau += self.kin.J.T @ f_vir
        tau += self.friction * np.tanh(self.dq_model * self._inv_friction_velocity)
        tau += self.gravity(q)
        return self.clip(tau)
