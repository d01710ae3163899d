"""DESIGN.md's import rule, checked: modules import downward only. The task program
(automata, skills) can never reach the simulator or the scene's ground truth."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).parent.parent

FORBIDDEN = {
    "automata": {"mujoco", "pinocchio", "chamfer.hardware", "chamfer.scenes", "chamfer.run"},
    "skills": {"mujoco", "pinocchio", "chamfer.hardware", "chamfer.scenes", "chamfer.automata",
               "chamfer.controllers"},
    "controllers": {"mujoco", "chamfer.hardware", "chamfer.scenes", "chamfer.automata",
                    "chamfer.skills"},
    "hardware": {"chamfer.automata", "chamfer.skills", "chamfer.controllers"},
}


def imports(path: Path, package: str) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against chamfer.<package>
                base = ["chamfer", package][: max(0, 3 - node.level)]  # . -> package, .. -> chamfer
                names.add(".".join(base + ([node.module] if node.module else [])))
            else:
                names.add(node.module)
    return names


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_imports_go_downward_only(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files
    for f in files:
        for name in imports(f, package):
            for bad in FORBIDDEN[package]:
                assert not (name == bad or name.startswith(bad + ".")), f"{f.relative_to(ROOT)} imports {name}"


def test_the_checker_sees_relative_imports(tmp_path):
    f = tmp_path / "x.py"
    f.write_text("from ..hardware import ROBOTS\nfrom .base import Skill\nimport mujoco\n")
    assert imports(f, "skills") == {"chamfer.hardware", "chamfer.skills.base", "mujoco"}
