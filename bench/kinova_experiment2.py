"""002's experiment 2 (§5.2, §6.2) replayed on the simulated Gen3 Lite (printed table).

    python bench/kinova_experiment2.py [--passes 4] [--arm 0 | --arms 0-5] [--velocity-noise 0.003]
                                       [--no-load] [--frictionless]

The arm (the simulated arm ``--arm``, with the calibration scenes/kinova_calibration.yaml
holds for it, or calibrated first when the file is another arm's) tracks a target moving on half a circle of radius 0.315 m about its base
axis at the height of 002's preferred pose (Table 5.1), 9 s from end to end with 2 s
stops at both ends and in the middle (Table 5.3: ~0.1 m/s). A spring, slack within
0.26 m of a pulley 0.145 m in front of the base, pulls the gripper back when the target
takes it further: 0.01, 0.04 and 0.12 N/mm. The law is current_impedance on position
only (x, y, z), 002 Table 5.2's gains: K = 40 N/m, D = 3 N s/m, nullspace 0.2 N m/rad,
0.1 N m s/rad to the Table 5.1 posture; joint 6 (it cannot move the tip) held by its
posture spring, as 002 locked it. Unlike 002 the target's velocity and acceleration
are fed forward (002 set them to 0 "for simplicity"), and friction is compensated in
the direction of the net load, the law's torque plus the one the observer saw the
environment apply (``--no-load``: 002's, the law's torque alone).

Reported per spring: mean / max tracking error while the gripper is inside the slack
circle (no interaction), and the stiffness: spring force against the position error
along the spring, fitted over the samples where the spring is stretched (002 Fig. 6.4:
0.0419 N/mm for 0.04 commanded), with the real-time factor.
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from chamfer.controllers import REGISTRY, Behaviour, Kinematics, TaskFrame
from chamfer.hardware.kinova import XML_PATH, Kinova, describe_kinova, load_calibration
from chamfer.hardware.kinova_plant import ArmTruth, KinovaPlant

POSTURE = np.radians([0, -20, 100, -90, -60, 0])    # 002 Table 5.1
RADIUS, SLACK, PULLEY_D = 0.315, 0.260, 0.145       # Table 5.3
SEGMENT, STOP, RAMP = 4.5, 2.0, 0.5                 # s: half of the 9 s traverse; stops
SPRINGS = (10.0, 40.0, 120.0)                       # N/m = 0.01, 0.04, 0.12 N/mm
K, D = 40.0, 3.0                                    # Table 5.2
DIAG = None


class Target:
    """Azimuth profile: from the start pose to -90 deg, then passes -90 -> 0 -> 90 -> 0 ...
    each segment trapezoidal in angular speed, stops between."""

    def __init__(self, z: float, a_start: float, passes: int):
        self.z = z
        legs = [(a_start, -math.pi / 2)]
        a = -math.pi / 2
        for p in range(passes):
            sign = 1 if p % 2 == 0 else -1
            for _ in range(2):
                legs.append((a, a + sign * math.pi / 2))
                a += sign * math.pi / 2
        self.legs = legs
        self.duration = len(legs) * (SEGMENT + STOP)

    def __call__(self, t: float):
        k = min(int(t // (SEGMENT + STOP)), len(self.legs) - 1)
        a0, a1 = self.legs[k]
        tl = t - k * (SEGMENT + STOP)
        # trapezoid in speed: ramps of RAMP, cruise w so that the leg takes SEGMENT
        w = (a1 - a0) / (SEGMENT - RAMP)
        if tl >= SEGMENT:
            a, da, dda = a1, 0.0, 0.0
        elif tl < RAMP:
            a, da, dda = a0 + 0.5 * w * tl * tl / RAMP, w * tl / RAMP, w / RAMP
        elif tl > SEGMENT - RAMP:
            r = SEGMENT - tl
            a, da, dda = a1 - 0.5 * w * r * r / RAMP, w * r / RAMP, -w / RAMP
        else:
            a, da, dda = a0 + w * (tl - 0.5 * RAMP), w, 0.0
        c, s = math.cos(a), math.sin(a)
        pos = np.array([RADIUS * c, RADIUS * s, self.z])
        vel = np.array([-RADIUS * s, RADIUS * c, 0.0]) * da
        acc = (np.array([-RADIUS * c, -RADIUS * s, 0.0]) * da * da
               + np.array([-RADIUS * s, RADIUS * c, 0.0]) * dda)
        return pos, vel, acc, tl < SEGMENT


def calibration_for(arm_seed: int) -> dict:
    """The calibration file when it is this arm's, else this arm calibrated now (002 ch. 2,
    as `chamfer calibrate --robot kinova --seed N` would, without writing the file)."""
    cal = load_calibration()
    if int(cal.get("arm", -1)) == arm_seed:
        return cal
    from chamfer.calibrate import run_once, write

    print(f"  calibrating simulated arm {arm_seed} ({cal['path'].name} is arm {cal.get('arm')})", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "calibration.yaml"
        write(run_once(arm_seed)[1], arm_seed, path)
        return load_calibration(path)


def make_arm(arm_seed: int, cal: dict, velocity_noise: float = 0.0):
    m = mujoco.MjModel.from_xml_path(str(XML_PATH))
    truth = ArmTruth.draw(arm_seed)
    truth.velocity_noise = velocity_noise
    plant = KinovaPlant(m, POSTURE, truth, seed=arm_seed, tool_site="tool_frame")
    desc = describe_kinova(XML_PATH.read_text(), "tool_frame", cal)
    desc.axes, desc.axis_rows = ("x", "y", "z"), (0, 1, 2)
    return Kinova(plant, desc, cal)


def run(spring: float, passes: int, arm_seed: int, cal: dict, friction_mode: str = "blend",
        frictionless: bool = False, load: bool = True, velocity_noise: float = 0.0) -> dict:
    robot = make_arm(arm_seed, cal, velocity_noise)
    m, d = robot.mj_model, robot.mj_data
    kin = Kinematics(robot.model, robot.tool_frame, (0, 1, 2), TaskFrame())
    friction = robot.friction.copy()
    if frictionless:  # the reference: what the law does when there is no friction at all
        m.dof_frictionloss[:] = 0.0
        friction[:] = 0.0
    friction[5] = 0.0   # joint 6 is locked by its posture spring: nothing to compensate
    ctrl = REGISTRY["current_impedance"](
        robot.model, kin, robot.dt, friction, robot.effort_limit, hold_rotations=False,
        posture=POSTURE, nullspace_stiffness=[0.2] * 5 + [2.0], nullspace_damping=[0.1] * 6,
        friction_mode=friction_mode, friction_load=load)
    s = robot.read()
    kin.update(s.q, s.dq)
    ctrl.reset(s.q, s.dq)
    p0 = kin.pose.copy()
    target = Target(p0[2], math.atan2(p0[1], p0[0]), passes)
    pulley = np.array([PULLEY_D, 0.0, p0[2]])
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "tool_mount")
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool_frame")
    b = Behaviour.hold(p0, [K] * 3, [D] * 3)
    free_err, fit_e, fit_de, fit_f = [], [], [], []
    ticks = int(target.duration / robot.dt)
    wall0 = time.perf_counter()
    for k in range(ticks):
        t = k * robot.dt
        pos, vel, acc, _ = target(t)
        b.attractor[:], b.attractor_velocity[:], b.attractor_acceleration[:] = pos, vel, acc
        s = robot.read()
        kin.update(s.q, s.dq)
        # the spring: slack inside SLACK of the pulley, then k * stretch toward it
        tip = d.site_xpos[site]
        r = tip - pulley
        dist = float(np.linalg.norm(r))
        stretch = dist - SLACK
        f = -spring * stretch * r / dist if stretch > 0 else np.zeros(3)
        d.xfrc_applied[body, :3] = f
        d.xfrc_applied[body, 3:] = np.cross(tip - d.xipos[body], f)
        robot.write(ctrl.compute(s.q, s.dq, s.wrench[:3], b, s.load))
        if t < SEGMENT + STOP:
            continue  # the approach to the first end does not count
        err = kin.pose - pos
        if stretch <= 0:
            free_err.append(float(np.linalg.norm(err)))
            if DIAG is not None:
                c, sn = pos[0] / RADIUS, pos[1] / RADIUS
                DIAG.append((err @ [c, sn, 0], err @ [-sn, c, 0], err[2], *np.abs(s.dq)))
        else:
            u = r / dist
            fit_e.append(float(-(err @ u)))      # how far the spring drew it off the target
            fit_de.append(float(-((kin.velocity - vel) @ u)))
            fit_f.append(float(spring * stretch))
    wall = time.perf_counter() - wall0
    robot.close()
    e, de, f = np.array(fit_e), np.array(fit_de), np.array(fit_f)
    slope, icpt = np.polyfit(e, f, 1) if len(e) > 10 else (math.nan, math.nan)
    # the impedance law's own terms: f = K e + D e' (+ c), the arm moving as it is pulled
    (k_fit, d_fit, _), *_ = np.linalg.lstsq(np.column_stack([e, de, np.ones_like(e)]), f, rcond=None)
    fe = np.array(free_err)
    return {"spring": spring, "free_mean": fe.mean(), "free_max": fe.max(), "n_free": len(fe),
            "slope": slope, "intercept": icpt, "k_fit": k_fit, "d_fit": d_fit, "n_fit": len(e),
            "max_pull": f.max() if len(f) else 0.0, "rtf": ticks * robot.dt / wall}


def main(argv=None) -> int:
    from chamfer.cli import seed_range

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--passes", type=int, default=4, help="half circles (002 did 4)")
    ap.add_argument("--arm", type=int, default=0, help="simulated arm (calibrated first unless the file is its)")
    ap.add_argument("--arms", type=seed_range, help="several simulated arms, e.g. 0-5, and their ranges")
    ap.add_argument("--velocity-noise", type=float, default=0.0, metavar="RAD_S",
                    help="white noise on the arm's joint velocity readings (std, rad/s)")
    ap.add_argument("--friction", default="blend", help="friction compensation mode")
    ap.add_argument("--frictionless", action="store_true",
                    help="reference: no joint friction in the plant, none compensated")
    ap.add_argument("--no-load", dest="load", action="store_false",
                    help="002's torque direction sign(tau), without the estimated load")
    args = ap.parse_args(argv)
    arms = list(args.arms) if args.arms else [args.arm]
    results = []
    for arm in arms:
        cal = calibration_for(arm)
        print(f"002 experiment 2, simulated arm {arm}, {args.passes} passes, K = {K:g} N/m, D = {D:g} N s/m"
              + (", frictionless plant" if args.frictionless else "")
              + ("" if args.load else ", friction compensated in the torque direction (no load)")
              + (f", velocity noise {args.velocity_noise * 1e3:g} mrad/s" if args.velocity_noise else ""))
        print("  spring    free-motion error (mm)   f vs e (N/mm)             f = K e + D e' + c      max pull  RTF")
        print("  (N/mm)    mean    max     samples  slope   (intercept N)    K (N/mm)  D (N s/m)  n  (N)")
        for k in SPRINGS:
            r = run(k, args.passes, arm, cal, args.friction, args.frictionless, args.load, args.velocity_noise)
            results.append(r)
            print(f"  {k / 1000:5.2f}    {r['free_mean'] * 1e3:6.2f}  {r['free_max'] * 1e3:6.2f}   {r['n_free']:6d}"
                  f"   {r['slope'] / 1000:7.4f} ({r['intercept']:+6.3f})     {r['k_fit'] / 1000:7.4f}  {r['d_fit']:6.2f}  {r['n_fit']:5d}"
                  f"  {r['max_pull']:5.2f}  {r['rtf']:4.1f}", flush=True)
    if len(arms) > 1:
        def span(key, rows, scale):
            v = [r[key] * scale for r in rows]
            return f"{min(v):.4g}-{max(v):.4g}"
        same = [r for r in results if r["spring"] == K]
        print(f"arms {arms[0]}-{arms[-1]}: slope for the {K / 1000:.2f} N/mm spring {span('slope', same, 1e-3)} N/mm, "
              f"every spring {span('slope', results, 1e-3)}; free error mean {span('free_mean', results, 1e3)} mm, "
              f"max {span('free_max', results, 1e3)} mm")
    print(f"  commanded stiffness {K / 1000:.3f} N/mm; 002 measured ~5 mm free error, slope 0.0419 N/mm")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
