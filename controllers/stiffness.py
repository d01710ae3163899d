"""Active stiffness control (Salisbury; 001 §15.4, eq. 15.5–15.6).

The Cartesian stiffness K of the behaviour becomes the joint stiffness matrix

    K_q = Jᵀ K J     (symmetric, not diagonal; singular where J is)
    τ = K_q (q_d − q) + K_d (q̇_d − q̇) + Jᵀ f_ff + Q,   K_d = Jᵀ B J

around a joint set-point q_d that follows the attractor (closed-loop IK, JointTarget).
On a force axis K is zero and the setpoint is fed forward through Jᵀ (eq. 15.3); the
damper then acts on the absolute velocity. The end point shows the stiffness K to first
order in the displacement.
"""

import numpy as np

from .base import Controller
from .kinematics import JointTarget


class ActiveStiffness(Controller):
    name = "stiffness"
    default_friction_mode = "blend"

    def __init__(self, model, kin, dt, friction, effort_limit, **params):
        super().__init__(model, kin, dt, friction, effort_limit, **params)
        self.target = JointTarget(kin)

    def reset(self, q, dq):
        super().reset(q, dq)
        self.target.reset(q)

    def compute(self, q, dq, wrench, behaviour, load=None):
        kin, b, t = self.kin, behaviour, self.target
        fa = b.force_axis
        # force axes: the set-point follows the robot (no spring), no target velocity
        t.track(np.where(fa, kin.pose, b.attractor), np.where(fa, 0.0, b.attractor_velocity))
        J = kin.J
        K = np.where(fa, 0.0, b.stiffness)
        JtK = J.T * K
        tau = (JtK @ J) @ (t.q - q)
        if self.friction_mode != "none":  # in the direction of the spring torque alone
            tau += self.friction_compensation(tau, dq)
        tau += (J.T * b.damping) @ (J @ (t.dq - dq))
        tau += J.T @ np.where(fa, b.force, 0.0)
        tau += self.gravity(q)
        return self.clip(tau)
    cite = "001 eq. 15.5-15.6"
