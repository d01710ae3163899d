"""Mutation testing of the judges and the program's core, by hand (not in CI).

    python tools/mutation.py --list                 # the modules and the tests each runs
    python tools/mutation.py units                  # one module: stage, mutate, kill rate
    python tools/mutation.py                        # every module, one after the other
    python tools/mutation.py --report               # the figures of the last runs, no new run
    python tools/mutation.py --show chamfer.automata.units.x_parse__mutmut_3   # one diff
    python tools/mutation.py --survivors units      # the surviving mutants' names
    python tools/mutation.py skills --sample 150 --seed 1  # 150 of its mutants, drawn at random
    python tools/mutation.py skills --keep --sample 50 --seed 2   # 50 more, same staged tree

Each module is mutated on its own, in its own staged tree (``.mutation/NAME``), and only
the fast unit tests that exercise it run against its mutants (``MODULES``), serially
(``-n 0``), stopping at the first failure (``-x``), each mutant under a CPU-time limit
(``TIMEOUT``: a mutant that loops is a kill, by timeout). Of those tests mutmut runs, per
mutant, only the ones that call the mutated function. Run a long module in the
background and read its figures later:

    nohup python tools/mutation.py skills > /tmp/mut-skills.log 2>&1 &

mutmut imports the code it mutates by its path (``automata/units.py`` is module
``automata.units``), while this repository maps its top-level folders onto sub-packages
of ``chamfer`` (pyproject's package-dir). So the package is staged as a plain tree
(``chamfer/automata/...``), with the tests, and mutmut runs there. Scenario runs, the
loader fuzz and the closed-loop law simulations are left out for time (1-200 s each): a
mutant only they would kill counts as survived here.
"""

from __future__ import annotations

import argparse
import math
import os
import random
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
STAGES = ROOT / ".mutation"
# the package's layout (pyproject [tool.setuptools] package-dir), staged as a plain tree
LAYOUT = {"chamfer": "chamfer", "automata": "chamfer/automata", "skills": "chamfer/skills",
          "controllers": "chamfer/controllers", "hardware": "chamfer/hardware",
          "scenes": "chamfer/scenes"}
# what the tests read besides the package (mutmut copies them beside the mutants too)
DATA = ["tests", "tasks", "examples"]
# the stats run's plugin: a function any test of a file calls meets every test of that
# file (what a module-scoped fixture builds is otherwise credited to its first test only)
SCOPE = ROOT / "tools" / "mutation_scope.py"
# test plants for the controllers' unit tests, not code under test
SKIP = ["chamfer/controllers/plants.py"]
_AUTOMATA_TESTS = [
    "tests/test_automata_corpus.py", "tests/test_automata_multi_tier.py",
    "tests/test_automata_detectors.py", "tests/test_automata_executor.py",
    "tests/test_automata_expressions.py", "tests/test_automata_language.py",
    "tests/test_automata_loader.py", "tests/test_automata_machine.py",
    "tests/test_automata_schema_validation.py", "tests/test_automata_units.py",
    "tests/test_judges.py"]
