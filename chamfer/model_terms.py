"""The terms of a robot's pinocchio model that several phases of one tick read at the
same joint state (the tool's placement and Jacobian, g(q), M⁻¹(q), the generalized
momentum M q̇ and Cᵀ(q, q̇) q̇), taken once per state.

It sits below both the hardware adapters and the controllers (neither may import the
other), so an adapter's observer and a controller's law can share one instance.

A serial chain of revolute joints about their own x, y or z axes (the Kinova Gen3 Lite)
has every term from one plain-float kernel (``chain_terms``, chamfer/jit.py), computed
in world axes from the joint axes zₖ, origins pₖ, the links' centres of mass cᵢ and
world inertias Iᵢ:

    J6 column k    (zₖ × (p_tool − pₖ), zₖ)          (LOCAL_WORLD_ALIGNED)
    g_k            −g⃗ · (zₖ × Σ_{i≥k} mᵢ (cᵢ − pₖ))  (∂V/∂qₖ)
    M              Σᵢ mᵢ Jᵥᵢᵀ Jᵥᵢ + Jωᵢᵀ Iᵢ Jωᵢ + armature,  Jᵥᵢ column k = zₖ × (cᵢ − pₖ)
    (M q̇)_k        zₖ · Lₖ + armature_k q̇ₖ
    (Cᵀ q̇)_k       (v_{o,k} × zₖ) · Pₖ + (ω_{k−1} × zₖ) · Lₖ      (= ∂T/∂qₖ)

with Pₖ and Lₖ the linear momentum of the links from k on and their angular momentum
about pₖ, v_{o,k} the velocity of joint k's origin and ω_{k−1} its parent's angular
velocity. The last line is the kinetic energy's gradient: turning joint k turns the
links beyond it, their own joints' motion with them, against the parent's motion, so
∂T/∂qₖ is that relative twist against their momentum; for any C with Ṁ = C + Cᵀ
(pinocchio's), ∂T/∂q = Ṁ q̇ − C q̇ = Cᵀ q̇, which is what the momentum observer needs
(hardware/kinova_wrench.py). M⁻¹ is the inverse of M's Cholesky factor, squared. The
kernel replaces five pinocchio calls a tick (the Jacobian, g, RNEA, the Coriolis matrix,
M⁻¹), each with its own pass over the chain; its numbers agree with pinocchio's within
1e-12 (tests/test_model_terms.py), not to the bit. Any other model takes pinocchio's
calls.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from chamfer.jit import arrays, kernel

_AXES = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}
GEO = 27    # a joint's row of the geometry: placement R (9), p (3), mass, lever (3), Ic (9), armature, axis
SCRATCH = 39   # a link's row of the scratch: R (9), p, z, c (3 each), Iw (9), ω, v_o, m v_c, Iw ω (3 each)


def chain_geometry(model: pin.Model, tool_frame: int):
    """(geometry, tool) for ``chain_terms``, or None when the model is not a serial chain
    of 1-DOF revolute joints about a coordinate axis of their own frames."""
    n = model.nv
    if model.nq != n or n == 0 or model.njoints != n + 1:
        return None
    if list(model.parents)[1:] != list(range(n)):
        return None
    geo = np.zeros((n, GEO))
    for i in range(1, n + 1):
        axis = _AXES.get(model.joints[i].shortname())
        if axis is None:
            return None
        M, Y = model.jointPlacements[i], model.inertias[i]
        geo[i - 1] = [*M.rotation.reshape(-1), *M.translation, Y.mass, *Y.lever, *Y.inertia.reshape(-1),
                      model.armature[i - 1], axis]
    f = model.frames[tool_frame]
    if f.parentJoint < 1:
        return None
    tool = np.array([*f.placement.rotation.reshape(-1), *f.placement.translation, f.parentJoint - 1,
                     *model.gravity.linear])
    return geo, tool


class ModelTerms:
    """The tool's placement and Jacobian, g(q), M⁻¹(q) and the momentum terms of one
    model, computed once per joint state and read by every phase that needs them at
    that state: on the Kinova the momentum observer (in the adapter's read), the
    kinematics and the current law all take them at the same q. The state is recognised
    by its bytes. Returned arrays are overwritten at the next state: read them, never
    write. ``rotation`` and ``translation`` are the tool frame's placement (world) at the
    last Jacobian's q, arrays that follow every update."""

    def __init__(self, model: pin.Model, tool_frame: int):
        self.model = model
        self.data = model.createData()
        self.fid = tool_frame
        self.rotation, self.translation = np.eye(3), np.zeros(3)
        self._q = self._v = None    # the bytes of the last q (kinematics, g, M⁻¹) and q̇ (momentum)
        self._level = 0
        self._J = self._g = self._Minv = self._p = self._ctq = None
        chain = chain_geometry(model, tool_frame)
        self.chain = chain is not None
        if not self.chain:
            self._placement = self.data.oMf[tool_frame]
            self._gq = self._mq = None
            return
        n = model.nv
        self._step = TERMS.resolve()
        self._compiled = TERMS.compiled
        geo = np.zeros((n + 1, GEO))
        geo[:n], geo[n, :16] = chain
        shapes = ((n + 13, max(n, 3)), (n, SCRATCH + 6 * n))
        if self._compiled:
            self._geo = geo
            self._out, self._s = (np.zeros(sh) for sh in shapes)
            self._views(self._out)
        else:
            self._geo = geo.tolist()
            self._out, self._s = (np.zeros(sh).tolist() for sh in shapes)

    def _views(self, out: np.ndarray) -> None:
        n = self.model.nv
        self._J, self._g, self._p, self._ctq = out[:6, :n], out[6, :n], out[7, :n], out[8, :n]
        self._Minv = out[9:9 + n, :n]
        self.rotation, self.translation = out[9 + n:12 + n, :3], out[12 + n, :3]

    def _run(self, q, dq, level: int) -> None:
        """The kernel at q (and q̇ from ``level`` 2): 0 the placement, J6 and g; 1 also
        M⁻¹; 2 also the momentum terms."""
        if self._compiled:
            self._step(q, dq, self._geo, self._out, self._s, level)
            return
        self._step(q.tolist(), dq.tolist(), self._geo, self._out, self._s, level)
        self._views(np.array(self._out))   # new arrays: the last ones may still be read

    def _at(self, q, dq=None, level: int = 0) -> None:
        key = q.tobytes()
        if dq is not None:
            vkey = dq.tobytes()
            if key == self._q and vkey == self._v and self._level >= 2:
                return
            self._run(q, dq, 2)
            self._q, self._v, self._level = key, vkey, 2
        elif key != self._q or self._level < level:
            self._run(q, q, level)      # q̇ unread below level 2
            self._q, self._v, self._level = key, None, level

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """The tool frame's spatial Jacobian at q (world axes, LOCAL_WORLD_ALIGNED); it
        also places the frame (``rotation``, ``translation``)."""
        if self.chain:
            if q.tobytes() != self._q:   # ``_at``'s test at level 0, without its call
                self._at(q)
            return self._J
        key = q.tobytes()
        if key != self._q:
            self._J = pin.computeFrameJacobian(self.model, self.data, q, self.fid,
                                               pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            pl = self._placement
            self.rotation, self.translation = pl.rotation, pl.translation
            self._q = key
        return self._J

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """g(q), the generalized gravity."""
        if self.chain:
            if q.tobytes() != self._q:
                self._at(q)
            return self._g
        key = q.tobytes()
        if key != self._gq:
            self._g = pin.computeGeneralizedGravity(self.model, self.data, q)
            self._gq = key
        return self._g

    def minverse(self, q: np.ndarray) -> np.ndarray:
        """M⁻¹(q)."""
        if self.chain:
            if q.tobytes() != self._q or self._level < 1:
                self._at(q, None, 1)
            return self._Minv
        key = q.tobytes()
        if key != self._mq:
            self._Minv = pin.computeMinverse(self.model, self.data, q)
            self._mq = key
        return self._Minv

    def momentum(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M(q) q̇, Cᵀ(q, q̇) q̇): the generalized momentum and the kinetic energy's
        gradient (the module doc)."""
        if self.chain:
            self._at(q, dq)
            return self._p, self._ctq
        # RNEA (q, 0, q̇) = M q̇ + g, cheaper than assembling M
        h = pin.rnea(self.model, self.data, q, np.zeros(len(dq)), dq)
        C = pin.computeCoriolisMatrix(self.model, self.data, q, dq)
        return h - self.gravity(q), C.T.dot(dq)

    def observed(self, q: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, ...]:
        """(M(q) q̇, Cᵀ(q, q̇) q̇, g(q), J(q)): what the momentum observer reads at one
        state, for a chain from the one call ``momentum`` makes."""
        if self.chain:
            self._at(q, dq)
            return self._p, self._ctq, self._g, self._J
        p, ctq = self.momentum(q, dq)
        return p, ctq, self.gravity(q), self.jacobian(q)


def chain_terms(q, dq, geo, out, s, level):
    """The module doc's terms of a serial chain of n joints in plain floats, into the
    rows of ``out``: the tool's Jacobian J6 (0-5), g, M q̇ and Cᵀ q̇ (6-8; the last two
    from ``level`` 2), M⁻¹ (9 to 8 + n, from ``level`` 1), the tool's rotation (the first
    three columns of the next three rows) and position (the row after). ``geo``: a row
    per joint (``chain_geometry``), then the tool frame's placement in its joint's frame
    (R, p), that joint's index, gravity. ``s``, scratch: a row per link, its first
    SCRATCH columns the link's terms, then the COMs' Jacobians (3n), M, its Cholesky
    factor L and L⁻¹ (n each). A non-finite q gives NaN throughout, never an error.
    (One array in, one out: each array argument costs its unboxing, 0.14 µs.)"""
    n = len(q)
    tool, rr, rp = geo[n], 9 + n, 12 + n
    oV = SCRATCH
    oM, oL, oX = oV + 3 * n, oV + 4 * n, oV + 5 * n
    for i in range(n):                 # placements: oMi = oMparent · jointPlacement · rot(q_i)
        gi = geo[i]
        si = s[i]
        for a in range(3):
            for b in range(3):
                if i == 0:
                    x = gi[3 * a + b]
                else:
                    sp = s[i - 1]
                    x = 0.0
                    for k in range(3):
                        x += sp[3 * a + k] * gi[3 * k + b]
                si[3 * a + b] = x      # A = Rparent · Rplacement, for now
        for a in range(3):
            if i == 0:
                x = gi[9 + a]
            else:
                sp = s[i - 1]
                x = sp[9 + a]
                for k in range(3):
                    x += sp[3 * a + k] * gi[9 + k]
            si[9 + a] = x
        t = q[i]
        if t - t == 0.0:
            c, sn = math.cos(t), math.sin(t)
        else:
            c = sn = math.nan
        w = int(gi[26])
        u, v = (w + 1) % 3, (w + 2) % 3
        for a in range(3):             # about the joint's axis w: columns u, v turn, w stays
            xu, xv = si[3 * a + u], si[3 * a + v]
            si[3 * a + u] = c * xu + sn * xv
            si[3 * a + v] = c * xv - sn * xu
            si[12 + a] = si[3 * a + w]  # z_i, the joint's axis (world)
        for a in range(3):             # c_i = p_i + R_i lever
            x = si[9 + a]
            for k in range(3):
                x += si[3 * a + k] * gi[13 + k]
            si[15 + a] = x
        for a in range(3):             # Iw = R Ic Rᵀ
            for b in range(3):
                x = 0.0
                for k in range(3):
                    y = 0.0
                    for m in range(3):
                        y += gi[16 + 3 * k + m] * si[3 * b + m]
                    x += si[3 * a + k] * y
                si[18 + 3 * a + b] = x
    nt = int(tool[12])
    st = s[nt]
    for a in range(3):                 # the tool frame
        for b in range(3):
            x = 0.0
            for k in range(3):
                x += st[3 * a + k] * tool[3 * k + b]
            out[rr + a][b] = x
        x = st[9 + a]
        for k in range(3):
            x += st[3 * a + k] * tool[9 + k]
        out[rp][a] = x
    for k in range(n):                 # J6, and g from the links' mass beyond each joint
        sk = s[k]
        zx, zy, zz = sk[12], sk[13], sk[14]
        if k <= nt:
            dx, dy, dz = out[rp][0] - sk[9], out[rp][1] - sk[10], out[rp][2] - sk[11]
            out[0][k], out[1][k], out[2][k] = zy * dz - zz * dy, zz * dx - zx * dz, zx * dy - zy * dx
            out[3][k], out[4][k], out[5][k] = zx, zy, zz
        else:
            for a in range(6):
                out[a][k] = 0.0
        mx = my = mz = 0.0
        for i in range(k, n):
            mi = geo[i][12]
            mx += mi * (s[i][15] - sk[9])
            my += mi * (s[i][16] - sk[10])
            mz += mi * (s[i][17] - sk[11])
        out[6][k] = -(tool[13] * (zy * mz - zz * my) + tool[14] * (zz * mx - zx * mz)
                      + tool[15] * (zx * my - zy * mx))
    if level < 1:
        return
    for i in range(n):                 # V: column k of link i's COM Jacobian, zₖ × (cᵢ − pₖ)
        si = s[i]
        for k in range(i + 1):
            sk = s[k]
            zx, zy, zz = sk[12], sk[13], sk[14]
            dx, dy, dz = si[15] - sk[9], si[16] - sk[10], si[17] - sk[11]
            si[oV + 3 * k], si[oV + 3 * k + 1], si[oV + 3 * k + 2] = zy * dz - zz * dy, zz * dx - zx * dz, zx * dy - zy * dx
    for k in range(n):                 # M, upper triangle then mirrored
        sk = s[k]
        for j in range(k, n):
            sj = s[j]
            x = 0.0
            for i in range(j, n):
                si = s[i]
                y = 0.0
                for a in range(3):
                    z = 0.0
                    for b in range(3):
                        z += si[18 + 3 * a + b] * sj[12 + b]
                    y += sk[12 + a] * z
                x += geo[i][12] * (si[oV + 3 * k] * si[oV + 3 * j] + si[oV + 3 * k + 1] * si[oV + 3 * j + 1]
                                   + si[oV + 3 * k + 2] * si[oV + 3 * j + 2]) + y
            if j == k:
                x += geo[k][25]
            s[k][oM + j] = x
            s[j][oM + k] = x
    ok = True
    for j in range(n):                 # M = L Lᵀ
        x = s[j][oM + j]
        for k in range(j):
            x -= s[j][oL + k] * s[j][oL + k]
        if not x > 0.0:
            ok = False
            break
        d = math.sqrt(x)
        s[j][oL + j] = d
        for i in range(j + 1, n):
            x = s[i][oM + j]
            for k in range(j):
                x -= s[i][oL + k] * s[j][oL + k]
            s[i][oL + j] = x / d
    if ok:
        for j in range(n):             # X = L⁻¹ (lower), then M⁻¹ = Xᵀ X
            s[j][oX + j] = 1.0 / s[j][oL + j]
            for i in range(j + 1, n):
                x = 0.0
                for k in range(j, i):
                    x += s[i][oL + k] * s[k][oX + j]
                s[i][oX + j] = -x / s[i][oL + i]
        for i in range(n):
            for j in range(i, n):
                x = 0.0
                for k in range(j, n):
                    x += s[k][oX + i] * s[k][oX + j]
                out[9 + i][j] = x
                out[9 + j][i] = x
    else:                              # not positive definite (a non-finite q): no inverse
        for i in range(n):
            for j in range(n):
                out[9 + i][j] = math.nan
    if level < 2:
        return
    for i in range(n):                 # ω_i, the velocity of joint i's origin, m v_c, Iw ω
        si = s[i]
        z = dq[i]
        for a in range(3):
            si[27 + a] = (s[i - 1][27 + a] if i > 0 else 0.0) + si[12 + a] * z
        if i == 0:
            si[30], si[31], si[32] = 0.0, 0.0, 0.0
        else:
            sp = s[i - 1]
            wx, wy, wz = sp[27], sp[28], sp[29]
            dx, dy, dz = si[9] - sp[9], si[10] - sp[10], si[11] - sp[11]
            si[30] = sp[30] + (wy * dz - wz * dy)
            si[31] = sp[31] + (wz * dx - wx * dz)
            si[32] = sp[32] + (wx * dy - wy * dx)
        wx, wy, wz = si[27], si[28], si[29]
        dx, dy, dz = si[15] - si[9], si[16] - si[10], si[17] - si[11]
        mi = geo[i][12]
        si[33] = mi * (si[30] + (wy * dz - wz * dy))
        si[34] = mi * (si[31] + (wz * dx - wx * dz))
        si[35] = mi * (si[32] + (wx * dy - wy * dx))
        for a in range(3):
            si[36 + a] = si[18 + 3 * a] * wx + si[18 + 3 * a + 1] * wy + si[18 + 3 * a + 2] * wz
    for k in range(n):                 # P_k, L_k (about p_k) of the links from k on
        sk = s[k]
        px = py = pz = lx = ly = lz = 0.0
        for i in range(k, n):
            si = s[i]
            fx, fy, fz = si[33], si[34], si[35]
            dx, dy, dz = si[15] - sk[9], si[16] - sk[10], si[17] - sk[11]
            px += fx
            py += fy
            pz += fz
            lx += (dy * fz - dz * fy) + si[36]
            ly += (dz * fx - dx * fz) + si[37]
            lz += (dx * fy - dy * fx) + si[38]
        zx, zy, zz = sk[12], sk[13], sk[14]
        out[7][k] = (zx * lx + zy * ly + zz * lz) + geo[k][25] * dq[k]
        if k == 0:                     # a fixed base: its first joint's origin and parent at rest
            out[8][k] = 0.0
        else:
            sp = s[k - 1]
            vx, vy, vz = sk[30], sk[31], sk[32]
            wx, wy, wz = sp[27], sp[28], sp[29]
            out[8][k] = (((vy * zz - vz * zy) * px + (vz * zx - vx * zz) * py + (vx * zy - vy * zx) * pz)
                         + ((wy * zz - wz * zy) * lx + (wz * zx - wx * zz) * ly + (wx * zy - wy * zx) * lz))


TERMS = kernel(chain_terms, signature=lambda t: t.void(*arrays(t, "r1 r1 r2 w2 w2"), t.int64))
