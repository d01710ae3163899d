"""Implicit force control (stiffness control with damping; 004 eq. 5.1, §4.3).

The virtual spring-dampers act between the attractor and the *robot* and are applied
straight to the motors through Jᵀ, with gravity fed forward:

    τ = Jᵀ f_vir(x_robot, v_robot) + τ_gravity

No model and no friction compensation: joint friction shows up as position error and
force error, which is what 004 compares NAC against.
"""

from .base import Controller


class ImplicitForce(Controller):
    name = "implicit"

    def compute(self, q, dq, wrench, behaviour):
        f_vir = behaviour.virtual_force(self.kin.pose, self.kin.velocity)
        tau = self.kin.J.T @ f_vir + self.gravity(q)
        return self.clip(tau)
