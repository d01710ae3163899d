"""Current-based operational-space impedance for an arm without torque or F/T sensors
(002 §3.2-3.3, eq. 3.11-3.16), with the rotations the task leaves free held stiff.

    f = Λ ẍ_d − K e − D ė                        (3.11; passivity-based, no force feedback)
    τ = Jᵀ f + g(q) + N τ₂ + τ_friction           (3.10, 3.13 before the ratios)
    τ₂ = K_n (q_n − q) − D_n q̇,  N = I − Jᵀ J^{M+ T}   (3.14, dynamically consistent)
    τ_friction: F sign(τ) at rest, F sign(q̇) moving, blended by a threshold velocity
                (3.15, 3.16, Fig. 3.4; controllers/base.py)

The torque direction at rest is the net load's, τ + τ_ext, with τ_ext the joint torque
the adapter estimates from the currents (``RobotState.load``, hardware/kinova_wrench.py),
not τ alone as in 002.
At rest the estimate cannot tell the environment from stiction (it reads the least
external torque, which the compensation itself decides), so each joint keeps the load
it saw when it last moved faster than ``load_speed``; a held load below ``load_deadband``
x F (the estimate's error in free motion) counts as none. Without this the arm is stiffer
than commanded by up to 2F at the joints: 24 % at 0.04 N/mm in 002's experiment 2
(bench/kinova_experiment2.py).

At an effort limit the law's part of τ (Jᵀ f and N τ₂) is scaled down as a whole until
every joint is within its limit, gravity and friction compensation kept
(``within_limits``): the arm then pushes less, in the direction the law asked.

The adapter turns τ into currents c = r ⊙ τ (3.13). g and F come from the calibrated
model, so the law is only as good as the calibration.

The task: the behaviour's axes (for the fixture tasks x, y, z, rz) plus, on a 6-DOF arm,
the rotations about x and y the task does not name, held at the tool's orientation at
reset by ``hold_stiffness`` / ``hold_damping`` (a tilted peg jams). With all six held
the nullspace is empty; with fewer (002's experiment 2 tracks position only) the posture
task keeps the arm near ``posture`` (default: the configuration at reset).

Damping and stiffness are limited to what an explicit 1 kHz loop keeps stable on the
arm's own task inertia (``_gains``; κ = ``stability``, 0.3). The tool's yaw on this arm
is one light wrist joint (2e-4 kg m²), so an AdeptOne-sized 2 N m s/rad would diverge:
the limit makes it 0.06; x and y move 0.35 kg at the tool, so 300 N s/m becomes ~100.
"""

import math

import numpy as np
import pinocchio as pin

from chamfer.jit import arrays, kernel

from .base import Controller, Param, per_axis, sign

# The share of an explicit loop's stable gains the law uses (``stability``); also the
# bound behind ``{robot: max_stiffness.*}`` (chamfer/feasibility.py)
STABILITY = 0.3


