"""Checking the estimators against simulated arms whose truth they never see.

The arms are drawn by ``adeptone_plant.ArmTruth``; ``plant_truth`` reads back what
identification should find, in the same motor-space terms. Only validation code calls it.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .adeptone_plant import MOTORS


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
