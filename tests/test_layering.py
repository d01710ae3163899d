"""DESIGN.md's import rule, checked where it matters, in ``sys.modules``: every module of
a package is imported in a fresh interpreter, and what that pulled in is compared with
what the package may know. The task program (automata, skills) can never reach the
simulator, the robot model or the scene's ground truth, not even through a re-export."""

import json
import subprocess
import sys

import pytest

# package -> what importing any of its modules must never load
FORBIDDEN = {
    "chamfer": {"mujoco", "pinocchio", "rerun", "chamfer.hardware", "chamfer.controllers",
                "chamfer.scenes", "chamfer.automata", "chamfer.skills"},
    "chamfer.automata": {"mujoco", "pinocchio", "rerun", "chamfer.hardware", "chamfer.scenes",
                         "chamfer.controllers", "chamfer.run"},
    "chamfer.skills": {"mujoco", "pinocchio", "rerun", "chamfer.hardware", "chamfer.scenes",
                       "chamfer.automata", "chamfer.controllers"},
    "chamfer.controllers": {"mujoco", "rerun", "chamfer.hardware", "chamfer.scenes",
                            "chamfer.automata", "chamfer.skills"},
    "chamfer.hardware": {"rerun", "chamfer.automata", "chamfer.skills", "chamfer.controllers"},
    "chamfer.scenes": {"pinocchio", "rerun", "chamfer.automata", "chamfer.skills",
                       "chamfer.controllers", "chamfer.hardware"},
}
# modules of the top package that are the bottom layer (no robot, no task program):
# importing ``chamfer`` itself, or one of these, loads nothing heavy
LEAVES = ["chamfer.params", "chamfer.laws", "chamfer.robots", "chamfer.behaviour"]

PROBE = r"""
import importlib, json, pkgutil, sys
name, leaves = sys.argv[1], json.loads(sys.argv[2])
if name == "chamfer":
    import chamfer
    for leaf in leaves:
        importlib.import_module(leaf)
else:
    pkg = importlib.import_module(name)
    for info in pkgutil.walk_packages(pkg.__path__, name + "."):
        importlib.import_module(info.name)
print(json.dumps(sorted(sys.modules)))
"""


def loaded(package: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", PROBE, package, json.dumps(LEAVES)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return set(json.loads(out.stdout.splitlines()[-1]))


def offending(modules: set[str], forbidden: set[str]) -> list[str]:
    return sorted(m for m in modules for bad in forbidden if m == bad or m.startswith(bad + "."))


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_a_package_loads_only_what_it_may_know(package):
    bad = offending(loaded(package), FORBIDDEN[package])
    assert not bad, f"importing {package} loads {bad[:8]}"


def test_the_check_sees_what_a_module_pulls_in_indirectly():
    mods = loaded("chamfer.hardware")
    assert offending(mods, {"mujoco"}) and offending(mods, {"pinocchio"})
    assert offending({"chamfer.controllers.base", "numpy"}, {"chamfer.controllers"}) == ["chamfer.controllers.base"]
    assert offending({"chamfer.controllersx"}, {"chamfer.controllers"}) == []
