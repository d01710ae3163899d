"""What the false-contact tests of the holed plates share: a part (a free body) posed
over a plate's boxes, and the contacts MuJoCo's collision finds there: the deepest at a
given convex-collision tolerance (``opt.ccd_tolerance``), or each with its normal."""

import mujoco
import numpy as np


def posed(boxes, add_part, qpos):
    """The plate's boxes in the world and a free body ``part`` built by ``add_part(spec,
    body)``, at ``qpos`` (its free joint's position and quaternion): (model, data)."""
    spec = mujoco.MjSpec()
    plate = spec.worldbody.add_body(name="plate")
    for i, b in enumerate(boxes):
        plate.add_geom(name=f"box{i}", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(b.half),
                       pos=list(b.centre), quat=b.quat)
    part = spec.worldbody.add_body(name="peg")
    part.add_freejoint()
    add_part(spec, part)
    m = spec.compile()
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    return m, d


def deepest_contact(boxes, peg_radius: float, peg_half_length: float, qpos):
    """A function of the tolerance: the most negative contact distance (m) with a peg (a
    cylinder) at ``qpos`` over ``boxes``."""
    m, d = posed(boxes, lambda spec, peg: peg.add_geom(
        type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[peg_radius, peg_half_length, 0]), qpos)

    def deepest(tolerance: float) -> float:
        m.opt.ccd_tolerance = tolerance
        mujoco.mj_forward(m, d)
        return min(d.contact[i].dist for i in range(d.ncon))

    deepest.default = m.opt.ccd_tolerance   # MuJoCo's own
    return deepest


def contacts(boxes, add_part, qpos):
    """Each contact of the posed part with the boxes: (its normal's z, whether its point
    lies inside another of the boxes, so on a face the plate does not have)."""
    m, d = posed(boxes, add_part, qpos)
    mujoco.mj_forward(m, d)
    plate = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "plate")
    out = []
    for c in d.contact[:d.ncon]:
        box = c.geom1 if m.geom_bodyid[c.geom1] == plate else c.geom2
        buried = any(np.all(np.abs(d.geom_xmat[g].reshape(3, 3).T @ (c.pos - d.geom_xpos[g]))
                            < m.geom_size[g] - 1e-6)
                     for g in range(m.ngeom) if m.geom_bodyid[g] == plate and g != box)
        out.append((abs(float(c.frame[2])), buried))
    return out
