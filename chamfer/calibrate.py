"""`chamfer calibrate --robot kinova`: 002 ch. 2's calibration on the arm, written as the
file the adapter loads (kinova_calibration.yaml) to ``--out DIR`` (default: the user's
data directory); `chamfer run --calibration DIR` reads it.

    chamfer calibrate --robot kinova                 # the simulated arm 0, write the file
    chamfer calibrate --robot kinova --seed 3        # another simulated arm
    chamfer calibrate --robot kinova --check 1-10    # 10 hidden arms: table vs their truth

The plan is hardware/kinova_calibration.py, the fits hardware/calibration.py; this is
glue. The arm is calibrated bare (gripper, no tool), standing free.
"""

from __future__ import annotations

import time
from pathlib import Path

import mujoco
import numpy as np
import yaml

from chamfer.files import write_whole
from chamfer.hardware.calibration_files import ENV, output_dir
from chamfer.hardware.kinova import CALIBRATION_PATH, XML_PATH, kinova_model
from chamfer.hardware.kinova_calibration import calibrate
from chamfer.hardware.kinova_plant import ArmTruth, KinovaPlant

# 002 §6.1 spreads, the tolerances
LIMITS = {"ratio": 0.005, "friction": 0.03, "com": 0.0025}


def simulated_arm(seed: int, noise: float | None = None) -> KinovaPlant:
    m = mujoco.MjModel.from_xml_path(str(XML_PATH))
    truth = ArmTruth.draw(seed) if noise is None else ArmTruth.draw(seed, noise)
    return KinovaPlant(m, np.zeros(6), truth, seed=seed, tool_site="tool_frame")


def run_once(seed: int, speed: float = 0.5):
    arm = simulated_arm(seed)
    model, _ = kinova_model()
    return arm, calibrate(arm, model, speed)


def errors(cal, truth: ArmTruth) -> dict:
    com = []
    for body, off in truth.com_offset.items():
        got = cal.com_offset.get(body, np.zeros(3))
        com += [abs(got[a] - off[a]) for a in range(3) if off[a] != 0.0]
    return {"ratio": np.abs(cal.ratio / truth.ratio - 1), "friction": np.abs(cal.friction / truth.friction - 1),
            "com": np.array(com)}


def check(seeds, speed: float = 0.5) -> int:
    print("  seed  ratio err % (joints 0-5)                     friction err % (0-5)"
          "                         COM err mm (6 coords)            wall s")
    worst = {k: 0.0 for k in LIMITS}
    for seed in seeds:
        t0 = time.perf_counter()
        arm, cal = run_once(seed, speed)
        e = errors(cal, arm.truth)
        for k in worst:
            worst[k] = max(worst[k], float(e[k].max()))
        print(f"  {seed:4d}  " + " ".join(f"{v * 100:6.3f}" for v in e["ratio"]) + "   "
              + " ".join(f"{v * 100:6.3f}" for v in e["friction"]) + "   "
              + " ".join(f"{v * 1e3:5.2f}" for v in e["com"]) + f"   {time.perf_counter() - t0:5.1f}",
              flush=True)
    print("  worst over seeds (limit): " + ", ".join(
        f"{k} {worst[k] * (1e3 if k == 'com' else 100):.3g} {'mm' if k == 'com' else '%'}"
        f" ({LIMITS[k] * (1e3 if k == 'com' else 100):g})" for k in worst))
    return 0 if all(worst[k] <= LIMITS[k] for k in worst) else 1


def report(cal) -> None:
    print("  joint                " + "".join(f"{j:>9d}" for j in range(6)))
    print("  ratio (A/N m)        " + "".join(f"{v:9.4f}" for v in cal.ratio))
    print("  friction (A)         " + "".join(f"{v:9.4f}" for v in cal.friction))
    print("  friction (N m)       " + "".join(f"{v:9.4f}" for v in cal.friction / cal.ratio))
    for body, off in cal.com_offset.items():
        print(f"  COM {body:17s}" + "".join(f"{v * 1e3:8.2f} " for v in off) + " mm (x y z, link frame)")


def write(cal, seed: int, path: Path) -> None:
    header = ("# Kinova Gen3 Lite calibration (002 ch. 2), written by `chamfer calibrate --robot\n"
              "# kinova`; loaded by hardware/kinova.py. arm: which simulated arm (its seed).\n"
              "# ratio: A per N m; friction: A (Coulomb, as current); com_offset: m, added to the\n"
              "# nominal COM of each link, in the link's frame.\n")
    write_whole(path, header + yaml.safe_dump(cal.as_yaml_dict(seed), sort_keys=False,
                                              default_flow_style=None))


def main(args) -> int:
    if args.robot != "kinova":
        raise KeyError(args.robot)
    if args.check:
        return check(args.check, args.speed)
    out = None if args.dry_run else output_dir(args.out)  # refused before the long part
    _, cal = run_once(args.seed, args.speed)
    report(cal)
    if out is not None:
        path = out / CALIBRATION_PATH.name
        write(cal, args.seed, path)
        print(f"  wrote {path}; use it with `chamfer run TASK --robot kinova --calibration {out}` "
              f"(or {ENV}={out})")
    return 0
