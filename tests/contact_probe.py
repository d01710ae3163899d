"""What the false-contact tests of the holed plates share: a peg (a free cylinder) posed
over a plate's boxes, and the deepest contact MuJoCo's collision finds there at a given
convex-collision tolerance (``opt.ccd_tolerance``)."""

import mujoco


def deepest_contact(boxes, peg_radius: float, peg_half_length: float, qpos):
    """A function of the tolerance: the most negative contact distance (m) with the peg
    at ``qpos`` (its free joint's position and quaternion) over ``boxes``."""
    spec = mujoco.MjSpec()
    plate = spec.worldbody.add_body(name="plate")
    for b in boxes:
        plate.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=list(b.half), pos=list(b.centre), quat=b.quat)
    peg = spec.worldbody.add_body(name="peg")
    peg.add_freejoint()
    peg.add_geom(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[peg_radius, peg_half_length, 0])
    m = spec.compile()
    d = mujoco.MjData(m)
    d.qpos[:] = qpos

    def deepest(tolerance: float) -> float:
        m.opt.ccd_tolerance = tolerance
        mujoco.mj_forward(m, d)
        return min(d.contact[i].dist for i in range(d.ncon))

    deepest.default = m.opt.ccd_tolerance   # MuJoCo's own
    return deepest
