"""Where MuJoCo's step spends its time in a real run, stage by stage (run by hand).

    python bench/step_replay.py TASK [--seed 1] [--every 100] [--reps 9]
                                [--opt NAME=VALUE ...] [--off NAME ...] [--json]
                                [--source CHECKOUT]

The task runs once (seed ``--seed``) and every ``--every``-th tick's full physics state
is kept (``mj_getState``, integration state: the warm start and the controls included).
Each kept state is then restored and stepped once, stage by stage (kinematics, inertia,
collision, making constraints, velocity, actuation, the constraint solver, sensors,
integration), ``--reps`` times; a stage's figure is the smallest of its repetitions per
state, summed over the states. The smallest, because a shared machine only ever adds time.
Contacts, constraint rows and solver iterations per step are printed beside it.

``--opt solver=1`` (an ``mjOption`` field) or ``--opt disable=mjDSBL_WARMSTART`` changes
the compiled model before the replay; ``--off NAME`` switches off the contacts of every
geom whose name contains NAME (``--off _hole``: what the peg against the holes costs).
The replayed states are the run's, so a setting that changes the trajectory is priced on
the old one: a first estimate, checked by running the scenarios. ``--source CHECKOUT``
runs another checkout (the commit before a change, say) laid out as bench/event_trace.py
does it.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

STATE = "mjSTATE_INTEGRATION"


def stages(mujoco, m, d):
    return [
        ("kinematics", lambda: (mujoco.mj_kinematics(m, d), mujoco.mj_comPos(m, d),
                                mujoco.mj_camlight(m, d), mujoco.mj_flex(m, d), mujoco.mj_tendon(m, d))),
        ("inertia", lambda: (mujoco.mj_makeM(m, d), mujoco.mj_factorM(m, d))),
        ("collision", lambda: mujoco.mj_collision(m, d)),
        ("make_constraint", lambda: (mujoco.mj_makeConstraint(m, d), mujoco.mj_island(m, d),
                                     mujoco.mj_transmission(m, d), mujoco.mj_projectConstraint(m, d))),
        ("velocity", lambda: (mujoco.mj_sensorPos(m, d), mujoco.mj_fwdVelocity(m, d), mujoco.mj_sensorVel(m, d))),
        ("actuation", lambda: (mujoco.mj_fwdActuation(m, d), mujoco.mj_fwdAcceleration(m, d))),
        ("solver", lambda: mujoco.mj_fwdConstraint(m, d)),
        ("sensors_integration", lambda: (mujoco.mj_sensorAcc(m, d), mujoco.mj_Euler(m, d))),
    ]


def record(task_path: str, seed: int, every: int):
    """Run the task; return its MuJoCo model and every ``every``-th tick's state."""
    import mujoco
    import numpy as np

    from chamfer.automata import load_task
    from chamfer.run import Run

    run = Run(load_task(task_path), seed=seed)
    m = _backend(run.robot).mj_model
    spec = getattr(mujoco.mjtState, STATE)
    size = mujoco.mj_stateSize(m, spec)
    states, count = [], [0]
    step2 = mujoco.mj_step2

    def keeping(mm, dd):  # after step1 and the controller: the state step2 starts from
        if mm is m and count[0] % every == 0:
            s = np.empty(size)
            mujoco.mj_getState(mm, dd, s, spec)
            states.append(s)
        count[0] += 1
        step2(mm, dd)

    mujoco.mj_step2 = keeping
    try:
        result = run.execute()
    finally:
        mujoco.mj_step2 = step2
    return m, states, result


def _backend(robot, depth: int = 0):
    """The object holding the simulation's mj_model/mj_data (the adapter may wrap it)."""
    if hasattr(robot, "mj_data"):
        return robot
    for v in vars(robot).values():
        if depth < 3 and hasattr(v, "__dict__"):
            found = _backend(v, depth + 1)
            if found is not None:
                return found
    return None


def configure(mujoco, m, opts: list[str], off: list[str]) -> None:
    for o in opts:
        name, value = o.split("=", 1)
        if name in ("disable", "enable"):
            field = f"{name}flags"
            enum = mujoco.mjtDisableBit if name == "disable" else mujoco.mjtEnableBit
            setattr(m.opt, field, getattr(m.opt, field) | int(getattr(enum, value)))
        else:
            setattr(m.opt, name, type(getattr(m.opt, name))(float(value)))
    for part in off:
        ids = [g for g in range(m.ngeom) if part in m.geom(g).name]
        m.geom_contype[ids] = 0
        m.geom_conaffinity[ids] = 0


def replay(m, states, reps: int) -> dict:
    import mujoco
    import numpy as np

    d = mujoco.MjData(m)
    spec = getattr(mujoco.mjtState, STATE)
    named = stages(mujoco, m, d)
    cost = np.full((len(states), len(named)), np.inf)
    ncon = nefc = niter = 0
    clock = time.perf_counter
    for r in range(reps):
        for j, s in enumerate(states):
            mujoco.mj_setState(m, d, s, spec)
            for i, (_, stage) in enumerate(named):
                t0 = clock()
                stage()
                cost[j, i] = min(cost[j, i], clock() - t0)
            if r == 0:
                ncon, nefc, niter = ncon + d.ncon, nefc + d.nefc, niter + int(d.solver_niter[0])
    per = cost.sum(axis=0) / len(states) * 1e6
    n = len(states)
    return {"step_us": round(float(per.sum()), 1),
            "stage_us": {name: round(float(v), 1) for (name, _), v in zip(named, per)},
            "ncon": round(ncon / n, 1), "nefc": round(nefc / n, 1), "solver_iterations": round(niter / n, 2),
            "states": n}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("task")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--every", type=int, default=100)
    ap.add_argument("--reps", type=int, default=9)
    ap.add_argument("--opt", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--off", action="append", default=[], metavar="NAME")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--source", metavar="CHECKOUT", help="run another checkout of the repository")
    args = ap.parse_args()
    if args.source:
        sys.path.insert(0, str(Path(__file__).parent))
        from event_trace import lay_out

        with tempfile.TemporaryDirectory() as tmp:
            lay_out(Path(args.source).resolve(), Path(tmp))
            rest = list(sys.argv[1:])
            i = rest.index("--source")
            del rest[i:i + 2]
            env = dict(os.environ, PYTHONPATH=tmp + os.pathsep + os.environ.get("PYTHONPATH", ""))
            return subprocess.run([sys.executable, __file__, *rest], env=env).returncode

    import mujoco

    m, states, result = record(args.task, args.seed, args.every)
    configure(mujoco, m, args.opt, args.off)
    report = {"task": Path(args.task).name, "seed": args.seed, "outcome": result.outcome,
              "sim_time": round(result.sim_time, 3), "opt": args.opt, "off": args.off,
              **replay(m, states, args.reps)}
    if args.json:
        print(json.dumps(report, indent=1))
        return 0
    print(f"{report['task']} seed {args.seed}: {result.outcome} at {result.sim_time:.2f} s; "
          f"{report['states']} states replayed {args.reps}x {' '.join(args.opt + ['off=' + o for o in args.off])}")
    for name, us in report["stage_us"].items():
        print(f"  {name:<22}{us:>8.1f} µs")
    print(f"  {'whole step':<22}{report['step_us']:>8.1f} µs   contacts {report['ncon']}, "
          f"rows {report['nefc']}, solver iterations {report['solver_iterations']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
