"""The tool's task-frame kinematics of a SCARA in closed form, in plain floats.

A SCARA's joints all turn about, or slide along, the vertical (004 ch. 2: the AdeptOne's
j1, j2 and j4 turn about z, j3 strokes the quill), so its forward kinematics and
Jacobian are a few sines and cosines:

    o1 = t1,  o2 = o1 + Rz(q1) t2,  o3 = o2 + R12 (t3 + (0, 0, q3)),  o4 = o3 + R12 t4
    p  = o4 + R124 t_tool,  R12 = Rz(q1) Rz(q2),  R124 = R12 Rz(q4),  rz = atan2 of R124
    J[:, k] = (z x (p - o_k), z) for a turning joint, (z, 0) for the stroke

with t_k the joint placements of the pinocchio model and t_tool the tool frame's, in
pinocchio's own order of operations (its products with exact zeros and ones left out),
so the numbers are pinocchio's to the bit. The run loop evaluates this once a tick, and
under NAC the model's too now and then: one pinocchio call and four small numpy products
cost more than the arithmetic. It is a kernel (chamfer/jit.py, ``scara_pose``), which
NAC's kernel also calls for its model. Pinocchio stays the reference
(tests/test_controllers_scara_kinematics.py) and the fallback for any other arm
(``Kinematics``).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from chamfer.jit import arrays, kernel

from .kinematics import Kinematics, TaskFrame

_SCARA = ("JointModelRZ", "JointModelRZ", "JointModelPZ", "JointModelRZ")
_TASK_ROWS = [0, 1, 2, 5]  # x, y, z, rz


def is_scara(model: pin.Model, tool_frame: int, rows, frame: TaskFrame | None = None) -> bool:
    """The closed form applies: joints j1..j4 turn, turn, stroke, turn about z in a
    serial chain, every joint placement and the tool frame's unrotated, the task axes
    x, y, z, rz and the task frame not turned (a turned one would take numpy's products
    of the rotation, whose rounding the closed form does not repeat)."""
    if model.nq != 4 or model.nv != 4 or list(rows) != _TASK_ROWS:
        return False
    if frame is not None and frame.yaw != 0.0:
        return False
    if tuple(j.shortname() for j in model.joints[1:]) != _SCARA or list(model.parents[1:]) != [0, 1, 2, 3]:
        return False
    f = model.frames[tool_frame]
    eye = np.eye(3).tolist()
    return (f.parentJoint == 4 and f.placement.rotation.tolist() == eye
            and all(p.rotation.tolist() == eye for p in model.jointPlacements[1:]))


def scara_pose(q, dq, geo, rz_last, K):
    """The tool's task pose, velocity and Jacobian rows x and y at ``q``, ``dq`` into
    ``K``, the kinematics' block (rows: J's four, the pose, the velocity;
    ``ScaraTaskKinematics.block``): ``K[4]``, ``K[5]``, ``K[0]`` and ``K[1]`` (J's z and rz
    rows are constant), ``rz`` continuous with ``rz_last``. ``geo``: the joint placements t1..t4, the tool frame's
    and the task frame's origin, three numbers each (``ScaraTaskKinematics``).

    pinocchio's own operations in its order (oMi = oMi-1 * placement * joint), the
    products with its exact zeros and ones left out: the same numbers to the bit."""
    J, pose, vel = K, K[4], K[5]
    q1, q2, q3, q4 = q[0], q[1], q[2], q[3]
    d1, d2, d3, d4 = dq[0], dq[1], dq[2], dq[3]
    p1x, p1y, p1z, ax, ay, az = geo[0], geo[1], geo[2], geo[3], geo[4], geo[5]
    bx, by, bz, cx, cy, cz = geo[6], geo[7], geo[8], geo[9], geo[10], geo[11]
    tx, ty, tz = geo[12], geo[13], geo[14]
    c1, s1, c2, s2, c4, s4 = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2), math.cos(q4), math.sin(q4)
    p2x, p2y = p1x + (c1 * ax - s1 * ay), p1y + (s1 * ax + c1 * ay)    # j2's axis
    r00, r01 = c1 * c2 - s1 * s2, c1 * -s2 - s1 * c2                    # Rz(q1) Rz(q2)
    r10, r11 = s1 * c2 + c1 * s2, s1 * -s2 + c1 * c2
    p3x, p3y = p2x + (r00 * bx + r01 * by), p2y + (r10 * bx + r11 * by)  # the stroke's
    p4x, p4y = p3x + (r00 * cx + r01 * cy), p3y + (r10 * cx + r11 * cy)  # j4's axis
    R00, R01 = r00 * c4 + r01 * s4, r00 * -s4 + r01 * c4                # ... Rz(q4)
    R10, R11 = r10 * c4 + r11 * s4, r10 * -s4 + r11 * c4
    px, py = p4x + (R00 * tx + R01 * ty), p4y + (R10 * tx + R11 * ty)  # the tool point
    pz = (((p1z + az) + (bz + q3)) + cz) + tz  # the stroke's q3 in its placement
    # x and y rows: z x (p - o_k) for the turning joints (the stroke moves only z)
    jx, jy = J[0], J[1]
    jx[0], jx[1], jx[2], jx[3] = p1y - py, p2y - py, 0.0, p4y - py
    jy[0], jy[1], jy[2], jy[3] = px - p1x, px - p2x, 0.0, px - p4x
    # rz continuous through ±180°: the turn nearest the last pose (Kinematics.update)
    a = math.atan2(R10, R00)
    pose[0], pose[1], pose[2] = px - geo[15], py - geo[16], pz - geo[17]
    pose[3] = a + 2 * math.pi * nearest_integer((rz_last - a) / (2 * math.pi))
    # J dq in numpy's pairwise order (J_dot)
    vel[0] = jx[0] * d1 + (jx[1] * d2 + jx[3] * d4)
    vel[1] = jy[0] * d1 + (jy[1] * d2 + jy[3] * d4)
    vel[2], vel[3] = d3, d1 + (d2 + d4)


def nearest_integer(x):
    """round(x) as a float, halves to even (Python's ``round``, which numba's differs from
    in type)."""
    r = math.floor(x)
    h = x - r
    if h > 0.5 or (h == 0.5 and r % 2.0 != 0.0):
        r += 1.0
    return r


POSE = kernel(scara_pose, helpers=(nearest_integer,), signature=lambda t: t.void(*arrays(t, "r1 r1 r1"), t.float64, *arrays(t, "w2")))


class ScaraTaskKinematics:
    """``Kinematics`` of a SCARA (``is_scara``) in closed form (``scara_pose``, a kernel:
    chamfer/jit.py): the same ``pose``, ``velocity`` and ``J`` (arrays, reused between
    calls: rows of one array, ``block``, J's four then the pose and the velocity, which the
    kernels take whole) and their list forms ``pose_values``, ``velocity_values`` and ``J_values`` (a
    list of rows), for laws that stay in plain floats. ``J6``, ``placement`` and
    ``rotation`` (rarely read) come from pinocchio on demand."""

    def __init__(self, model: pin.Model, tool_frame: int, rows: tuple[int, ...],
                 frame: TaskFrame | None = None):
        self.model = model
        self.data = model.createData()
        self.fid = tool_frame
        self.rows = list(rows)
        self.frame = frame or TaskFrame()
        # the placements, the tool frame's and the task frame's origin (scara_pose's geo)
        self.geometry = [x for p in model.jointPlacements[1:] for x in p.translation.tolist()]
        self.geometry += model.frames[tool_frame].placement.translation.tolist() + self.frame.origin.tolist()
        self._step = POSE.resolve()
        self._compiled = POSE.compiled
        self._geo = np.array(self.geometry) if self._compiled else self.geometry
        # compiled, the kernel writes the arrays and the lists are read from them; as
        # Python, the other way round, when read (most ticks nobody does). The arrays are
        # rows of one block: the kernels (this one, NAC's) take it as one argument, where
        # numba's entry point unboxes each array argument at about 0.1 µs
        self.block = np.zeros((6, 4))
        self._J, self._pose, self._velocity = self.block[:4], self.block[4], self.block[5]
        self._J[2, 2] = self._J[3, 0] = self._J[3, 1] = self._J[3, 3] = 1.0
        self._stale = False
        self._q = np.zeros(4)
        self.pose_values = [0.0] * 4
        self.velocity_values = [0.0] * 4
        # the stroke lifts the tool, nothing else does; each turning joint turns it by its angle
        self._J_values = [[0.0] * 4, [0.0] * 4, [0.0, 0.0, 1.0, 0.0], [1.0, 1.0, 0.0, 1.0]]

    def update(self, q: np.ndarray, dq: np.ndarray) -> None:
        self._q = q
        if self._compiled:
            self._step(q, dq, self._geo, self.pose_values[3], self.block)
            self.pose_values, self.velocity_values = self._pose.tolist(), self._velocity.tolist()
            return
        pose, vel, J = [0.0] * 4, [0.0] * 4, self._J_values
        J[0], J[1] = [0.0] * 4, [0.0] * 4
        self._step(q.tolist(), dq.tolist(), self._geo, self.pose_values[3], [*J, pose, vel])
        self.pose_values, self.velocity_values = pose, vel
        self._stale = True

    @property
    def J_values(self) -> list:
        """The task Jacobian as a list of rows: compiled, made from the array when read
        (the run loop reads the array; a law in plain floats, the list)."""
        return self._J.tolist() if self._compiled else self._J_values

    def J_dot(self, v) -> list:
        """J v, as a list: numpy's pairwise order ((J0 v0 + J2 v2) + (J1 v1 + J3 v3)),
        its products with the zeros and ones of the stroke's and the turns' columns
        left out (the same numbers)."""
        v1, v2, v3, v4 = v
        jx, jy = self.J_values[:2]
        return [jx[0] * v1 + (jx[1] * v2 + jx[3] * v4), jy[0] * v1 + (jy[1] * v2 + jy[3] * v4), v3, v1 + (v2 + v4)]

    def JT_dot(self, f) -> list:
        """Jᵀ f, as a list: numpy's order (J0 f0 + J2 f2) + (J1 f1 + J3 f3), as J's zeros
        and ones reduce its fused products."""
        f1, f2, f3, f4 = f
        jx, jy = self.J_values[:2]
        return [jx[0] * f1 + (jy[0] * f2 + f4), jx[1] * f1 + (jy[1] * f2 + f4), f3, jx[3] * f1 + (jy[3] * f2 + f4)]

    def follow(self, other) -> None:
        """Keep rz continuous with ``other``'s last pose (another evaluation of this arm)."""
        self.pose_values = list(other.pose_values)

    def _arrays(self) -> "ScaraTaskKinematics":
        if self._stale:  # as Python: the arrays written from the lists when first read
            self._pose[:] = self.pose_values
            self._velocity[:] = self.velocity_values
            self._J[:] = self._J_values
            self._stale = False
        return self

    @property
    def pose(self) -> np.ndarray:
        """The task pose (an array, reused)."""
        return (self._arrays() if self._stale else self)._pose

    @property
    def velocity(self) -> np.ndarray:
        """The task velocity (an array, reused)."""
        return (self._arrays() if self._stale else self)._velocity

    @property
    def J(self) -> np.ndarray:
        """The task Jacobian (an array, reused): read by the loop every tick, so the
        arrays are brought up to date only when stale (as Python)."""
        return (self._arrays() if self._stale else self)._J

    @property
    def J6(self) -> np.ndarray:
        """The whole spatial Jacobian (world axes) at the last q, from pinocchio."""
        return pin.computeFrameJacobian(self.model, self.data, np.array(self._q, float), self.fid,
                                        pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)

    @property
    def placement(self):
        """The tool frame's placement (world) at the last q, from pinocchio."""
        pin.framesForwardKinematics(self.model, self.data, np.array(self._q, float))
        return self.data.oMf[self.fid]

    @property
    def rotation(self) -> np.ndarray:
        """The tool frame's rotation (world) at the last q, as ``Kinematics.rotation``."""
        return self.placement.rotation


def task_kinematics(model: pin.Model, tool_frame: int, rows: tuple[int, ...],
                    frame: TaskFrame | None = None, terms=None) -> Kinematics:
    """The closed form for a SCARA, pinocchio's ``Kinematics`` for any other arm (reading
    the robot's ``terms``, when it has them)."""
    if is_scara(model, tool_frame, rows, frame):
        return ScaraTaskKinematics(model, tool_frame, rows, frame)
    return Kinematics(model, tool_frame, rows, frame, terms)