class CurrentImpedance(Controller):
    name = "current_impedance"
    default_friction_mode = "blend"

    def __init__(self, model, kin, dt, friction, effort_limit, *,
                 hold_stiffness=100.0, hold_damping=1.0, nullspace_stiffness=0.2,
                 nullspace_damping=0.1, posture=None, hold_rotations=True,
                 stability=STABILITY, friction_scale=1.0, friction_threshold=0.007, torque_band=0.001,
                 friction_load=True, load_speed=0.02, load_deadband=0.05, **params):
        # Friction defaults, measured in 002's experiment 2 (bench/kinova_experiment2.py,
        # six simulated arms): all of the calibrated F (friction_scale); a joint counts as
        # moving from 7 mrad/s (friction_threshold; at 3 mrad/s the velocity part's -2F/t
        # slope limit-cycles, at 0.2 rad/s a joint the environment drags slowly gets the
        # torque direction, against its motion); the torque direction's tanh over 0.1 % of
        # F (torque_band), a sign without chatter. The 7 mrad/s assume velocity readings
        # quieter than that (the simulated arm's are exact).
        unknown = [k for k in params if k not in ("friction_mode", "torque_rate")]
        if unknown:  # another law's (a nac task's on the Kinova): never dropped silently
            raise ValueError(f"current_impedance has no parameter {', '.join(map(repr, unknown))}")
        friction = float(friction_scale) * np.asarray(friction, float)
        super().__init__(model, kin, dt, friction, effort_limit,
                         friction_threshold=friction_threshold, **params)
        # torque-direction compensation's smoothed sign: tanh over torque_band x F
        self._inv_tau_band = 1.0 / (float(torque_band) * self.friction + 1e-9)
        self.friction_load = bool(friction_load)
        self.load_speed = float(load_speed)
        self._load_band = float(load_deadband) * self.friction
        self._load = [0.0] * model.nv   # environment's joint torque, held at rest
        self._load_band_list = self._load_band.tolist()
        self._inv_tau_band_list = self._inv_tau_band.tolist()
        self._friction_list = self.friction.tolist()
        rows = list(kin.rows)
        self.held = [r for r in (3, 4) if r not in rows] if hold_rotations else []
        # the held rows of the spatial Jacobian: a slice (3:5), else an index array (a list costs more)
        self._held_rows = (slice(3, 5) if self.held == [3, 4] else np.array(self.held, dtype=np.intp))
        self.n_task = len(rows) + len(self.held)
        self.redundant = model.nv > self.n_task
        self.kh, self.dh = float(hold_stiffness), float(hold_damping)
        self._kh, self._dh = [self.kh] * len(self.held), [self.dh] * len(self.held)
        self.kn = per_axis(nullspace_stiffness, model.nv, "nullspace_stiffness")
        self.dn = per_axis(nullspace_damping, model.nv, "nullspace_damping")
        self.q_posture = None if posture is None else per_axis(posture, model.nq, "posture")
        self._fixed_posture = posture is not None
        self.kappa = float(stability)
        self.z_hold = np.array([0.0, 0.0, 1.0])
        self._Jc = np.zeros((self.n_task, model.nv))
        self._n = len(rows)
        # the fixture tasks' case as one plain-float kernel (law_step; chamfer/jit.py):
        # both tilts held, as many task rows as joints, the friction blend along the sensed
        # load, no torque rate; the rest (and a feed-forward) is the array form below
        self._kernel = (self.friction_mode == "blend" and self.friction_load and self.held == [3, 4]
                        and not self.redundant and self._max_step is None)
        if self._kernel:
            self._step = LAW.resolve()
            self._compiled = LAW.compiled
            nv, m = model.nv, self.n_task
            r = self.kappa / self.dt
            par = [r, 0.25 * r * r, self.kh, self.dh, self.load_speed, self._inv_threshold]
            jp = [self._load_band_list, self._inv_tau_band_list, self._friction_list, self.effort_limit.tolist()]
            shapes = ((m, nv), (nv, m), (m, m), (m, m), (5, m))
            if self._compiled:
                self._par, self._jp = np.array(par), np.array(jp)
                self._scratch = [np.zeros(sh) for sh in shapes]
            else:
                self._par, self._jp = par, jp
                self._scratch = [[[0.0] * c for _ in range(rw)] for rw, c in shapes]

    def reset(self, q, dq):
        super().reset(q, dq)
        self._load = [0.0] * self.model.nv
        if not self._fixed_posture:
            self.q_posture = np.array(q, float)
        pin.framesForwardKinematics(self.model, self.data, q)
        self.z_hold = self.data.oMf[self.kin.fid].rotation[:, 2].copy()

    def gravity(self, q):
        """g(q) as the tick's kinematics share it (``ModelTerms``: the observer took it at
        this q already on the Kinova), else the law's own."""
        terms = getattr(self.kin, "terms", None)
        if terms is None or terms.model is not self.model:
            return super().gravity(q)
        return terms.gravity(q)

    def minverse(self, q):
        """M⁻¹(q), the tick's kinematics' shared one where it has it, else pinocchio's."""
        terms = getattr(self.kin, "terms", None)
        if terms is None or terms.model is not self.model:
            return pin.computeMinverse(self.model, self.data, q)
        return terms.minverse(q)

    def _gains(self, A, behaviour):
        """Stiffness and damping per task direction, limited for an explicit loop at dt.

        Under f = −D ẋ the task velocity obeys ẋ' = −A D ẋ: stable at step dt only while
        dt ρ(A D) < 2. Each direction is first limited on its own (D_i ≤ κ / (A_ii dt),
        K_i ≤ (κ / dt)² / (4 A_ii)), then all together if their coupling still exceeds
        2κ / dt (ρ from the symmetric D^½ A D^½)."""
        r = self.kappa / self.dt
        rr = 0.25 * r * r
        # direction by direction in plain floats (the array form's arithmetic, cheaper
        # for six directions)
        # (a direction no joint moves, A_ii = 0, has no limit of its own: law_step's rule)
        diag = A.diagonal().tolist()
        d = [x if x < dd else dd for x, dd in zip([r / a if a != 0.0 else math.inf for a in diag],
                                                 behaviour.damping.tolist() + self._dh)]
        k = [x if x < kk else kk for x, kk in zip([rr / a if a != 0.0 else math.inf for a in diag],
                                                 behaviour.stiffness.tolist() + self._kh)]
        # Gershgorin's bound first (cheap); the eigenvalue only when it is not enough.
        # The bound's rows sd_i Σ_j |A_ij| sd_j as |A| sd: the same sums as numpy's S
        # within a few ulp, so within 1e-12 of the limit numpy's own bound decides.
        sd = [math.sqrt(x) for x in d]
        rows = [si * x for si, x in zip(sd, np.abs(A).dot(sd).tolist())]
        bound = max(rows)
        if not math.isfinite(sum(rows)) or abs(bound - 2.0 * r) <= 1e-12 * 2.0 * r:
            bound = None  # non-finite (NaN: max() takes whichever comes first) or too close
        if bound is None or bound > 2.0 * r:
            sd = np.array(sd)
            S = sd[:, None] * A * sd[None, :]
            if bound is None and not np.maximum.reduce(np.add.reduce(np.abs(S), axis=1)) > 2.0 * r:
                return k, d
            rho = np.linalg.eigvalsh(S)[-1]
            if rho > 2.0 * r:
                cut = 2.0 * r / rho
                d = [x * cut for x in d]
        return k, d

    def held_load(self, load, dq):
        """The environment's torque on each joint (``RobotState.load``) as last seen
        moving, less the dead band; None when the robot does not estimate it."""
        if load is None:
            return None
        return np.array(self.held_load_values(load, dq))

    def held_load_values(self, load, dq) -> list:
        """``held_load`` as a list (``load`` not None)."""
        # joint by joint in plain floats (the same arithmetic as the array form)
        held, out, speed = [], [], self.load_speed
        for h, x, v, band in zip(self._load, load.tolist(), dq.tolist(), self._load_band_list):
            if abs(v) > speed:
                h = x
            held.append(h)
            m = abs(h) - band
            m = m if m > 0.0 else 0.0
            out.append(sign(h) * m)
        self._load = held
        return out

    def compute(self, q, dq, wrench, behaviour, load=None):
        if self._kernel and load is not None and not any(behaviour.attractor_acceleration.tolist()):
            return self._compute_kernel(q, dq, behaviour, load)
        # Direction by direction in plain floats wherever the arithmetic is elementwise
        # (the array form's operations in the same order; six directions, where every
        # numpy call costs more than its arithmetic); products with matrices numpy's.
        kin, n = self.kin, self._n
        Jc = self._Jc
        Jc[:n] = kin.J
        if self.held:  # the rows of the Jacobian the kinematics computed this tick
            Jc[n:] = kin.J6[self._held_rows]
        Minv = self.minverse(q)
        A = Jc.dot(Minv.dot(Jc.T))          # inverse task inertia, Λ = A⁻¹
        feed = any(behaviour.attractor_acceleration.tolist())
        Lam = np.linalg.inv(A) if (feed or self.redundant) else None
        Kall, Dall = self._gains(A, behaviour)
        mask = behaviour.force_axis.tolist()
        # the spring-damper, or on a force axis the setpoint with its damper
        f = [fo - d * x if m else k * (a - p) + d * (av - x)
             for a, p, av, x, k, d, fo, m in zip(
                 behaviour.attractor.tolist(), kin.pose.tolist(), behaviour.attractor_velocity.tolist(),
                 kin.velocity.tolist(), Kall, Dall, behaviour.force.tolist(), mask)]
        pos = [0.0 if m else x for x, m in zip(f, mask)]   # the position axes' share
        if self.held:
            # tilt of the tool axis from its held direction, as a rotation vector (world)
            zx, zy, zz = kin.rotation[:, 2].tolist()
            hx, hy, hz = self.z_hold.tolist()
            tilt = (zy * hz - zz * hy, zz * hx - zx * hz)  # (z x z_hold) x, y; np.cross costs 50 µs
            hold = [k * tilt[r - 3] - d * x
                    for k, d, r, x in zip(Kall[n:], Dall[n:], self.held, Jc[n:].dot(dq).tolist())]
            f += hold
            pos += hold
        f = np.array(f)
        if feed:
            f += Lam[:, :n] @ behaviour.attractor_acceleration  # Λ ẍ_d, held rows at rest
        tau = Jc.T.dot(f)
        if self.redundant:
            tau += self.nullspace(Jc, Lam, Minv, self.kn * (self.q_posture - q) - self.dn * dq)
        # the model's compensation, never scaled (within_limits)
        kept = self.gravity(q).tolist()
        if self.friction_mode == "blend" and self.friction_load and load is not None:
            kept = self._blend_kept(kept, Jc.T.dot(pos).tolist(), dq.tolist(), load.tolist())
        elif self.friction_mode != "none":
            held = self.held_load_values(load, dq) if self.friction_load and load is not None else None
            fc = self.friction_values(Jc.T.dot(pos).tolist(), dq.tolist(), held)
            kept = [g + c for g, c in zip(kept, fc)]
        limit = self.effort_limit.tolist()
        total = within_limit_values(tau.tolist(), kept, limit)
        floor = min(limit)
        if self._max_step is None and math.isfinite(sum(total)) and max(total) <= floor and -min(total) <= floor:
            return np.array(total)  # within every limit: what clip would leave as it is
        return self.clip(np.array(total))

    def _compute_kernel(self, q, dq, b, load):
        """``compute`` by ``law_step``: arrays to the compiled kernel, lists to Python's."""
        kin = self.kin
        Minv = self.minverse(q)
        g = self.gravity(q)
        out = np.empty(len(dq))
        if self._compiled:
            if not isinstance(self._load, np.ndarray):
                self._load = np.array(self._load, float)
            self._step(kin.J, kin.J6, Minv, dq, kin.pose, kin.velocity, b.attractor, b.attractor_velocity,
                       b.force, b.force_axis, b.stiffness, b.damping, kin.rotation, self.z_hold,
                       g, load, self._load, self._par, self._jp, *self._scratch, out)
            return out
        if not isinstance(self._load, list):
            self._load = self._load.tolist()
        res = [0.0] * len(dq)
        self._step(kin.J.tolist(), kin.J6.tolist(), Minv.tolist(), dq.tolist(), kin.pose.tolist(),
                   kin.velocity.tolist(), b.attractor.tolist(), b.attractor_velocity.tolist(), b.force.tolist(),
                   b.force_axis.tolist(), b.stiffness.tolist(), b.damping.tolist(),
                   kin.rotation.tolist(), self.z_hold.tolist(), g.tolist(), load.tolist(),
                   self._load, self._par, self._jp, *self._scratch, res)
        out[:] = res
        return out

    def _blend_kept(self, g: list, tau: list, dq: list, load: list) -> list:
        """g + the blended friction compensation along the net load (``held_load_values``
        then ``friction_values``, fused into two passes, the same operations in the same
        order): in plain floats, the tanh numpy's."""
        held, arg, speed = [], [], self.load_speed
        for h, x, v, band, t, b in zip(self._load, load, dq, self._load_band_list, tau, self._inv_tau_band_list):
            if abs(v) > speed:
                h = x
            held.append(h)
            m = abs(h) - band
            m = m if m > 0.0 else 0.0
            arg.append((t + (1.0 if h > 0.0 else -1.0 if h < 0.0 else 0.0 if h == 0.0 else h) * m) * b)
        self._load = held
        inv, out = self._inv_threshold, []
        for gk, f, t, v in zip(g, self._friction_list, np.tanh(arg).tolist(), dq):
            w = abs(v) * inv
            w = 1.0 if w > 1.0 else w   # np.minimum(w, 1): NaN stays NaN
            out.append(gk + f * (t + w * ((1.0 if v > 0.0 else -1.0 if v < 0.0 else 0.0 if v == 0.0 else v) - t)))
        return out

    cite = "002 eq. 3.11-3.16"
    params = {
        "hold_stiffness": Param("rot_stiffness", 100.0, "spring holding the rotations the task leaves free"),
        "hold_damping": Param("rot_damping", 1.0, "damper on the held rotations"),
        "nullspace_stiffness": Param("rot_stiffness", 0.2, "posture spring of the null space"),
        "nullspace_damping": Param("rot_damping", 0.1, "posture damper of the null space"),
        "hold_rotations": Param("bool", True, "hold the rotations the task's axes leave free"),
        "stability": Param("number", 0.3, "fraction of the stable stiffness the law may use"),
        "friction_scale": Param("number", 1.0, "share of the calibrated Coulomb friction compensated"),
        "friction_threshold": Param("number", 0.007, "joint velocity (rad/s) from which a joint counts as moving"),
        "torque_band": Param("number", 0.001, "the torque direction's smoothing, as a fraction of the friction"),
        "friction_load": Param("bool", True, "compensate in the direction of the sensed joint load"),
        "load_speed": Param("number", 0.02, "joint speed (rad/s) below which the load sets the direction"),
        "load_deadband": Param("number", 0.05, "joint load (N·m) below which it sets no direction"),
    }


