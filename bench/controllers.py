"""Compute time per call of every law in controllers.REGISTRY (run by hand).

    python bench/controllers.py [--calls N]

Two arms: the 4-axis AdeptOne (pinocchio model of the default scene, its tool, its
identified friction and limits) and pinocchio's 6-DOF sample manipulator on the same 4
task axes (x, y, z, rz). Each call is timed alone (perf_counter_ns around compute) at a
slowly varying joint state, the kinematics updated outside the timing as the run loop
does; the table gives median, mean and p99 in µs. Target: median ≤ 50 µs.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from chamfer.controllers import REGISTRY, Behaviour, Kinematics, TaskFrame
from chamfer.controllers.plants import six_dof


def adeptone():
    from chamfer.hardware import ROBOTS
    from chamfer.scenes import build_scene
    origin = (0.55, 0.25, 0.40)
    robot = ROBOTS["adeptone"](build_scene("peg_in_hole", {}, 1, origin), (0.6, 0.25, 0.43, 0.0))
    kin = Kinematics(robot.model, robot.tool_frame, robot.axis_rows, TaskFrame(origin))
    return robot.model, kin, robot.read().q, robot.friction, robot.effort_limit


def sixdof():
    model, fid, rows = six_dof()
    import pinocchio as pin
    return (model, Kinematics(model, fid, rows), pin.neutral(model) + 0.3,
            np.full(model.nv, 0.5), np.full(model.nv, 50.0))


def bench(name, arm, calls):
    model, kin, q0, friction, limit = arm
    ctrl = REGISTRY[name](model, kin, 1e-3, friction, limit)
    dq = np.full(model.nv, 0.01)
    kin.update(q0, dq)
    ctrl.reset(q0, dq)
    n = len(kin.rows)
    # the default task's gains (rz: 20 N·m/rad, 2 N·m·s/rad)
    beh = Behaviour(kin.pose + 0.002, np.zeros(n), np.array([2000.0, 2000.0, 2000.0, 20.0]),
                    np.array([300.0, 300.0, 600.0, 2.0]),
                    np.where(np.arange(n) == 2, -15.0, 0.0), np.arange(n) == 2)
    wrench = np.zeros(n)
    wrench[2] = 14.0
    times = np.empty(calls)
    clock = time.perf_counter_ns
    for i in range(calls):
        q = q0 + 1e-3 * np.sin(i * 1e-2)
        kin.update(q, dq)
        if i % 500 == 0:  # the robot does not move here: keep NAC's model from running off
            ctrl.reset(q, dq)
        t0 = clock()
        ctrl.compute(q, dq, wrench, beh)
        times[i] = clock() - t0
    times = times[calls // 10:] * 1e-3
    return np.median(times), times.mean(), np.percentile(times, 99)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=5000)
    args = ap.parse_args()
    arms = {"adeptone (4)": adeptone(), "6-dof (4 axes)": sixdof()}
    print(f"{'law':14s}" + "".join(f"{a:>30s}" for a in arms))
    print(f"{'':14s}" + "   median    mean     p99 µs" * len(arms))
    for name in REGISTRY:
        row = f"{name:14s}"
        for arm in arms.values():
            med, mean, p99 = bench(name, arm, args.calls)
            row += f"   {med:6.1f}  {mean:6.1f}  {p99:6.1f}   "
        print(row)


if __name__ == "__main__":
    main()
