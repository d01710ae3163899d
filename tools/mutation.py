"""Mutation testing of the judges and the program's core, by hand (not in CI).

    python tools/mutation.py                    # stage, run mutmut, print the kill rate
    python tools/mutation.py --max-children 2   # workers (default 2: the machine is shared)
    python tools/mutation.py --report           # the figures of the last run, no new run
    python tools/mutation.py --show automata.units.x_parse__mutmut_3   # one mutant's diff
    python tools/mutation.py --mutate chamfer/scenarios.py --tests tests/test_judges.py
                                                # a part, against some tests (quicker)

mutmut imports the code it mutates by its path (``automata/units.py`` is module
``automata.units``), while this repository maps its top-level folders onto sub-packages
of ``chamfer`` (pyproject's package-dir). So the package is staged as a plain tree under
``.mutation/`` (``chamfer/automata/...``), with the tests, and mutmut runs there. Only
the fast unit tests run against each mutant (``UNIT_TESTS``): scenario runs are the
integration tests, and at 1-70 s each they would make a mutant cost minutes.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STAGE = ROOT / ".mutation"
# the package's layout (pyproject [tool.setuptools] package-dir), staged as a plain tree
LAYOUT = {"chamfer": "chamfer", "automata": "chamfer/automata", "skills": "chamfer/skills",
          "controllers": "chamfer/controllers", "hardware": "chamfer/hardware",
          "scenes": "chamfer/scenes"}
MUTATE = ["chamfer/automata/*", "chamfer/skills/*", "chamfer/controllers/*",
          "chamfer/safety.py", "chamfer/scenarios.py"]
# test plants for the controllers' unit tests, not code under test
SKIP = ["chamfer/controllers/plants.py"]
UNIT_TESTS = [
    "tests/test_automata_detectors.py", "tests/test_automata_executor.py",
    "tests/test_automata_expressions.py", "tests/test_automata_language.py",
    "tests/test_automata_loader.py", "tests/test_automata_machine.py",
    "tests/test_automata_schema_validation.py", "tests/test_automata_units.py",
    "tests/test_judges.py",
    "tests/test_skills.py", "tests/test_skills_twist_spiral.py",
    "tests/test_skill_rotational_search.py", "tests/test_skills_sun_gear.py",
    "tests/test_controllers_kinematics.py", "tests/test_controllers_nac.py",
    "tests/test_controllers_switch.py", "tests/test_safety.py",
]
# Left out, for time: test_automata_mutations.py (a 100 s fuzz of the loader),
# test_controllers_laws.py (closed-loop simulations, 200 s) and every test that runs a
# task in MuJoCo; they still run in `pytest`, but a mutant they alone would kill counts
# as survived here.


def stage(mutate=MUTATE, tests=UNIT_TESTS) -> None:
    if STAGE.exists():
        shutil.rmtree(STAGE)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for src, dst in LAYOUT.items():
        target = STAGE / dst
        if src == "chamfer":
            target.mkdir(parents=True)
            for f in (ROOT / src).glob("*.py"):
                shutil.copy2(f, target / f.name)
        else:
            shutil.copytree(ROOT / src, target, ignore=ignore)
    shutil.copytree(ROOT / "tests", STAGE / "tests", ignore=ignore)
    tests = [t for t in tests if (ROOT / t).exists()]
    toml = ["[tool.mutmut]", 'source_paths = ["chamfer"]',
            "only_mutate = [" + ", ".join(f'"{p}"' for p in mutate) + "]",
            "do_not_mutate = [" + ", ".join(f'"{p}"' for p in SKIP) + "]",
            "pytest_add_cli_args_test_selection = [" + ", ".join(f'"{t}"' for t in tests) + "]",
            'pytest_add_cli_args = ["-p", "no:cacheprovider", "-q", "-x"]',
            "", "[tool.pytest.ini_options]", 'testpaths = ["tests"]']
    (STAGE / "pyproject.toml").write_text("\n".join(toml) + "\n")


def mutmut(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    return subprocess.run([sys.executable, "-m", "mutmut", *args], cwd=STAGE, env=env,
                          text=True, capture_output=True)


def report() -> int:
    """Counts per module and overall, from ``mutmut results --all true``."""
    out = mutmut("results", "--all", "true").stdout
    per: dict[str, dict[str, int]] = {}
    for line in out.splitlines():
        if ":" not in line:
            continue
        name, status = (x.strip() for x in line.rsplit(":", 1))
        module = name.split(".x_")[0].split(".xǁ")[0]
        per.setdefault(module, {}).setdefault(status, 0)
        per[module][status] += 1
    total: dict[str, int] = {}
    print(f"{'module':40s} {'killed':>7s} {'survived':>9s} {'other':>6s} {'kill rate':>9s}")
    for module in sorted(per):
        c = per[module]
        for k, v in c.items():
            total[k] = total.get(k, 0) + v
        _row(module, c)
    _row("all", total)
    return 0


def _row(name: str, c: dict[str, int]) -> None:
    killed = c.get("killed", 0) + c.get("timeout", 0)
    survived = c.get("survived", 0)
    other = sum(c.values()) - killed - survived
    rate = killed / (killed + survived) if killed + survived else float("nan")
    print(f"{name:40s} {killed:7d} {survived:9d} {other:6d} {rate:9.1%}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-children", type=int, default=2)
    ap.add_argument("--report", action="store_true", help="the last run's figures only")
    ap.add_argument("--show", metavar="MUTANT", help="print one mutant's diff")
    ap.add_argument("--keep", action="store_true", help="reuse the staged tree (resume a run)")
    ap.add_argument("--mutate", nargs="+", metavar="GLOB", default=MUTATE,
                    help="staged paths to mutate (chamfer/automata/*, chamfer/scenarios.py, ...)")
    ap.add_argument("--tests", nargs="+", metavar="FILE", default=UNIT_TESTS, help="the tests to run")
    a = ap.parse_args()
    if a.show:
        print(mutmut("show", a.show).stdout)
        return 0
    if not a.report:
        if not (a.keep and STAGE.exists()):
            stage(a.mutate, a.tests)
        r = subprocess.run([sys.executable, "-m", "mutmut", "run", "--max-children",
                            str(a.max_children)], cwd=STAGE)
        if r.returncode not in (0, 1):
            return r.returncode
    return report()


if __name__ == "__main__":
    sys.exit(main())
