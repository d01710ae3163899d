"""docs/extending.md, tested: a new skill, detector kind and control law, each one file
(docs/examples/extending/) plus one registry line, registered into the real registries,
checked by the loader and the schema, documented by docgen and run. The page shows these
very files (it includes them), so if its instructions stop working, this fails."""

import importlib.util
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from chamfer import docgen, laws
from chamfer.automata import TaskError, load_task, load_task_text

ROOT = Path(__file__).resolve().parent.parent
HERE = ROOT / "docs" / "examples" / "extending"
TASK = HERE / "extending_task.yaml"
PAGE = ROOT / "docs" / "extending.md"


def _module(name: str):
    spec = importlib.util.spec_from_file_location(f"extending_{name}", HERE / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture
def extended(monkeypatch):
    """The page's three registry lines, on the real registries (undone afterwards)."""
    from chamfer import controllers, skills
    from chamfer.automata import detectors

    skill, kind, law = _module("slot_scan").SlotScan, _module("settle").Settle, _module("joint_damped").JointDamped
    monkeypatch.setitem(skills.REGISTRY, skill.name, skill)
    monkeypatch.setitem(detectors.REGISTRY, kind.kind, kind)
    monkeypatch.setitem(controllers.REGISTRY, law.name, law)
    return skill, kind, law


def test_the_page_shows_the_files_the_tests_run():
    page = PAGE.read_text()
    for name in ("slot_scan.py", "settle.py", "joint_damped.py", "extending_task.yaml", "run_extended.py"):
        assert f'--8<-- "docs/examples/extending/{name}"' in page, name
    # the registry lines the page tells a script to write are the script's
    script = (HERE / "run_extended.py").read_text()
    for line in ("skills.REGISTRY[SlotScan.name] = SlotScan", "detectors.REGISTRY[Settle.kind] = Settle",
                 "controllers.REGISTRY[JointDamped.name] = JointDamped"):
        assert line in script


def test_the_extended_task_validates_and_its_declarations_are_checked(extended, capsys):
    from chamfer.cli import main

    assert main(["validate", str(TASK), "--strict"]) == 0, capsys.readouterr().err
    text = TASK.read_text()
    for bad, message in [
        (("joint_damping: 1.5", "joint_dampin: 1.5"), "did you mean 'joint_damping'"),
        (("joint_damping: 1.5", "joint_damping: 3 N"), "joint_damping"),
        (("within: 3 N", "within: 3 mm"), "within"),
        (("within: 3 N", "within: -3 N"), "positive"),
        (("at: 15 N, ", ""), "needs 'at'"),
        (("amplitude: 12 mm", "amplitude: 12 N"), "amplitude"),
        (("axis: x, amplitude", "axis: q, amplitude"), "axis"),
    ]:
        with pytest.raises(TaskError, match=message) as e:
            load_task_text(text.replace(*bad), "extending_task.yaml")
        assert e.value.line is not None, message


def test_without_the_registry_lines_chamfer_refuses_the_task_where_it_is_written():
    with pytest.raises(TaskError, match="unknown controller type 'joint_damped'"):
        load_task(TASK)


def test_declared_parameters_reach_the_schema_and_the_generated_reference(extended):
    from chamfer.automata.jsonschema import task_schema

    skill, kind, law = extended
    schema = json.dumps(task_schema(), ensure_ascii=False)
    for p in (*skill.params.values(), *kind.params.values(), *law.params.values()):
        assert p.doc in schema
    assert '"slot_scan"' in schema and '"joint_damped"' in schema and '"settle"' in schema

    skills_md, detectors_md, laws_md = docgen.skills_page(), docgen.detectors_page(), docgen.controllers_page()
    assert "## `slot_scan`" in skills_md and "| `amplitude` | length > 0 | required |" in skills_md
    assert "| `speed` | speed > 0 | `0.01 m/s` |" in skills_md
    assert "## `settle`" in detectors_md and "| `within` | force > 0 | `1 N` |" in detectors_md
    assert re.search(r"\| `settle` \| `settle` \| `settle`, `at`, `within`, `hold` \|", detectors_md)
    assert "## `joint_damped`" in laws_md and "| `joint_damping` | number | `2` |" in laws_md
    assert laws.params_of("joint_damped")["joint_damping"].default == 2.0


def test_the_extended_task_runs_its_scenarios(extended):
    from chamfer.scenarios import run_scenario

    task = load_task(TASK)
    (nominal,) = task.scenarios
    for seed in nominal.seeds[:1]:  # every seed: the command-line test below
        result, unmet = run_scenario(task, nominal, seed)
        assert not unmet, (seed, unmet)
        assert result.controller == "joint_damped"
        assert [e["name"] for e in result.events][:1] == ["resting"]  # the new kind fired


def test_the_pages_script_runs_as_a_user_runs_it():
    # CHAMFER_JIT=0: the script's route is checked, not the compiled kernels (the same numbers
    # in plain Python, without numba's import and cache load: about 1 s of CPU)
    env = {**__import__("os").environ, "CHAMFER_JIT": "0"}
    out = subprocess.run([sys.executable, str(HERE / "run_extended.py"), "3"], capture_output=True,
                         text=True, timeout=600, env=env)
    assert out.returncode == 0, out.stdout + out.stderr
    assert out.stdout.startswith("accept") and "search -> insert" in out.stdout


def test_in_chamfers_own_tree_a_law_is_its_file_and_one_line_in_LAWS(tmp_path):
    """The page's in-tree route: the file in controllers/ and one line in LAWS; the
    declarations are read from the source, nothing imported."""
    folder = tmp_path / "controllers"
    shutil.copytree(ROOT / "controllers", folder, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(HERE / "joint_damped.py", folder)
    init = folder / "__init__.py"
    text = init.read_text()
    assert text.count('    "position:PositionControl",') == 1
    init.write_text(text.replace('    "position:PositionControl",',
                                 '    "position:PositionControl",\n    "joint_damped:JointDamped",'))
    declared, common = laws.read_source(folder)
    assert declared["joint_damped"].params == _module("joint_damped").JointDamped.params
    assert declared["joint_damped"].cite == "001 eq. 15.9, with joint damping"
    assert set(declared) == set(laws.LAWS) | {"joint_damped"} and common == dict(laws.COMMON)


def test_the_laws_declarations_read_from_source_are_the_live_registrys():
    """chamfer/laws.py reads the laws' declarations from their source while the laws are
    not imported (the loader must not load pinocchio) and from the registry once they
    are: the two readings are the same."""
    probe = ("import json, sys\n"
             "from chamfer import laws\n"
             "src = {n: repr(l) for n, l in laws.LAWS.items()}, repr(dict(laws.COMMON))\n"
             "assert 'chamfer.controllers' not in sys.modules and 'pinocchio' not in sys.modules\n"
             "import chamfer.controllers\n"
             "live = {n: repr(l) for n, l in laws.LAWS.items()}, repr(dict(laws.COMMON))\n"
             "print(json.dumps([src, live]))\n")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    src, live = json.loads(out.stdout.splitlines()[-1])
    assert src == live
    assert "nac" in src[0] and "ifc" in src[0]["implicit"]


def test_an_installed_package_extends_the_chamfer_command_and_its_workers(tmp_path):
    """The page's route for the command line: a package whose entry point (group
    ``chamfer.extensions``) names a module holding the three registry lines. ``chamfer
    validate`` and ``chamfer test --jobs 2`` (worker processes) then know the new names."""
    site = tmp_path / "site"
    site.mkdir()
    for name in ("slot_scan.py", "settle.py", "joint_damped.py"):
        shutil.copy(HERE / name, site)
    (site / "my_cell_ext.py").write_text(
        "from chamfer import controllers, skills\n"
        "from chamfer.automata import detectors\n"
        "from joint_damped import JointDamped\nfrom settle import Settle\nfrom slot_scan import SlotScan\n\n"
        "skills.REGISTRY[SlotScan.name] = SlotScan\n"
        "detectors.REGISTRY[Settle.kind] = Settle\n"
        "controllers.REGISTRY[JointDamped.name] = JointDamped\n")
    info = site / "my_cell-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: my-cell\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[chamfer.extensions]\nmy_cell = my_cell_ext\n")
    # CHAMFER_JIT=0: the extension's route is checked, not the compiled kernels (the same
    # numbers in plain Python, without numba's import and cache load in each process)
    env = {**__import__("os").environ, "PYTHONPATH": str(site), "CHAMFER_JIT": "0"}

    def chamfer(*args):
        return subprocess.run([sys.executable, "-m", "chamfer.cli", *map(str, args)], capture_output=True,
                              text=True, env=env, cwd=tmp_path, timeout=900)

    r = chamfer("validate", TASK, "--strict")
    assert r.returncode == 0, r.stderr
    r = chamfer("test", TASK, "--jobs", "2")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "1/1 scenarios as expected" in r.stdout + r.stderr

    (site / "my_cell_ext.py").write_text("import no_such_module\n")
    r = chamfer("validate", TASK)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "extension 'my_cell' (my_cell_ext) failed to load: ModuleNotFoundError" in r.stderr
