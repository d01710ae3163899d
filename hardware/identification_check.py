"""Checking the estimators against simulated plants whose truth they never see.

``perturb_plant`` draws a new hidden plant around 004's values (friction, reflected
inertia, moving mass, actuator faults); ``plant_truth`` reads back what identification
should find, in the same motor-space terms. Only validation code calls these.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .adeptone_plant import MOTORS


def perturb_plant(m: mujoco.MjModel, rng: np.random.Generator, spread: float = 0.15) -> None:
    """Scale the plant's hidden parameters in place by U(1 - spread, 1 + spread)."""
    u = lambda n=None: rng.uniform(1 - spread, 1 + spread, n)  # noqa: E731
    m.dof_frictionloss[[0, 1, 3]] *= u(3)
    m.tendon_frictionloss[0] *= u()
    m.dof_armature[:3] *= u(3)
    quill = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "quill")
    m.body_mass[quill] *= u()
    for name in MOTORS:
        i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_NUMERIC, f"fault_{name}")
        adr = int(m.numeric_adr[i])
        b, s, o, sat = m.numeric_data[adr:adr + 4]
        m.numeric_data[adr:adr + 4] = (b * u(), s * u(), o * u(), sat * u())


def plant_truth(plant) -> dict:
    """What the plant really is, at its current pose, in motor space."""
    m, d = plant.mj_model, plant.mj_data
    mujoco.mj_forward(m, d)
    T = np.linalg.inv(plant.motor_from_joint)             # q = T psi, the true coupling
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    n = plant.n
    from .adeptone_plant import plant_faults

    return {"friction": np.array([m.dof_frictionloss[0], m.dof_frictionloss[1],
                                  m.tendon_frictionloss[0], m.dof_frictionloss[3]]),
            "gravity": T.T @ d.qfrc_bias[:n],
            "inertia": np.diag(T.T @ M[:n, :n] @ T).copy(),
            "actuators": plant_faults(m).actuators}
