"""Implicit force control (stiffness control with damping; 004 eq. 5.1, §4.3).

The virtual spring-dampers act between the attractor and the *robot* and are applied
straight to the motors through Jᵀ, with gravity fed forward:

    τ = Jᵀ f_vir(x_robot, v_robot) + τ_gravity

No model and no friction compensation: joint friction shows up as position error and
force error, which is what 004 compares NAC against. It is eq. 15.9 of 001 (impedance.py)
with friction compensation off by default.
"""

from .impedance import CartesianImpedance


class ImplicitForce(CartesianImpedance):
    name = "implicit"
    default_friction_mode = "none"
    cite = "004 §4.3"
    aliases = ("ifc",)  # 004 writes IFC for implicit force control
