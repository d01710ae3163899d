"""MuJoCo backend: any robot MJCF in any scene, behind the ``Robot`` interface.

Stepping is split as mj_step1 → controller → mj_step2 (engineering notes): ``read`` sees
positions, velocities and kinematics of the current state, fresh; ``write`` sets the
command, finishes the step (mj_step2) and prepares the next one (mj_step1).

F/T sensing, one tick late: MuJoCo computes <force>/<torque> sensors in the acceleration
stage (mj_step2), before integrating. So the wrench ``read`` returns at time t was
computed from the state at t - dt under the command written at t - dt, like a real
sensor with a one-sample delay. We accept this rather than pay a second mj_forward.

The wrench conversion lives in ``_environment_wrench`` and nowhere else. It knows what a
real sensor setup knows: the tool's weight and centre of mass from a tare (the reading
with the tool held still in free space, at ``reset``) and the tool point's nominal
lever arm (the undeflected tool, from the model at rest), not the simulation's exact
tool mass nor where the compliant tool's tip really is. ``true_environment_wrench`` is
the exact balance, for checks only.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from chamfer.jit import arrays, kernel

from .robot import Robot, RobotState, SimView


@dataclass
class RobotDescription:
    """What the controller knows about a robot, independent of the backend."""

    name: str
    model: object                 # pinocchio Model (arm + tool)
    tool_frame: int               # pinocchio frame id of the tool point
    joints: tuple[str, ...]       # MJCF joint names, in pinocchio's order
    axes: tuple[str, ...]
    axis_rows: tuple[int, ...]
    effort_limit: np.ndarray
    friction: np.ndarray          # identified Coulomb friction
    identified: dict              # everything else identified (inertia, gravity load ...)
    # rad/s (m/s for a prismatic joint): the fastest each joint can move, the robot's
    # published speed (its MJCF's <numeric name="velocity_limit">); None: not checked
    velocity_limit: np.ndarray | None = None

    def adopt(self, robot) -> None:
        """Set the ``Robot`` attributes of ``robot`` from this description."""
        robot.description = self
        robot.model = self.model
        robot.tool_frame = self.tool_frame
        robot.axes = tuple(self.axes)
        robot.axis_rows = tuple(self.axis_rows)
        robot.effort_limit = np.asarray(self.effort_limit, float)
        robot.friction = np.asarray(self.friction, float)


def velocity_limit(mj_model, n: int) -> np.ndarray | None:
    """The robot MJCF's declared joint speed limits (``<numeric name="velocity_limit">``,
    one per joint), or None when it declares none."""
    try:
        data = np.asarray(mj_model.numeric("velocity_limit").data, float)
    except KeyError:
        return None
    if data.shape != (n,):
        raise ValueError(f"velocity_limit has {data.size} values for {n} joints")
    return data.copy()


class MujocoRobot(Robot):
    """A robot in a compiled MuJoCo scene.

    ``scene`` is a ``chamfer.scenes.Scene`` or a bare ``mujoco.MjModel`` (then the site and
    body names default to the scene conventions). The MuJoCo joints named in
    ``description.joints`` must be consecutive scalar joints (hinge/slide) and each must
    have one motor actuator, in the same order.

    Attributes for telemetry: ``mj_model``, ``mj_data``; ``time`` is simulated time (s).
    """

    def __init__(self, scene, description: RobotDescription, q0,
                 *, ft_site: str = "ft_site", tool_site: str = "tool",
                 sensor_body: str = "tool_mount", motors: tuple[str, ...] | None = None):
        if isinstance(scene, mujoco.MjModel):
            m, self.scene = scene, None
        else:
            m, self.scene = scene.mj_model, scene
            ft_site, tool_site, sensor_body = scene.ft_site, scene.tool_site, scene.tool_mount_body
        self.mj_model = m
        self.mj_data = mujoco.MjData(m)
        description.adopt(self)
        self.dt = float(m.opt.timestep)
        self._closed = False

        obj = mujoco.mjtObj
        jid = [self._id(obj.mjOBJ_JOINT, j) for j in description.joints]
        n = len(jid)
        qadr = [int(m.jnt_qposadr[j]) for j in jid]
        vadr = [int(m.jnt_dofadr[j]) for j in jid]
        if qadr != list(range(qadr[0], qadr[0] + n)) or vadr != list(range(vadr[0], vadr[0] + n)):
            raise ValueError("robot joints must be consecutive in qpos/qvel")
        scalar = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
        if any(int(m.jnt_type[j]) not in scalar for j in jid):
            raise ValueError("robot joints must be hinge or slide joints")
        # Motor space: named actuators on any linear transmission (joint or fixed tendon);
        # read() returns their lengths and velocities (the encoders) and write() takes
        # their torques. Otherwise one joint motor per joint, and read() gives joints.
        self.motor_space = motors is not None
        if self.motor_space:
            act = self._init_motors(m, motors, jid)
        else:
            act = self._joint_actuators(m, jid, description)
        self._finish_init(m, jid, act, description, ft_site, tool_site, sensor_body, q0)

    def _joint_actuators(self, m, jid, description):
        act = []
        for j in jid:
            a = [i for i in range(m.nu) if m.actuator_trnid[i, 0] == j
                 and int(m.actuator_trntype[i]) == int(mujoco.mjtTrn.mjTRN_JOINT)]
            if len(a) != 1:
                raise ValueError(f"joint {description.joints[j - jid[0]]}: need one actuator")
            act.append(a[0])
        return act

    def _init_motors(self, m, motors, jid):
        self._motor_ids = [self._id(mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in motors]
        d = mujoco.MjData(m)
        qadr = [int(m.jnt_qposadr[j]) for j in jid]
        A = np.zeros((len(motors), len(jid)))
        mujoco.mj_fwdPosition(m, d)
        base = d.actuator_length[self._motor_ids].copy()
        for k, a in enumerate(qadr):
            d.qpos[a] += 1.0
            mujoco.mj_fwdPosition(m, d)
            A[:, k] = d.actuator_length[self._motor_ids] - base
            d.qpos[a] -= 1.0
        self.motor_from_joint = A       # psi = A q (exact: linear transmissions)
        return self._motor_ids

    def _finish_init(self, m, jid, act, description, ft_site, tool_site, sensor_body, q0):
        obj = mujoco.mjtObj
        n = len(jid)
        qadr = [int(m.jnt_qposadr[j]) for j in jid]
        vadr = [int(m.jnt_dofadr[j]) for j in jid]
        if act != list(range(act[0], act[0] + n)):
            raise ValueError("robot actuators must be consecutive and in joint order")
        self._q = slice(qadr[0], qadr[0] + n)
        self._v = slice(vadr[0], vadr[0] + n)
        self._u = slice(act[0], act[0] + n)
        self.n = n

        # F/T: force and torque sensors on ft_site, adjacent in sensordata.
        site = self._id(obj.mjOBJ_SITE, ft_site)
        fs = [i for i in range(m.nsensor) if m.sensor_objid[i] == site
              and int(m.sensor_type[i]) == int(mujoco.mjtSensor.mjSENS_FORCE)]
        ts = [i for i in range(m.nsensor) if m.sensor_objid[i] == site
              and int(m.sensor_type[i]) == int(mujoco.mjtSensor.mjSENS_TORQUE)]
        if len(fs) != 1 or len(ts) != 1:
            raise ValueError(f"need one <force> and one <torque> sensor on site {ft_site}")
        fa, ta = int(m.sensor_adr[fs[0]]), int(m.sensor_adr[ts[0]])
        if ta != fa + 3:
            raise ValueError("declare the <torque> sensor right after the <force> sensor")
        sensor_bid = self._id(obj.mjOBJ_BODY, sensor_body)
        if m.site_bodyid[site] != sensor_bid:
            raise ValueError(f"{ft_site} must belong to body {sensor_body}")
        self._ft_site = site
        self._tool_site = self._id(obj.mjOBJ_SITE, tool_site)
        self._sensor_body = sensor_bid
        self._ft_slice = slice(fa, fa + 6)
        # Weight of everything the sensor carries (its body's subtree), a constant: N.
        self.sensed_weight = float(m.body_subtreemass[sensor_bid] * -m.opt.gravity[2])
        if np.any(m.opt.gravity[:2] != 0.0):
            raise ValueError("gravity must point along -z")

        # Views into mjData (stable for the life of mj_data): no lookups in the hot path.
        d = self.mj_data
        self._ctrl = d.ctrl[self._u]
        self._qpos = d.qpos[self._q]
        self._qvel = d.qvel[self._v]
        # what read() returns as positions/velocities: joints, or motors (encoders)
        self._pos = d.actuator_length[self._u] if self.motor_space else self._qpos
        self._vel = d.actuator_velocity[self._u] if self.motor_space else self._qvel
        self._ft = d.sensordata[self._ft_slice]
        self._site_R = d.site_xmat[site]
        self._site_p = d.site_xpos[site]
        self._tool_p = d.site_xpos[self._tool_site]
        self._com = d.subtree_com[sensor_bid]
        self.reset(q0)

    def _id(self, kind, name: str) -> int:
        i = mujoco.mj_name2id(self.mj_model, kind, name)
        if i < 0:
            raise KeyError(f"no {kind.name[6:].lower()} named {name!r} in the MuJoCo model")
        return i

    # -- state -----------------------------------------------------------------------------

    def reset(self, q0, dq0=None) -> None:
        """Put the robot at ``q0`` at rest, t = 0, held still.

        The command is set to the static joint load (qfrc_bias) before mj_forward, so the
        first (one-tick-late) F/T value is that of a robot held still, not falling.
        """
        m, d = self.mj_model, self.mj_data
        mujoco.mj_resetData(m, d)
        self._qpos[:] = q0
        self._qvel[:] = 0.0 if dq0 is None else dq0
        mujoco.mj_forward(m, d)
        hold = d.qfrc_bias[self._v]
        # motor space: tau_q = A^T tau_psi, so the holding motor torques are A^-T bias
        self._ctrl[:] = np.linalg.solve(self.motor_from_joint.T, hold) if self.motor_space else hold
        mujoco.mj_forward(m, d)  # now also sensors and qacc under the holding command
        self.tare()

    def tare(self) -> None:
        """Calibrate the tool's weight and centre of mass from the sensor reading now (the
        tool held still, touching nothing): the support force f = R^T (0, 0, mg) and its
        moment t = r_c x f give mg = |f| and r_c = f x t / |f|^2, in the sensor frame.
        r_c's share along f is not observable from one pose; while the sensor's axis stays
        vertical (a SCARA turns the tool about z only) it does not matter."""
        f, t = np.asarray(self._ft[:3], float), np.asarray(self._ft[3:], float)
        w = float(np.linalg.norm(f))
        self.tool_weight = w
        self._tool_com = np.cross(f, t) / (w * w) if w > 0.0 else np.zeros(3)
        m = self.mj_model
        rest = mujoco.MjData(m)            # qpos0: the tool undeflected
        mujoco.mj_kinematics(m, rest)
        R0 = rest.site_xmat[self._ft_site].reshape(3, 3)
        self._tool_lever = R0.T @ (rest.site_xpos[self._tool_site] - rest.site_xpos[self._ft_site])
        self._tare = [w, *self._tool_com.tolist(), *self._tool_lever.tolist()]  # for the tick
        WRENCH.resolve()
        self._tare_k = np.array(self._tare)

    def sim_view(self) -> SimView:
        return SimView(self.mj_model, self.mj_data)

    @property
    def time(self) -> float:
        return self.mj_data.time

    def read(self) -> RobotState:
        """State after mj_step1: fresh q, dq; wrench one tick late (see module doc).

        Returned arrays are new each tick (callers may keep them). The wrench's kernel
        compiled is called here, not through ``_environment_wrench``: a call fewer."""
        if WRENCH.compiled:
            w = np.empty(6)
            WRENCH._resolved(self._ft, self._site_R, self._tare_k, w)
        else:
            w = self._environment_wrench()
        return RobotState(self.mj_data.time, self._pos.copy(), self._vel.copy(), w)

    def write(self, tau) -> None:
        """Command joint efforts for one period and advance physics by dt.

        The actuators' ctrlrange clamps (generous; realistic saturation is the adapter's
        job). Then mj_step1 so the next ``read`` is fresh.
        """
        self._ctrl[:] = tau
        m, d = self.mj_model, self.mj_data
        mujoco.mj_step2(m, d)
        mujoco.mj_step1(m, d)

    def close(self) -> None:
        if not self._closed:
            self._ctrl[:] = 0.0
            self._closed = True

    # -- the one place the F/T reading becomes the environment's wrench -----------------

    def _environment_wrench(self) -> np.ndarray:
        """Force/moment the environment exerts on the tool, at the tool point, world axes,
        as the sensor setup sees it (module doc): with f_g = R^T (0, 0, mg) the tared
        weight and t_g = r_c x f_g its moment, in the sensor frame,
            f_env = -R (f_s - f_g),   t_env(site) = -R (t_s - t_g),
            t_env(tool) = t_env(site) - (R l) x f_env,   l the nominal lever arm.
        Inertial forces of the tool during acceleration are not removed. A kernel
        (``sensed_wrench``; chamfer/jit.py): numba's, or plain Python floats, which for
        3-vectors are several times cheaper than numpy."""
        out = np.empty(6)
        if WRENCH.compiled:
            WRENCH._resolved(self._ft, self._site_R, self._tare_k, out)
        else:
            w = [0.0] * 6
            WRENCH.resolve()(self._ft.tolist(), self._site_R.tolist(), self._tare, w)
            out[:] = w
        return out

    def true_environment_wrench(self) -> np.ndarray:
        """Force/moment the environment exerts on the tool, at the tool point, world axes:
        the exact balance (the model's tool mass and centre of mass, the tip where it
        really is). Tests and reports only; the robot reads ``_environment_wrench``.

        MuJoCo's sensor gives f_s, t_s: what the parent (robot) exerts on the sensed
        subtree (tool side), in the site frame, moment about the site. Quasi-static
        balance of the subtree of weight W = (0, 0, -mg) with centre of mass c:
            f_env = -R f_s - W
            t_env(site) = -R t_s - (c - p_site) x W
            t_env(tool) = t_env(site) + (p_site - p_tool) x f_env
        Inertial forces of the tool during acceleration are not removed (m_tool * a:
        ~0.3 N per m/s^2 for the 0.33 kg peg).
        Scalar Python arithmetic: for 3-vectors it is several times cheaper than numpy.
        """
        f0, f1, f2, t0, t1, t2 = self._ft.tolist()
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._site_R.tolist()
        px, py, pz = self._site_p.tolist()
        cx, cy, _ = self._com.tolist()
        tx, ty, tz = self._tool_p.tolist()
        mg = self.sensed_weight
        # force: rotate to world, negate, add back the weight
        fx = -(r00 * f0 + r01 * f1 + r02 * f2)
        fy = -(r10 * f0 + r11 * f1 + r12 * f2)
        fz = -(r20 * f0 + r21 * f1 + r22 * f2) + mg
        # moment about the site: -(R t_s) - (c - p) x W, with (r x W) = (-mg r_y, mg r_x, 0)
        mx = -(r00 * t0 + r01 * t1 + r02 * t2) + mg * (cy - py)
        my = -(r10 * t0 + r11 * t1 + r12 * t2) - mg * (cx - px)
        mz = -(r20 * t0 + r21 * t1 + r22 * t2)
        # transfer to the tool point: + (p_site - p_tool) x f
        dx, dy, dz = px - tx, py - ty, pz - tz
        return np.array((fx, fy, fz,
                         mx + dy * fz - dz * fy,
                         my + dz * fx - dx * fz,
                         mz + dx * fy - dy * fx))


def sensed_wrench(ft, R, tare, out):
    """``MujocoRobot._environment_wrench`` into ``out``: ``ft`` the sensor's force and
    torque (its frame), ``R`` its rotation (world, row by row), ``tare``: the tool's
    weight, its centre of mass and the nominal lever arm (sensor frame)."""
    f0, f1, f2, t0, t1, t2 = ft[0], ft[1], ft[2], ft[3], ft[4], ft[5]
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = R[0], R[1], R[2], R[3], R[4], R[5], R[6], R[7], R[8]
    mg, cx, cy, cz, lx, ly, lz = tare[0], tare[1], tare[2], tare[3], tare[4], tare[5], tare[6]
    gx, gy, gz = mg * r20, mg * r21, mg * r22          # support of the weight, sensor frame
    a0, a1, a2 = f0 - gx, f1 - gy, f2 - gz
    b0 = t0 - (cy * gz - cz * gy)
    b1 = t1 - (cz * gx - cx * gz)
    b2 = t2 - (cx * gy - cy * gx)
    fx = -(r00 * a0 + r01 * a1 + r02 * a2)
    fy = -(r10 * a0 + r11 * a1 + r12 * a2)
    fz = -(r20 * a0 + r21 * a1 + r22 * a2)
    mx = -(r00 * b0 + r01 * b1 + r02 * b2)
    my = -(r10 * b0 + r11 * b1 + r12 * b2)
    mz = -(r20 * b0 + r21 * b1 + r22 * b2)
    # lever arm in world axes; t_tool = t_site - L x f
    Lx = r00 * lx + r01 * ly + r02 * lz
    Ly = r10 * lx + r11 * ly + r12 * lz
    Lz = r20 * lx + r21 * ly + r22 * lz
    out[0], out[1], out[2] = fx, fy, fz
    out[3] = mx - (Ly * fz - Lz * fy)
    out[4] = my - (Lz * fx - Lx * fz)
    out[5] = mz - (Lx * fy - Ly * fx)


WRENCH = kernel(sensed_wrench, signature=lambda t: t.void(*arrays(t, "r1 r1 r1 w1")))
