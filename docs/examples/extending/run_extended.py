"""Register the three extensions of docs/extending.md and run the task that uses them:
    python docs/examples/extending/run_extended.py [SEED]"""

import sys
from pathlib import Path

from chamfer import controllers, skills
from chamfer.automata import detectors, load_task
from chamfer.run import Run
from joint_damped import JointDamped   # this folder's files (a script's folder is on sys.path)
from settle import Settle
from slot_scan import SlotScan

skills.REGISTRY[SlotScan.name] = SlotScan              # the skill's registry line
detectors.REGISTRY[Settle.kind] = Settle               # the detector kind's
controllers.REGISTRY[JointDamped.name] = JointDamped   # the control law's

task = load_task(Path(__file__).with_name("extending_task.yaml"))
result = Run(task, seed=int(sys.argv[1]) if len(sys.argv) > 1 else 1).execute()
print(result.outcome, f"{result.sim_time:.2f} s", " -> ".join(result.visited))
sys.exit(0 if result.outcome == "accept" else 1)