# module: (the staged paths it mutates, the fast tests that exercise it)
MODULES = {
    "scenarios": (["chamfer/scenarios.py"], ["tests/test_judges.py", "tests/test_judges_audit.py"]),
    "safety": (["chamfer/safety.py"], ["tests/test_safety.py", "tests/test_safety_reading.py"]),
    "units": (["chamfer/automata/units.py"],
              ["tests/test_automata_units.py", "tests/test_units_values.py", "tests/test_judges.py"]),
    "determinism": (["chamfer/automata/determinism.py"],
                    ["tests/test_judges.py", "tests/test_determinism_pairs.py",
                     "tests/test_automata_schema_validation.py"]),
    "expressions": (["chamfer/automata/expressions.py"],
                    ["tests/test_automata_expressions.py", "tests/test_automata_language.py",
                     "tests/test_automata_loader.py", "tests/test_automata_corpus.py",
                     "tests/test_automata_refusals.py", "tests/test_judges.py"]),
    "executor": (["chamfer/automata/executor.py", "chamfer/automata/states.py",
                  "chamfer/automata/machine.py", "chamfer/automata/detectors.py",
                  "chamfer/automata/detector_base.py", "chamfer/automata/signals.py"],
                 _AUTOMATA_TESTS + ["tests/test_automata_refusals.py",
                                    "tests/test_automata_executor_refusals.py",
                                    "tests/test_automata_fault_reasons.py",
                                    "tests/test_robot_relative_gains.py"]),
    "loader": (["chamfer/automata/loader.py", "chamfer/automata/source.py",
                "chamfer/automata/schema.py", "chamfer/automata/jsonschema.py",
                "chamfer/automata/scene.py", "chamfer/automata/compiler.py",
                "chamfer/automata/validate.py", "chamfer/automata/graph.py",
                "chamfer/automata/context.py", "chamfer/automata/robot_values.py",
                "chamfer/automata/errors.py", "chamfer/automata/__init__.py"],
               _AUTOMATA_TESTS + ["tests/test_automata_refusals.py", "tests/test_automata_source.py"]),
    "skills": (["chamfer/skills/*"],
               ["tests/test_skills.py", "tests/test_skills_search.py",
                "tests/test_skills_twist_spiral.py", "tests/test_skill_rotational_search.py",
                "tests/test_skills_sun_gear.py", "tests/test_skills_paths.py", "tests/test_judges.py"]),
    "controllers": (["chamfer/controllers/*"],
                    ["tests/test_controllers_kinematics.py", "tests/test_controllers_scara_kinematics.py",
                     "tests/test_controllers_nac.py",
                     "tests/test_controllers_switch.py", "tests/test_controllers_laws.py",
                     "tests/test_kinova_saturation.py", "tests/test_hardware_kinova_current.py",
                     "tests/test_controllers_current_law.py",
                     "tests/test_controllers_current_kernel.py",
                     "tests/test_controllers_kernel_arrays.py",
                     "tests/test_controllers_contracts.py"]),
    # where a mutant would reach a user's arm: the real Gen3 Lite's adapter (non-finite
    # and over-limit currents, watchdogs, handing the arm back), torque to current, the
    # AdeptOne's motor space and actuator corrections (004 §3.1), the servo link
    "hardware": (["chamfer/hardware/kinova_kortex.py", "chamfer/hardware/kinova.py",
                  "chamfer/hardware/current_mode.py", "chamfer/hardware/actuators.py",
                  "chamfer/hardware/adeptone.py", "chamfer/hardware/servo_link/servo.py",
                  "chamfer/hardware/servo_link/client.py",
                  "chamfer/hardware/servo_link/protocol.py"],
                 ["tests/test_hardware_kinova_kortex.py", "tests/test_hardware_udp_link.py",
                  "tests/test_hardware_udp_link_protocol.py", "tests/test_hardware_motor_space.py",
                  "tests/test_hardware_adeptone.py", "tests/test_hardware_kinova.py",
                  "tests/test_kinova_saturation.py", "tests/test_hardware_kinova_current.py"]),
    # the fixture builders: the clearances, layouts and seeds a scene promises
    "scenes": (["chamfer/scenes/base.py", "chamfer/scenes/fixture.py", "chamfer/scenes/geometry.py",
                "chamfer/scenes/peg_in_hole.py", "chamfer/scenes/multi_tier.py",
                "chamfer/scenes/keyed_maze.py", "chamfer/scenes/sun_gear.py",
                "chamfer/scenes/forward_clutch.py"],
               ["tests/test_scene_peg_in_hole.py", "tests/test_scene_multi_tier.py",
                "tests/test_scene_keyed_maze.py", "tests/test_scene_sun_gear.py",
                "tests/test_scene_forward_clutch.py", "tests/test_scene_mjcf.py",
                "tests/test_scene_parts.py", "tests/test_audit.py"]),
}
# tests too slow to run per mutant (seconds of CPU each), left out of a module's run
DESELECT = ["tests/test_controllers_laws.py::test_an_hollerbach_jinv_hybrid_unstable_where_pinv_is_stable",
            "tests/test_hardware_kinova_current.py::test_peg_in_hole_accepts_on_the_kinova",
            # a real-time loopback run against a spawned emulator (13 s)
            "tests/test_hardware_udp_link.py::test_a_short_loopback_run_is_the_in_process_run_when_no_period_is_missed"]
