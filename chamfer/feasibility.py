"""What a task asks of a robot, against what the robot has at the task's start pose.

``RobotAtPose`` measures the robot where the task starts: the force it can exert along
each task axis (effort limits, less the gravity and friction compensation the law adds,
through Jᵀ), the tool's turning room before its wrist's limits, and the travel it has
along each axis before a joint limit or the arm's full stretch. Those are the values a
task file reads as ``{robot: name}`` (automata/robot_values.py) and what ``check``
compares each state's behaviour with.

``check`` walks every state's behaviour: its force setpoints and what its skill asks
(``DEMANDS``: one function per skill, giving ``Demand``s; a new skill adds one line).
A demand beyond the robot is an error, one within ``WARN_FRACTION`` of it a warning;
each names the file, line and column where the value is written.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np
import pinocchio as pin

from chamfer.automata.expressions import conjuncts
from chamfer.automata.robot_values import AXES as LINEAR, ROBOT_VALUES
from chamfer.automata.schema import Loc
from chamfer.automata.signals import signal_kinds
from chamfer.skills import REGISTRY as SKILLS

from .clips import clip_entries
from .robots import resolve
from .safety import Limits
from .summary import in_units

WARN_FRACTION = 0.9  # a demand above this share of what the robot has is a warning
TRAVEL_STEP = 0.005  # m, the reach walk's step
SUPERVISOR = Limits()
MAX_TRAVEL = SUPERVISOR.workspace  # m: the supervisor's box; no need to look further


@dataclass(frozen=True)
class Limit:
    """What the robot has one way along one axis, and which joint ends it."""

    value: float
    joint: int | None
    why: str  # e.g. "joint_3 at its 10 N·m limit"


class RobotAtPose:
    """The robot at rest at joint positions ``q`` (the task's start pose)."""

    def __init__(self, robot, kin, q):
        self.name = getattr(getattr(robot, "description", None), "name", None) or type(robot).__name__.lower()
        self.model = model = robot.model
        self.kin = kin
        self.q = np.array(q, float)
        self.axes = tuple(robot.axes)
        self.joints = list(getattr(getattr(robot, "description", None), "joints", None)
                           or [f"joint {k + 1}" for k in range(model.nv)])
        self.prismatic = [j.shortname().startswith("JointModelP") for j in model.joints[1:]]
        kin.update(self.q, np.zeros(model.nv))
        self.J = kin.J.copy()  # task axes x joints, task frame
        self.pose = kin.pose.copy()
        data = model.createData()
        self.gravity = pin.computeGeneralizedGravity(model, data, self.q).copy()
        self.effort = np.asarray(robot.effort_limit, float)
        self.friction = np.abs(np.asarray(robot.friction, float))
        lo = np.asarray(model.lowerPositionLimit, float)
        hi = np.asarray(model.upperPositionLimit, float)
        finite = np.isfinite(lo) & np.isfinite(hi)
        margin = SUPERVISOR.joint_margin * np.where(finite, hi - lo, 0.0)
        self.lo, self.hi = np.where(finite, lo + margin, -np.inf), np.where(finite, hi - margin, np.inf)
        self._travel: dict[tuple[str, int], Limit] = {}
        self.dt = float(getattr(robot, "dt", 1e-3))  # s, the control period
        # the law the robot runs for the one a task names (the Kinova runs its own)
        self.laws = dict(getattr(robot, "laws", None) or {})
        # task-space mobility J H^-1 J^T (inverse task-space inertia) of the law's model
        self.mobility = self.J @ np.linalg.solve(pin.crba(model, data, self.q), self.J.T)

    # -- force ------------------------------------------------------------------
    def max_force(self, axis: str, sign: int) -> Limit:
        """The largest force (torque about rz) the arm can exert along ``sign`` x
        ``axis``, held at the start pose: every joint's |Jᵀ f + g| + F within its limit."""
        a = self.axes.index(axis)
        col = sign * self.J[a]
        best, joint = math.inf, None
        for k, (j, g, lim, fr) in enumerate(zip(col, self.gravity, self.effort, self.friction)):
            if abs(j) < 1e-9:
                continue
            room = lim - fr - (g if j > 0 else -g)
            f = max(room, 0.0) / abs(j)
            if f < best:
                best, joint = f, k
        if joint is None:
            return Limit(math.inf, None, "no joint moves it")
        unit = "N" if self.prismatic[joint] else "N·m"
        return Limit(best, joint, f"{self.joints[joint]} at its {self.effort[joint]:.3g} {unit} limit")

    # -- turning room -----------------------------------------------------------
    def wrist(self) -> int | None:
        """The joint that turns the tool in place: most yaw per metre of tool travel
        (a SCARA's j1 and j2 turn it too, but carry it round)."""
        if "rz" not in self.axes:
            return None
        J = self.J
        lin = [i for i, a in enumerate(self.axes) if a in LINEAR]
        travel = np.linalg.norm(J[lin], axis=0)
        return int(np.argmax(np.abs(J[self.axes.index("rz")]) / (travel + 1e-3)))

    def rz_room(self, sign: int) -> Limit:
        """The tool's turn about z (sign: +1 up, -1 down) before its wrist reaches the
        supervisor's joint margin."""
        k = self.wrist()
        if k is None:
            return Limit(0.0, None, "the robot has no rz axis")
        rate = float(self.J[self.axes.index("rz"), k])
        if rate == 0.0:
            return Limit(0.0, k, f"{self.joints[k]} does not turn the tool here")
        toward_hi = (sign > 0) == (rate > 0)
        room = (self.hi[k] - self.q[k]) if toward_hi else (self.q[k] - self.lo[k])
        lim = math.degrees(model_limit(self.model, k, toward_hi))
        return Limit(max(room, 0.0) / abs(rate), k, f"{self.joints[k]} at its {lim:.0f} deg limit")

    # -- travel -----------------------------------------------------------------
    def travel(self, axis: str, sign: int) -> Limit:
        """How far the tool moves from the start pose along ``sign`` x ``axis`` (task
        frame, the other task coordinates and the tool's tilt held) before a joint
        reaches its margin or the arm cannot follow (up to MAX_TRAVEL)."""
        key = (axis, sign)
        if key not in self._travel:
            self._travel[key] = self._walk(axis, sign)
        return self._travel[key]

    def _walk(self, axis: str, sign: int) -> Limit:
        model, kin = self.model, self.kin
        data = model.createData()
        fid = kin.fid
        pin.framesForwardKinematics(model, data, self.q)
        start = data.oMf[fid].copy()
        rows = list(kin.rows) + [r for r in (3, 4) if r not in kin.rows and model.nv >= 6]
        step = np.zeros(3)
        step[LINEAR.index(axis)] = sign * TRAVEL_STEP
        step = kin.frame.R @ step
        q = self.q.copy()
        s, why, joint = 0.0, "the workspace's 0.25 m", None
        while s < MAX_TRAVEL - 1e-12:
            target = pin.SE3(start.rotation, start.translation + step * ((s + TRAVEL_STEP) / TRAVEL_STEP))
            ok = False
            for _ in range(50):
                pin.framesForwardKinematics(model, data, q)
                err = pin.log6(data.oMf[fid].actInv(target))
                e6 = np.concatenate([data.oMf[fid].rotation @ err.linear, data.oMf[fid].rotation @ err.angular])
                e = e6[rows]
                if e @ e < 1e-12:  # 1 µm, 1 µrad
                    ok = True
                    break
                J = pin.computeFrameJacobian(model, data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)[rows]
                q = q + J.T @ np.linalg.solve(J @ J.T + 1e-8 * np.eye(len(rows)), e)
            if not ok:
                why = "the arm's full stretch"
                break
            out = (q < self.lo) | (q > self.hi)
            if out.any():
                joint = int(np.argmax(out))
                lim = model_limit(model, joint, bool(q[joint] > self.hi[joint]))
                unit, scale = ("mm", 1e3) if self.prismatic[joint] else ("deg", 180 / math.pi)
                why = f"{self.joints[joint]} at its {lim * scale:.0f} {unit} limit"
                break
            s += TRAVEL_STEP
        return Limit(s, joint, why)

    # -- stiffness --------------------------------------------------------------
    def max_stiffness(self, axis: str) -> float:
        """The stiffness along (about) ``axis`` an explicit loop at the robot's step keeps
        stable on the arm's apparent task inertia here: K <= (κ/dt)² / (4 a), a the
        axis's entry of J M⁻¹ Jᵀ (controllers/current_impedance.py ``_gains``)."""
        from chamfer.controllers.current_impedance import STABILITY

        i = self.axes.index(axis)
        a = float(self.mobility[i, i])
        r = STABILITY / self.dt
        return math.inf if a <= 0.0 else 0.25 * r * r / a

    # -- the values a task file reads -------------------------------------------
    def value(self, name: str) -> float:
        """A ``{robot: name}`` value (automata/robot_values.py)."""
        if name not in ROBOT_VALUES:
            raise KeyError(name)
        parts = name.split(".")
        ways = {"up": (1,), "down": (-1,)}.get(parts[-1], (1, -1))
        if parts[0] == "rz_range":
            return min(self.rz_room(s).value for s in ways)
        if parts[0] == "max_force":
            return min(self.max_force(parts[1], s).value for s in ways)
        if parts[0] == "max_stiffness":
            return self.max_stiffness(parts[1])
        axes = LINEAR if len(parts) == 1 else (parts[1],)
        return min(self.travel(a, s).value for a in axes for s in ways if a in self.axes)


def model_limit(model, k: int, upper: bool) -> float:
    return float((model.upperPositionLimit if upper else model.lowerPositionLimit)[k])


# ---------------------------------------------------------------------------- demands
@dataclass(frozen=True)
class Demand:
    """One thing a state's behaviour asks: ``kind`` force (along ``axis``, signed),
    turn (a task-frame rz to reach, absolute), travel (metres along ``axis``, signed,
    from the start pose) or reach (a radius, metres along each of ±x and ±y)."""

    kind: str
    axis: str
    value: float
    loc: Loc | None
    what: str
    guarded: bool = False  # asked only behind an ``if:`` the start pose cannot judge: a warning at most


Params = Callable[[str], "float | None"]  # a parameter's value at the start pose, or None
DemandFn = Callable[[Params, "object"], list]

DEMANDS: dict[str, DemandFn] = {}


def demands(skill: str):
    """Register what a skill asks of the robot: ``fn(p, b) -> [Demand]``, ``p(name)`` a
    parameter's value (None where it depends on the run), ``b`` the BehaviourSpec."""
    def deco(fn):
        DEMANDS[skill] = fn
        return fn
    return deco


def _loc(b, key):
    return b.locs.get(key, b.loc)


@demands("press")
def _press(p, b):
    axis, f = b.params.get("axis", "z"), p("force")
    return [] if f is None else [Demand("force", axis, f, _loc(b, "params.force"), "press force")]


def _turns(b, lo, hi, what_lo, what_hi, key_lo, key_hi):
    out = []
    if lo is not None:
        out.append(Demand("turn", "rz", lo, _loc(b, key_lo), what_lo))
    if hi is not None:
        out.append(Demand("turn", "rz", hi, _loc(b, key_hi), what_hi))
    return out


def _radius(b, r, key, what):
    return [] if r is None else [Demand("reach", "xy", r, _loc(b, key), what)]


@demands("twist_spiral")
def _twist(p, b):
    out = _turns(b, p("rz_min"), p("rz_max"), "twist_spiral rz_min", "twist_spiral rz_max",
                 "params.rz_min", "params.rz_max")
    return out + _radius(b, p("max_radius"), "params.max_radius", "spiral radius")


@demands("spiral")
def _spiral(p, b):
    return _radius(b, p("max_radius"), "params.max_radius", "spiral radius")


@demands("rotational_search")
def _rotational(p, b):
    h, amp = p("heading"), p("amplitude") or 0.0
    out = [] if h is None else _turns(b, h - amp, h + amp, "rotational_search band",
                                      "rotational_search band", "params.heading", "params.heading")
    return out + _radius(b, p("max_half_side"), "params.max_half_side", "search rectangle")


@demands("gear_hunt")
def _gear(p, b):
    """+forward, -back pitches from the start, drifting by their difference a cycle until
    max_turn: the extremes are the first forward stroke and max_turn the way it drifts."""
    t, rz, f, bk = p("max_turn"), p("@rz"), p("forward"), p("back")
    pitch = p("pitch")
    if t is None or pitch is None or f is None or bk is None:
        return []
    up = t if f > bk else min(f * pitch, t)
    down = t if bk > f else min(max(bk - f, 0.0) * pitch, t)
    return _turns(b, rz - down if down else None, rz + up, "gear_hunt turn", "gear_hunt turn",
                  "params.max_turn", "params.max_turn" if f > bk else "params.forward")


@demands("screw_insert")
def _screw(p, b):
    d, t, rz = p("depth"), p("turn"), p("@rz")
    out = [] if d is None else [Demand("travel", "z", -d, _loc(b, "params.depth"), "screw depth")]
    return out + ([] if t is None else [Demand("turn", "rz", rz + t, _loc(b, "params.turn"), "screw turn")])


# ----------------------------------------------------------------------------- check
@dataclass(frozen=True)
class Finding:
    level: str  # "error" | "warning"
    loc: Loc | None
    message: str

    def __str__(self) -> str:
        where = f"{self.loc.file}:{self.loc.line}:{self.loc.col}: " if self.loc else ""
        return where + ("warning: " if self.level == "warning" else "") + self.message


def task_demands(task, at: RobotAtPose) -> list[Demand]:
    """Every state's force setpoints and its skill's demands, its parameters evaluated
    with the variables' initial values, and again with each value an action gives a
    variable that the check can know (``push = 200 N``, behind an ``if:`` too: ``_assigned``).
    A parameter that reads a signal (``heading: rz + ...``) is left out: where it points
    depends on where the run has gone."""
    env = _start_env(task, at)
    alternatives = [({**env, a.target: v}, a.text.strip() + (f" (if {guard})" if guard else ""), guard is not None)
                    for a, v, guard in _assigned(task, env, at)]
    out = []
    for st in task.all_states().values():
        b = st.behaviour
        if b is None:
            continue
        for axis, f in b.force.items():
            f = _value(f, env)  # an expression over variables: its value at the start
            if f is not None:
                out.append(Demand("force", axis, f, _loc(b, f"force.{axis}"), "force setpoint"))
        fn = DEMANDS.get(b.skill) if b.skill else None
        if fn is not None:
            base = fn(_evaluator(b, env), b)
            out.extend(base)
            for alt, text, guarded in alternatives:  # what the same parameter asks after ``text``
                out.extend(replace(d, what=f"with {text}, {d.what}", guarded=guarded)
                           for d in fn(_evaluator(b, alt), b) if d not in base)
    return list(dict.fromkeys(out))


def _assigned(task, env, at) -> list[tuple]:
    """Each action (``entry:``, ``exit:``, a transition's ``do:``) that gives a variable a
    value the check can know: its right side reads only variables no action changes
    (``push = 200 N``), with that value where it differs from the one ``env`` starts
    with, and the text of the ``if:`` it waits behind where the start pose cannot judge
    it (None where there is none, or the start pose makes it true). A guard false at the
    start pose (``_guard``) leaves its value out: the maze's half turn goes the way the
    wrist has room (``rz_room_up < rz_room_down``), not the other."""
    states = task.all_states().values()
    actions = [(a, None) for st in states for a in st.entry + st.exit]
    actions += [(a, tr.guard) for st in states for tr in st.transitions for a in tr.actions]
    assigns = [(a, g) for a, g in actions if getattr(a, "expr", None) is not None]
    fixed = env.keys() - {a.target for a, _ in assigns} - {"@"}
    known = _known_at_start(env, fixed, at)
    names = {**signal_kinds(task.axes), **task.variable_kinds}
    out = []
    for a, guard in assigns:
        if a.expr.names <= fixed:
            v = _value(a.expr, env)
            verdict = True if guard is None else _guard(guard, known, names)
            if v is not None and v != env.get(a.target) and verdict is not False:
                out.append((a, v, None if verdict else guard.text.strip()))
    return out


def _known_at_start(env, fixed, at) -> dict:
    """What a guard may read that the check knows at the start pose: the variables no
    action changes, the pose and the wrist's room there (``rz_room_up``/``_down``), as
    every parameter is judged there; not the forces and speeds of contact."""
    known = {n: env[n] for n in fixed}
    known.update(env["@"])
    if "rz" in at.axes and hasattr(at, "rz_room"):
        known["rz_room_up"], known["rz_room_down"] = at.rz_room(1).value, at.rz_room(-1).value
    return known


def _guard(guard, known: dict, names: dict) -> bool | None:
    """A guard at the start pose: False where an operand of its top-level ``and`` that
    reads only ``known`` names is false there, True where every operand is known and
    true, None (the run decides) otherwise."""
    verdict = True
    for part in conjuncts(guard, names):
        if not part.names <= known.keys():
            verdict = None
            continue
        try:
            if not part.fn(known):
                return False
        except (ArithmeticError, TypeError, ValueError):
            verdict = None
    return verdict


def _start_env(task, at: RobotAtPose) -> dict:
    """The variables as the program starts on ``at`` (its robot values measured there),
    and the start pose as ``env["@"]``."""
    env = dict(task.variables)
    for var, name in task.robot_variables.items():
        env[var] = at.value(name)
    _enter_initial(task, env)
    env["@"] = dict(zip(at.axes, at.pose.tolist()))
    return env


def _value(v, env) -> float | None:
    """A plain value, or an expression evaluated with ``env``, as a finite float; None
    where it reads what only the run knows (a signal), cannot be evaluated or is not a
    finite number."""
    if callable(v):
        if not v.names <= env.keys():
            return None
        try:
            v = v(env)
        except (ArithmeticError, TypeError, ValueError):
            return None
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else None


def _enter_initial(task, env) -> None:
    """The variables as the program starts: the initial states' ``entry:`` assignments
    that read only variables (``turn = min(turn, wrist - 14 deg)``) applied to ``env``."""
    states = task.all_states()
    name = task.initial
    while name is not None:
        st = states[name]
        for a in st.entry:
            expr = getattr(a, "expr", None)
            if expr is not None and expr.names <= env.keys():
                try:
                    a.apply(env)
                except (ArithmeticError, TypeError, ValueError):
                    pass
        name = st.initial


def _evaluator(b, env) -> Params:
    def p(name):
        if name.startswith("@"):  # a start-pose coordinate
            return env["@"].get(name[1:])
        v = b.params.get(name)
        if v is None:
            v = SKILLS[b.skill].params[name].default
        return _value(v, env)
    return p


def check(task, at: RobotAtPose) -> list[Finding]:
    """The task's demands against the robot at its start pose, errors first."""
    found: dict[tuple, Finding] = {}
    for f in (_start_pose(task, at) + _nac_stability(task, at) + _law_params(task, at) + _gain_signs(task, at)
              + _clipped_as_written(task, at)):
        found[(f.loc, f.message)] = f
    for d in task_demands(task, at):
        f = CHECKS[d.kind](d, at)
        if f is not None and d.guarded and f.level == "error":
            f = replace(f, level="warning")  # the run's guard may never let it be asked
        if f is not None:
            found.setdefault((d.loc, f.message), f)
    return sorted(found.values(), key=lambda f: (f.level != "error",))


def _level(asked: float, have: float) -> str | None:
    if asked > have + 1e-9:
        return "error"
    if asked > WARN_FRACTION * have:
        return "warning"
    return None


def _force(d: Demand, at: RobotAtPose):
    if d.axis not in at.axes or d.value == 0:
        return None
    lim = at.max_force(d.axis, 1 if d.value > 0 else -1)
    level = _level(abs(d.value), lim.value)
    cap = SUPERVISOR.max_force
    if not d.axis.startswith("r") and abs(d.value) >= cap * WARN_FRACTION and cap < lim.value:
        # the arm could, but a steady contact force at the supervisor's limit faults the run
        lim = Limit(cap, None, f"the supervisor's {cap:.0f} N contact-force limit")
        level = "error" if abs(d.value) >= cap else "warning"
    if level is None:
        return None
    unit, along = ("N·m", "about") if d.axis.startswith("r") else ("N", "along")
    sign = "+" if d.value > 0 else "-"
    return Finding(level, d.loc, f"{d.what} {abs(d.value):.3g} {unit} {along} {sign}{d.axis}, the "
                                 f"{at.name} can exert at most {lim.value:.3g} {unit} here ({lim.why})")


def _turn(d: Demand, at: RobotAtPose):
    if "rz" not in at.axes:
        return None
    rz0 = at.pose[at.axes.index("rz")]
    delta = d.value - rz0
    if abs(delta) < 1e-9:
        return None
    lim = at.rz_room(1 if delta > 0 else -1)
    level = _level(abs(delta), lim.value)
    if level is None:
        return None
    return Finding(level, d.loc, f"{d.what} {math.degrees(d.value):.0f} deg is a turn of "
                                 f"{math.degrees(delta):+.0f} deg from the start pose, the {at.name} "
                                 f"has {math.degrees(lim.value):.0f} deg that way ({lim.why})")


def _travel(d: Demand, at: RobotAtPose):
    if d.axis not in at.axes or d.value == 0:
        return None
    sign = 1 if d.value > 0 else -1
    lim = at.travel(d.axis, sign)
    level = _level(abs(d.value), lim.value)
    if level is None:
        return None
    return Finding(level, d.loc, f"{d.what} {abs(d.value) * 1e3:.0f} mm along {'+-'[sign < 0]}{d.axis}, "
                                 f"the {at.name} reaches {lim.value * 1e3:.0f} mm that way from the "
                                 f"start pose ({lim.why})")


def _reach(d: Demand, at: RobotAtPose):
    """One radius asked along ±x and ±y: one finding, at the direction with the least
    room, the other directions short of it listed after it."""
    short = []
    for axis in (a for a in ("x", "y") if a in at.axes):
        for sign in (1, -1):
            lim = at.travel(axis, sign)
            level = _level(abs(d.value), lim.value)
            if level is not None:
                short.append((lim.value, f"{'+-'[sign < 0]}{axis}", lim.why, level))
    if not short:
        return None
    short.sort(key=lambda w: w[0])
    (room, way, why, _), rest = short[0], short[1:]
    msg = (f"{d.what} {abs(d.value) * 1e3:.0f} mm, the {at.name} reaches {room * 1e3:.0f} mm along "
           f"{way} from the start pose ({why})")
    if rest:  # grouped as they end: "250 mm along -x, +y, -y (the workspace's 0.25 m)"
        groups: dict[tuple, list[str]] = {}
        for r, w, y, _ in rest:
            groups.setdefault((round(r * 1e3), y), []).append(w)
        msg += "; " + "; ".join(f"{mm} mm along {', '.join(ws)} ({y})" for (mm, y), ws in groups.items())
    level = "error" if any(w[3] == "error" for w in short) else "warning"
    return Finding(level, d.loc, msg)


CHECKS: dict[str, Callable[[Demand, RobotAtPose], "Finding | None"]] = {
    "force": _force, "turn": _turn, "travel": _travel, "reach": _reach}


def _law_params(task, at: RobotAtPose) -> list[Finding]:
    """The task's law parameters under the law the robot runs it as: a robot that runs
    ``nac`` as another law (the Kinova: ``current_impedance``, hardware/kinova.py) would
    drop a parameter that law does not have; each such one is an error where it is
    written. Parameters the two laws share (the friction compensation's) carry over."""
    from chamfer import laws

    spec = task.controller
    runs = at.laws.get(spec.type, spec.type)
    if runs == spec.type:
        return []
    has = laws.params_of(runs)
    return [Finding("error", spec.locs.get(k, spec.loc),
                    f"controller parameter {k!r} of {spec.type!r} has no meaning on the {at.name}, "
                    f"which runs {spec.type!r} as {runs!r} (its parameters: {', '.join(has)})")
            for k in spec.params if k not in has]


def _start_pose(task, at: RobotAtPose) -> list[Finding]:
    """The start pose itself: every joint inside the supervisor's margin."""
    out = (at.q < at.lo) | (at.q > at.hi)
    if not out.any():
        return []
    k = int(np.argmax(out))
    loc = task.locs.get("start")
    return [Finding("error", loc, f"the start pose puts {at.joints[k]} at its limit on the {at.name}")]


def measure(task, robot: str | None = None, seed: int | None = None,
            scene_params: dict | None = None) -> RobotAtPose:
    """Build ``robot`` (default: the task's) in process at the task's start pose, as a
    run would, and measure it there. A real arm is measured on its simulated twin: the
    same model and start pose, nothing connected. The world is built without its display
    meshes and the robot without compiling its kernels: both would cost a command about
    two seconds of CPU (trimesh's and numba's imports) for one look at the start pose."""
    from chamfer.controllers import Kinematics
    from chamfer.hardware import ROBOTS
    from chamfer.scenes import display

    from . import jit
    from .run import task_world

    with display.without_meshes(), jit.plain():
        frame, scene, start = task_world(task, task.scene.seed if seed is None else seed, scene_params)
        r = ROBOTS[robot or task.robot](scene, start)
        try:
            kin = Kinematics(r.model, r.tool_frame, r.axis_rows, frame)
            return RobotAtPose(r, kin, r.read().q)
        finally:
            r.close()


def refused(task, robot: str | None = None, seed: int | None = None,
            scene_params: dict | None = None, strict: bool = False) -> tuple[list[str], list[str]]:
    """``check`` on the robot built for ``task``: (errors, warnings) as printable lines;
    with ``strict`` the warnings count as errors. A robot that cannot be built at the
    start pose at all is one error at the task's ``start``."""
    try:
        at = measure(task, robot, seed, scene_params)
    except ValueError as e:  # the start pose out of reach
        loc = task.locs.get("start") or task.locs.get("scene")
        return [str(Finding("error", loc, f"{robot or task.robot}: {e}"))], []
    found = check(task, at)
    errors = [str(f) for f in found if f.level == "error" or strict]
    warnings = [str(f) for f in found if f.level == "warning" and not strict]
    return errors, warnings


# ------------------------------------------------------------- NAC's model, per tick
def model_growth(at: RobotAtPose, stiffness, damping) -> float:
    """The spectral radius of one tick of NAC's simulated model (004 eqs. 4.2-4.3, as
    controllers/nac.py integrates them: velocity first, then position) about the start
    pose, driven by springs ``stiffness`` and dampers ``damping`` (per task axis):

        v' = v - dt A (K x + D v),   x' = x + dt v',   A = J H^-1 J^T

    Below 1 the model settles; at 1 or above it grows every tick, and the robot that
    tracks it with stiff servos follows it out (a scalar axis of mass m: stable while
    d dt / m < 2 and (k dt^2 + 2 d dt) / m < 4)."""
    n, dt, A = len(at.axes), at.dt, at.mobility
    K, D, eye = np.diag(stiffness), np.diag(damping), np.eye(len(at.axes))
    top = np.hstack([eye - dt * A @ D, -dt * A @ K])
    step = np.vstack([top, np.hstack([dt * top[:, :n], eye + dt * top[:, n:]])])
    return float(np.max(np.abs(np.linalg.eigvals(step))))


def stable_bound(at: RobotAtPose, stiffness, damping, axis: int, which: str) -> float:
    """The largest ``which`` (stiffness or damping) on ``axis``, the others as given, at
    which the model is still stable (bisection on model_growth)."""
    gains = {"stiffness": np.array(stiffness, float), "damping": np.array(damping, float)}
    lo, hi = 0.0, float(gains[which][axis])
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        gains[which][axis] = mid
        if model_growth(at, gains["stiffness"], gains["damping"]) < 1.0:
            lo = mid
        else:
            hi = mid
    return lo


def _laws(task, at: RobotAtPose) -> dict[str, str]:
    """The law each state runs under: its own ``controller:``, its parent's, the task's,
    as the robot runs it."""
    out = {}

    def walk(st, law):
        law = st.controller or law
        out[st.name] = at.laws.get(law, law)
        for child in st.states.values():
            walk(child, law)
    for st in task.states.values():
        walk(st, task.controller.type)
    return out


def _nac_stability(task, at: RobotAtPose) -> list[Finding]:
    """Every spring-damper NAC's model runs with (the task's, which the fault hold uses
    too, and each NAC state's), refused where one tick of the model grows it. A gain
    written as an expression is checked at its value at the start pose; one that reads
    a signal, not at all."""
    c = task.controller
    env = _start_env(task, at)
    out = []
    nac = at.laws.get(c.type, c.type) == "nac"
    sets = [(None, c.stiffness, c.damping, c.locs, c.loc)] if nac else []
    laws = _laws(task, at)
    for st in task.all_states().values():
        b = st.behaviour
        if b is None or laws[st.name] != "nac" or not (b.stiffness or b.damping):
            continue
        sets.append((st.name, c.stiffness | b.stiffness, c.damping | b.damping, b.locs, b.loc))
    for state, stiffness, damping, locs, loc in sets:
        k = [_value(stiffness[a], env) for a in at.axes]
        d = [_value(damping[a], env) for a in at.axes]
        if None in k or None in d or model_growth(at, k, d) < 1.0:
            continue
        key, finding = _unstable(at, state, k, d, locs, loc)
        if state is not None and out and key not in locs:
            continue  # the controller's own value, inherited: said once, where it is written
        out.append(finding)
    return out


def _gain_signs(task, at: RobotAtPose) -> list[Finding]:
    """A behaviour's stiffness, damping or spring cap written as an expression whose value
    at the start pose is not positive: entering its state would fault the run (a spring
    of zero holds nothing, docs/robots.md). A warning, at the expression: its state's own
    ``entry:`` runs first and may change what it reads."""
    env = _start_env(task, at)
    out = []
    for st in task.all_states().values():
        b = st.behaviour
        for sect in ("stiffness", "damping", "max_spring_force"):
            for axis, e in (getattr(b, sect) if b is not None else {}).items():
                v = _value(e, env) if callable(e) else None
                if v is not None and v <= 0:
                    out.append(Finding("warning", b.locs.get(f"{sect}.{axis}", b.loc),
                                       f"state {st.name!r}: {axis} {sect} {e.text.strip()} is {v:g} at the start "
                                       f"pose, not positive: entering it would fault the run"))
    return out


def _clipped_as_written(task, at: RobotAtPose) -> list[Finding]:
    """A variable whose value as written a state's ``entry:`` clips at once at the start
    pose: the entry is ``v = min(v, ...)`` (or ``max``), no other action sets ``v``, and
    its bound, read there, is beyond the value written (``press: 200 N`` with ``press =
    min(press, 0.5 * min(push_x, push_y))``: 26.66 N on the AdeptOne). The written value
    never runs, and what reads it (a detector's threshold, a setpoint) was judged by it.
    Judged on the task's own robot only: on another a binding clip is the file adapting
    to that robot (multi_tier's 20 N press is 9.27 N on the Gen3 Lite). A warning, at
    the state."""
    if at.name != resolve(task.robot).name:
        return []
    env = dict(task.variables)
    for var, name in task.robot_variables.items():
        env[var] = at.value(name)
    out = []
    for st, a in clip_entries(task):
        v = env.get(a.target)
        if not (isinstance(v, float) and math.isfinite(v)):
            continue
        clipped = _value(a.expr, env)
        if clipped is None or clipped == v:
            continue
        kind = task.variable_kinds.get(a.target, "")
        out.append(Finding("warning", st.loc,
                           f"state {st.name!r}: its entry {a.text.strip()!r} makes {a.target} "
                           f"{in_units(clipped, kind)} where it is written {in_units(v, kind)} (the {at.name} at the "
                           f"start pose): the value as written never runs"))
    return out


def clips_as_written(task) -> list[str]:
    """``chamfer validate`` without ``--robot``: the clip warning above, on the task's own
    robot at its start pose (which gives the values a clip's bound reads). The robot is
    built only for a file that has such an entry; one that cannot be built is left to the
    run (and to ``--robot``), which report it."""
    if not clip_entries(task):
        return []
    try:
        at = measure(task)
    except (KeyError, ValueError, RuntimeError, OSError):
        return []
    return [str(f) for f in _clipped_as_written(task, at)]


def _unstable(at, state, k, d, locs, loc) -> tuple[str, Finding]:
    """The gain that makes the model grow (the axis using most of its scalar bound) and
    the finding that gives its bound: ("damping.z", finding)."""
    A, dt = np.diag(at.mobility), at.dt
    use = [A[i] * max(d[i] * dt / 2, (k[i] * dt * dt + 2 * d[i] * dt) / 4) for i in range(len(k))]
    i = int(np.argmax(use))
    axis = at.axes[i]
    which = "damping" if 2 * d[i] * dt >= k[i] * dt * dt else "stiffness"
    bound = stable_bound(at, k, d, i, which)
    rot = axis.startswith("r")
    unit = {("damping", False): "N·s/m", ("damping", True): "N·m·s/rad",
            ("stiffness", False): "N/m", ("stiffness", True): "N·m/rad"}[which, rot]
    value = (d if which == "damping" else k)[i]
    where = f"state {state!r}" if state else "the controller"
    return f"{which}.{axis}", Finding("error", locs.get(f"{which}.{axis}", loc),
                   f"{where}: {axis} {which} {value:g} {unit} makes NAC's model unstable at the "
                   f"{at.dt * 1e3:g} ms tick (004 eq. 4.3 integrated per tick): on the {at.name} "
                   f"at the start pose it must stay below {bound:.3g} {unit}")