def within_limits(task: np.ndarray, kept: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """kept + s task, with the largest s in [0, 1] that keeps every joint within ±limit.

    ``task`` is the law's own torque (Jᵀ f and the null space), ``kept`` the model's
    compensation (gravity, friction), which is not scaled: the arm must still carry
    itself, and what remains after friction is s times the law's torque. Clipping each
    joint on its own instead turns the wrench: when a search's x–y spring saturates
    joints 1–5 of a small arm at a long reach, the tool lurches off the law's direction,
    the force estimated from the currents spikes, and a false contact or a joint stop
    follows. Below saturation s = 1 (the sum unchanged). A joint whose compensation alone
    exceeds its limit sets no scale (none could bring it back) and is left to the clip;
    a non-finite input stays non-finite, for the command guard to fault on
    (chamfer/guard.py)."""
    return np.array(within_limit_values(task.tolist(), kept.tolist(), limit.tolist()))


def within_limit_values(task: list, kept: list, limit: list) -> list:
    """``within_limits`` of plain lists, as a list (the same arithmetic)."""
    total = [t + k for t, k in zip(task, kept)]
    s = 1.0
    for t, k, m in zip(task, kept, limit):
        s = limit_share(s, t, k, m)
    if s == 1.0:
        return total
    s = s if s > 0.0 else 0.0   # plain floats: 0 x inf is NaN here too, without a warning
    return [k + s * t for t, k in zip(task, kept)]


def limit_share(s, t, k, m):
    """The share of the law's torque ``within_limits`` keeps, ``s`` so far, after one
    joint: ``t`` the law's torque on it, ``k`` the compensation kept, ``m`` its limit.
    Unchanged within the limit, or where no share can bring the joint back (``k`` alone
    beyond it) or the law asks nothing; else at most the share that reaches the limit.
    ``law_step``'s helper too (chamfer/jit.py)."""
    x = t + k
    if -m <= x <= m or not -m <= k <= m:  # within; or no scale can bring it back
        return s
    if t > 0.0:
        r = (m - k) / t
    elif t < 0.0:
        r = (-m - k) / t
    else:
        return s
    return r if r < s else s


def law_step(J, J6, Minv, dq, pose, vel, att, attv, force, mask, stiff, damp, R, zh, g, load, held,
             par, jp, jc, b, a, e, v, out):
    """One tick of the law (module doc) in plain floats, for an arm whose task is the
    ``n`` rows of ``J`` and the two tilts held (rows 3 and 4 of the spatial Jacobian
    ``J6``) with as many joints, blended friction along the sensed joint load ``load``,
    no feed-forward: the torques, within the effort limits, into ``out``; ``held`` (each
    joint's load as last seen moving) is updated. The same operations as ``compute``'s
    array form, its products with matrices as sums in index order.

    ``Minv`` M⁻¹(q); ``pose``, ``vel`` the task pose and velocity; ``att``, ``attv``,
    ``force``, ``mask``, ``stiff``, ``damp`` the behaviour's; ``R`` the tool's rotation
    and ``zh`` its held z axis; ``g`` g(q); ``par``: κ/dt, (κ/dt)²/4, the held
    rotations' stiffness and damping, the load speed, the blend's inverse threshold;
    ``jp``'s rows, per joint: the load's dead band, the torque direction's inverse band,
    F, the effort limit. Scratch: ``jc`` (m x nv), ``b`` (nv x m), ``a`` and ``e`` (m x
    m), ``v`` (5 x m)."""
    n, nv = len(pose), len(dq)
    m = n + 2
    r, rr, kh, dh, speed, inv = par[0], par[1], par[2], par[3], par[4], par[5]
    for i in range(m):                 # the task's rows, then the held tilts'
        for j in range(nv):
            jc[i][j] = J[i][j] if i < n else J6[3 + i - n][j]
    for p in range(nv):                # M⁻¹ Jcᵀ
        for i in range(m):
            x = 0.0
            for k in range(nv):
                x += Minv[p][k] * jc[i][k]
            b[p][i] = x
    for i in range(m):                 # A = Jc M⁻¹ Jcᵀ, the inverse task inertia (symmetric)
        for j in range(i, m):
            x = 0.0
            for p in range(nv):
                x += jc[i][p] * b[p][j]
            a[i][j] = x
            a[j][i] = x
    # _gains: each direction limited on its own, then all together where Gershgorin's
    # bound on ρ(D½ A D½) exceeds 2κ/dt and its largest eigenvalue does too
    d, k, sd, f, pos = v[0], v[1], v[2], v[3], v[4]
    for i in range(m):
        x = r / a[i][i] if a[i][i] != 0.0 else math.inf
        y = damp[i] if i < n else dh
        d[i] = x if x < y else y
        x = rr / a[i][i] if a[i][i] != 0.0 else math.inf
        y = stiff[i] if i < n else kh
        k[i] = x if x < y else y
        sd[i] = math.sqrt(d[i]) if d[i] >= 0.0 else math.nan
    bound = 0.0
    for i in range(m):
        x = 0.0
        for j in range(m):
            x += abs(a[i][j]) * sd[j]
        x = sd[i] * x
        if x > bound:
            bound = x
    if bound > 2.0 * r:
        for i in range(m):
            for j in range(m):
                e[i][j] = sd[i] * a[i][j] * sd[j]
        # ρ: the largest eigenvalue, by cyclic Jacobi rotations of e (symmetric) until its
        # off-diagonal part is below 1e-30 of its diagonal's (squares)
        for sweep in range(50):
            off, dia = 0.0, 0.0
            for i in range(m):
                dia += e[i][i] * e[i][i]
                for j in range(i + 1, m):
                    off += e[i][j] * e[i][j]
            if not off > 1e-30 * dia:
                break
            for p in range(m - 1):
                for q in range(p + 1, m):
                    apq = e[p][q]
                    if apq == 0.0:
                        continue
                    theta = (e[q][q] - e[p][p]) / (2.0 * apq)
                    t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                    c = 1.0 / math.sqrt(t * t + 1.0)
                    sn = t * c
                    for j in range(m):
                        x, y = e[j][p], e[j][q]
                        e[j][p], e[j][q] = c * x - sn * y, sn * x + c * y
                    for j in range(m):
                        x, y = e[p][j], e[q][j]
                        e[p][j], e[q][j] = c * x - sn * y, sn * x + c * y
        rho = e[0][0]
        for i in range(1, m):
            if e[i][i] > rho:
                rho = e[i][i]
        if rho > 2.0 * r:
            cut = 2.0 * r / rho
            for i in range(m):
                d[i] = d[i] * cut
    # the spring-damper, or on a force axis the setpoint with its damper; pos: the
    # position axes' share (friction's torque direction)
    for i in range(n):
        x = vel[i]
        if mask[i]:
            f[i] = force[i] - d[i] * x
            pos[i] = 0.0
        else:
            f[i] = k[i] * (att[i] - pose[i]) + d[i] * (attv[i] - x)
            pos[i] = f[i]
    # the tool axis's tilt from its held direction, (z × z_hold) x and y (world)
    zx, zy, zz = R[0][2], R[1][2], R[2][2]
    for i in range(n, m):
        x = 0.0
        for j in range(nv):
            x += jc[i][j] * dq[j]
        tilt = zy * zh[2] - zz * zh[1] if i == n else zz * zh[0] - zx * zh[2]
        f[i] = k[i] * tilt - d[i] * x
        pos[i] = f[i]
    s = 1.0    # within_limits: the largest share s of the law's torque within every limit
    for j in range(nv):
        t = 0.0
        tp = 0.0
        for i in range(m):
            t += jc[i][j] * f[i]
            tp += jc[i][j] * pos[i]
        # the compensation kept: gravity and friction, blended from the net load's
        # direction (the load held from when the joint last moved) to the velocity's
        w = dq[j]
        h = load[j] if abs(w) > speed else held[j]
        held[j] = h
        x = abs(h) - jp[0][j]
        x = x if x > 0.0 else 0.0
        sh = 1.0 if h > 0.0 else -1.0 if h < 0.0 else 0.0 if h == 0.0 else h
        th = math.tanh((tp + sh * x) * jp[1][j])
        u = abs(w) * inv
        u = 1.0 if u > 1.0 else u
        sw = 1.0 if w > 0.0 else -1.0 if w < 0.0 else 0.0 if w == 0.0 else w
        kept = g[j] + jp[2][j] * (th + u * (sw - th))
        e[0][j], e[1][j] = t, kept     # kept for the second pass (e is free again)
        s = limit_share(s, t, kept, jp[3][j])
    s = s if s > 0.0 else 0.0
    for j in range(nv):
        t, kept, lim = e[0][j], e[1][j], jp[3][j]
        x = t + kept if s == 1.0 else kept + s * t
        out[j] = lim if x > lim else -lim if x < -lim else x   # the clip; NaN stays NaN


LAW = kernel(law_step, helpers=(limit_share,), signature=lambda t: t.void(*arrays(
    t, "r2 r2 r2 r1 r1 r1 r1 r1 r1 b1 r1 r1 r2 r1 r1 r1 w1 r1 r2 w2 w2 w2 w2 w2 w1")))