# mutmut's CPU-time limit per mutant is (tests' clean time + constant) * multiplier * 2
TIMEOUT = {"timeout_multiplier": 3.0, "timeout_constant": 2.0}


def stage(name: str) -> Path:
    """A fresh plain copy of the package and the tests, configured for one module."""
    mutate, tests = MODULES[name]
    root = STAGES / name
    if root.exists():
        shutil.rmtree(root)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    for src, dst in LAYOUT.items():
        target = root / dst
        if src == "chamfer":
            target.mkdir(parents=True)
            for f in (ROOT / src).glob("*.py"):
                shutil.copy2(f, target / f.name)
        else:
            shutil.copytree(ROOT / src, target, ignore=ignore)
    for data in DATA:
        shutil.copytree(ROOT / data, root / data, ignore=ignore)
    shutil.copy2(SCOPE, root / SCOPE.name)
    for t in tests:
        if not (ROOT / t).exists():
            raise SystemExit(f"tools/mutation.py: {name}: no test file {t}")

    def strings(xs):
        return "[" + ", ".join(f'"{x}"' for x in xs) + "]"
    toml = ["[tool.mutmut]", 'source_paths = ["chamfer"]',
            f"only_mutate = {strings(mutate)}",
            f"do_not_mutate = {strings(SKIP)}",
            f"pytest_add_cli_args_test_selection = {strings(tests)}",
            f"also_copy = {strings(DATA + [SCOPE.name])}",
            f'pytest_add_cli_args_stats_run = ["-p", "{SCOPE.stem}"]',
            # the chamfer plugin collects task files' scenarios: integration, not unit, tests
            'pytest_add_cli_args = ["-p", "no:cacheprovider", "-q", "-x", "-n", "0"'
            + "".join(f', "--deselect", "{t}"' for t in DESELECT) + "]",
            *(f"{k} = {v}" for k, v in TIMEOUT.items()),
            "", "[tool.pytest.ini_options]", 'testpaths = ["tests"]']
    (root / "pyproject.toml").write_text("\n".join(toml) + "\n")
    return root


def mutmut(name: str, *args: str, capture: bool = True) -> subprocess.CompletedProcess:
    # CHAMFER_JIT=0: a compiled kernel (chamfer/jit.py) runs as the plain Python it is
    # written in, so mutmut's trampoline in it dispatches to the mutant (numba would
    # compile neither the trampoline nor a mutant) and a mutant inside it is exercised
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", CHAMFER_JIT="0")
    return subprocess.run([sys.executable, "-m", "mutmut", *args], cwd=STAGES / name, env=env,
                          text=True, capture_output=capture)


def counts(name: str) -> dict[str, dict[str, int]] | None:
    """Mutant statuses per Python module of one staged module's last run."""
    if not (STAGES / name / "mutants").exists():
        return None
    out = mutmut(name, "results", "--all", "true").stdout
    per: dict[str, dict[str, int]] = {}
    for line in out.splitlines():
        if ":" not in line:
            continue
        mutant, status = (x.strip() for x in line.rsplit(":", 1))
        module = mutant.split(".x_")[0].split(".xǁ")[0]
        per.setdefault(module, {}).setdefault(status, 0)
        per[module][status] += 1
    return per


def survivors(name: str) -> list[str]:
    out = mutmut(name, "results", "--all", "true").stdout
    return [line.rsplit(":", 1)[0].strip() for line in out.splitlines()
            if line.strip().endswith((": survived", ": no tests"))]


def report(names) -> int:
    """Per Python module: killed (a test failed, or the mutant ran out of time), survived
    (the tests passed), untested (no test of the module calls the mutated function: a
    survivor too, and counted as one), other (mutmut's skipped or suspicious)."""
    print(f"{'module':40s} {'killed':>7s} {'survived':>9s} {'untested':>9s} {'other':>6s} "
          f"{'kill rate':>9s} {'95 % interval':>13s}")
    total: dict[str, int] = {}
    for name in names:
        per = counts(name)
        if per is None:
            print(f"{name:40s} (not run)")
            continue
        sub: dict[str, int] = {}
        for module in sorted(per):
            for k, v in per[module].items():
                total[k] = total.get(k, 0) + v
                sub[k] = sub.get(k, 0) + v
            _row(module, per[module])
        if len(per) > 1:
            _row(f"{name} ({len(per)} files)", sub)
    _row("all", total)
    return 0


