"""`chamfer identify --robot adeptone`: run 004 ch. 3's identification on the robot and
write what it found to the files the adapter and the controller load.

    chamfer identify --robot adeptone                 # identify arm 0, write to the user's data dir
    chamfer identify --robot adeptone --out cell1/    # ... to cell1/ (chamfer run --calibration cell1/)
    chamfer identify --robot adeptone --out scenes/   # in a checkout: update the shipped defaults
    chamfer identify --robot adeptone --seed 3        # another simulated arm
    chamfer identify --robot adeptone --check 1-5     # hidden arms 1-5 against their truth

The algorithms are in hardware/identification.py; this is glue: build the robot in an
empty-ish scene (the peg-in-hole fixture, tool well above the plate), run, report, write.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from chamfer.files import write_whole
from chamfer.hardware import make_adeptone
from chamfer.hardware.adeptone import IDENTIFIED_PATH, load_identified
from chamfer.hardware.adeptone_plant import MOTORS
from chamfer.hardware.calibration_files import ENV, output_dir
from chamfer.hardware.identification import DragRig, identify
from chamfer.scenes import build_scene

# 004 ch. 3's identified values, motor space (robot with its own gripper; ours carries
# the 0.33 kg peg): friction, gravity load, inertia, and the actuator characterisation.
REF_004 = {"friction": [8.0, 4.5, 12.0, 0.37], "gravity": [0.0, 0.0, 51.0, 0.21],
           "inertia": [6.5, 2.1, 18.0, float("nan")],
           "dead_band": [3.0, 2.0, 0.0, 0.0], "scale": [1.0, 1.0, 4 / 3, float("nan")]}
POSE = (0.55, 0.25, 0.50, 0.3)
ACTUATORS_HEADER = """\
# AdeptOne actuator characterisation: what each motor produces for a command, as the
# adapter believes it (hardware/actuators.py: produced = clip(scale * deadzone(command,
# dead_band) + offset, +-saturation)); the adapter compensates with the inverse.
# Written by `chamfer identify --robot adeptone` (the arm adeptone.yaml names).
# Units: N m (m1, m2, m4 on revolute motors), N (m3, the nut, in metres of quill travel)."""   # tool 100 mm above the plate, mid-stroke room both ways


def run_once(arm: int):
    """Identify simulated arm ``arm`` (its hidden truth drawn by ArmTruth.draw); returns
    the robot, what identification found and the arm's truth (for checks only)."""
    from chamfer.hardware.adeptone_plant import ArmTruth
    from chamfer.hardware.identification_check import plant_truth

    from chamfer.scenes.display import without_meshes

    with without_meshes():   # measured, never drawn: no display meshes (the same physics)
        scene = build_scene("peg_in_hole", {}, 0, (0.55, 0.25, 0.40))
    robot = make_adeptone(scene, POSE, truth=ArmTruth.draw(arm))
    truth = plant_truth(robot.motors)
    result = identify(robot, DragRig(robot))
    return robot, result, truth


def write_results(robot, result, arm: int, out: Path) -> Path:
    """Motor values and the joint-space friction the controller feeds forward (each
    joint moving alone: F_j = sum_i F_i |T^-1_ij|) into ``out``/adeptone.yaml, the robot-alone
    gravity load (what the controller's model carries: the identified load less the
    identification tool's weight), the bolt's saturation as its limit, the arm's number;
    the characterisation into the file it names. The rest of the file (limits, lead, axes)
    is kept from what is there, or from the shipped default. Returns the file written."""
    import pinocchio as pin

    path = out / IDENTIFIED_PATH.name
    source = path if path.is_file() else IDENTIFIED_PATH
    ident = load_identified(source)
    Tinv = np.linalg.inv(robot.T)
    joint_friction = np.abs(Tinv).T @ result.friction
    model_j3 = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), robot.read().q)[2]
    tool_load = model_j3 - ident["gravity_load"][2]      # the model's robot share is the file's
    gravity_load = np.array(ident["gravity_load"], float)
    gravity_load[2] = result.gravity[2] - tool_load
    limit = np.array(ident["motor_limit"], float)
    sat = result.actuators.actuators[3].saturation
    if sat > 0:
        limit[3] = sat
    effort = np.array(ident["effort_limit"], float)
    effort[3] = limit[3]
    text = source.read_text()
    text = re.sub(r"^arm: .*$", f"arm: {arm}", text, flags=re.M) if re.search(r"^arm:", text, re.M) \
        else f"arm: {arm}   # the simulated arm identified (hardware/adeptone_plant.py)\n" + text
    for key, values in (("friction", joint_friction), ("motor_friction", result.friction),
                        ("motor_gravity", result.gravity), ("motor_inertia", result.inertia),
                        ("gravity_load", gravity_load), ("motor_limit", limit),
                        ("effort_limit", effort)):
        line = f"{key}: [{', '.join(f'{v:.4g}' for v in values)}]"
        pat = re.compile(rf"^{key}: \[[^\]]*\]", re.M)
        text = pat.sub(line, text) if pat.search(text) else text + line + "  # with the tool, at the identification pose\n"
    write_whole(path.parent / ident["actuators_file"], result.actuators.dumps(MOTORS, ACTUATORS_HEADER))
    write_whole(path, text)
    return path