KILLED = ("killed", "timeout", "segfault")


def _row(name: str, c: dict[str, int]) -> None:
    killed = sum(c.get(k, 0) for k in KILLED)
    survived, untested = c.get("survived", 0), c.get("no tests", 0)
    other = sum(c.values()) - killed - survived - untested
    n = killed + survived + untested
    rate = killed / n if n else float("nan")
    lo, hi = wilson(killed, n)
    print(f"{name:40s} {killed:7d} {survived:9d} {untested:9d} {other:6d} {rate:9.1%} "
          f"{lo:6.1%}–{hi:.1%}")


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The 95 % Wilson interval of a kill rate of k in n: a sample's figure is a range (the
    normal approximation's ±, wrong near 100 %, would reach past it)."""
    if n == 0:
        return float("nan"), float("nan")
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("modules", nargs="*", metavar="MODULE",
                    help=f"of {', '.join(MODULES)} (default: all, one after the other)")
    ap.add_argument("--max-children", type=int, default=1,
                    help="mutants run at once (default 1: the machine is shared)")
    ap.add_argument("--list", action="store_true", help="the modules and their tests")
    ap.add_argument("--report", action="store_true", help="the last runs' figures only")
    ap.add_argument("--show", metavar="MUTANT", help="print one mutant's diff")
    ap.add_argument("--survivors", action="store_true", help="the surviving mutants' names")
    ap.add_argument("--sample", type=int, metavar="N",
                    help="run only N of the mutants not yet run, drawn at random (--seed)")
    ap.add_argument("--seed", type=int, default=0,
                    help="the sample's seed (default 0): the same seed, the same mutants")
    ap.add_argument("--keep", action="store_true",
                    help="reuse the staged tree (resume a run; re-run only untested mutants)")
    a = ap.parse_args()
    names = a.modules or list(MODULES)
    unknown = [n for n in names if n not in MODULES]
    if unknown:
        ap.error(f"unknown module {unknown[0]!r}; choose from {', '.join(MODULES)}")
    if a.list:
        for n, (mutate, tests) in MODULES.items():
            print(f"{n}: {' '.join(mutate)}\n    {' '.join(tests)}")
        return 0
    if a.show:
        owner = next((n for n in names if (STAGES / n / "mutants").exists()
                      and a.show in mutmut(n, "results", "--all", "true").stdout), names[0])
        print(mutmut(owner, "show", a.show).stdout)
        return 0
    if a.survivors:
        for n in names:
            for m in survivors(n):
                print(m)
        return 0
    if not a.report:
        for n in names:
            if not (a.keep and (STAGES / n).exists()):
                stage(n)
            which = sample(n, a.sample, a.seed) if a.sample else []
            r = mutmut(n, "run", "--max-children", str(a.max_children), *which, capture=False)
            if r.returncode not in (0, 1):
                return r.returncode
    return report(names)


def sample(name: str, n: int, seed: int = 0) -> list[str]:
    """``n`` of the module's mutants not yet run, drawn with ``seed``: an estimate of the
    kill rate (about ±5 % at n = 150 and a rate near 90 %; the report prints the 95 %
    interval) where the whole run would take hours."""
    if not (STAGES / name / "mutants").exists():  # generate them (and the test map) first
        mutmut(name, "run", "--max-children", "1", "no-such-mutant", capture=False)
    out = mutmut(name, "results", "--all", "true").stdout
    todo = sorted(line.rsplit(":", 1)[0].strip() for line in out.splitlines()
                  if line.strip().endswith(": not checked"))
    return random.Random(seed).sample(todo, min(n, len(todo))) if todo else ["no-such-mutant"]


if __name__ == "__main__":
    sys.exit(main())