def _row(name, values, fmt=" {:9.4g}"):
    return f"  {name:22s}" + "".join(fmt.format(v) for v in values)


def check(seeds) -> int:
    """Identify hidden arms; compare with their truth (the stated accuracy: ``limits``)."""
    worst = {"friction": 0.0, "gravity": 0.0, "inertia": 0.0, "dead_band": 0.0, "scale3": 0.0}
    for seed in seeds:
        _, r, t = run_once(seed)
        rel = lambda a, b: np.abs(np.asarray(a) - b) / np.maximum(np.abs(b), 1e-9)  # noqa: E731
        fr, gr, ir = rel(r.friction, t["friction"]), rel(r.gravity[2:], t["gravity"][2:]), rel(r.inertia, t["inertia"])
        db = np.abs([a.dead_band - b.dead_band for a, b in zip(r.actuators.actuators, t["actuators"])])
        s3 = rel(r.actuators.actuators[2].scale, t["actuators"][2].scale)
        print(f"seed {seed}: motor       m1      m2      m3      m4")
        print(_row("friction id / true", r.friction) + "  /" + "".join(f"{v:8.4g}" for v in t["friction"]))
        print(_row("gravity id / true", r.gravity) + "  /" + "".join(f"{v:8.4g}" for v in t["gravity"]))
        print(_row("inertia id / true", r.inertia) + "  /" + "".join(f"{v:8.4g}" for v in t["inertia"]))
        print(_row("dead band id / true", [a.dead_band for a in r.actuators.actuators]) + "  /"
              + "".join(f"{a.dead_band:8.4g}" for a in t["actuators"]))
        print(_row("scale id / true", [a.scale for a in r.actuators.actuators]) + "  /"
              + "".join(f"{a.scale:8.4g}" for a in t["actuators"]))
        print(_row("offset, sat m4 id/true", [r.actuators.actuators[3].offset, r.actuators.actuators[3].saturation,
                                              t["actuators"][3].offset, t["actuators"][3].saturation]), flush=True)
        for k, v in (("friction", fr.max()), ("gravity", gr.max()), ("inertia", ir.max()),
                     ("dead_band", db.max()), ("scale3", float(s3))):
            worst[k] = max(worst[k], float(v))
    limits = {"friction": 0.05, "gravity": 0.05, "inertia": 0.05, "dead_band": 0.2, "scale3": 0.02}
    print("worst over seeds (limit): " + ", ".join(
        f"{k} {worst[k]:.3g} ({limits[k]})" for k in worst))
    return 0 if all(worst[k] <= limits[k] for k in worst) else 1


def report(robot, r) -> None:
    print("  motor                        m1        m2        m3        m4")
    print(_row("friction", r.friction) + "   004:" + "".join(f"{v:6.3g}" for v in REF_004["friction"]))
    print(_row("gravity load", r.gravity) + "   004:" + "".join(f"{v:6.3g}" for v in REF_004["gravity"]))
    print(_row("apparent inertia", r.inertia) + "   004:" + "".join(f"{v:6.3g}" for v in REF_004["inertia"]))
    a = r.actuators.actuators
    print(_row("dead band", [x.dead_band for x in a]) + "   004:" + "".join(f"{v:6.3g}" for v in REF_004["dead_band"]))
    print(_row("scale", [x.scale for x in a]) + "   004:" + "".join(f"{v:6.3g}" for v in REF_004["scale"]))
    print(_row("offset", [x.offset for x in a]) + "   004: m4 +0.3")
    print(_row("saturation", [x.saturation for x in a]) + "   004: m4 4.3 (at a 2.7 command)")


def main(args) -> int:
    if args.robot != "adeptone":
        raise KeyError(args.robot)
    if args.check:
        return check(args.check)
    out = None if args.dry_run else output_dir(args.out)  # refused before the long part
    robot, result, _ = run_once(args.seed)
    report(robot, result)
    if out is not None:
        path = write_results(robot, result, args.seed, out)
        print(f"  wrote {path} and its actuators file; use them with "
              f"`chamfer run TASK --calibration {out}` (or {ENV}={out})")
    return 0
