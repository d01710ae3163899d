"""The docs: the generated reference matches the code, names what the registries hold,
the site builds strictly, and the getting-started task file does what the page says."""

import subprocess
import sys
from pathlib import Path

import pytest

from chamfer import docgen

ROOT = Path(__file__).resolve().parent.parent


def test_committed_reference_pages_are_what_the_code_generates():
    stale = [name for name, text in docgen.generate().items()
             if not (docgen.OUT / name).exists() or (docgen.OUT / name).read_text() != text]
    assert not stale, f"run `python -m chamfer.docgen`: {stale} differ"


def test_reference_names_every_registered_skill_detector_signal_law_and_unit():
    from chamfer.automata.detectors import REGISTRY as DETECTORS
    from chamfer.automata.signals import signal_kinds
    from chamfer.automata.units import UNITS
    from chamfer.laws import LAWS
    from chamfer.skills import REGISTRY as SKILLS

    pages = docgen.generate()
    for name in SKILLS:
        assert f"## `{name}`" in pages["skills.md"]
    for kind in DETECTORS:
        assert f"| `{kind}` |" in pages["detectors.md"]
    for name in signal_kinds(("x", "y", "z", "rz")):
        assert f"| `{name}` |" in pages["signals.md"]
    for name in LAWS:
        assert f"## `{name}`" in pages["controllers.md"]
    for unit in UNITS:
        assert f"`{unit}`" in pages["units.md"]


def test_the_site_builds_strictly(tmp_path):
    out = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
                         cwd=ROOT, capture_output=True, text=True, env={"NO_MKDOCS_2_WARNING": "1",
                                                                        "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stderr[-3000:]
    assert (tmp_path / "getting-started" / "index.html").exists()
    assert len(list((ROOT / "docs").rglob("*.md"))) >= 6


@pytest.mark.parametrize("scenario", ["nominal", "hole too tight", "force reading lost"])
def test_the_getting_started_task_file_runs_its_scenarios(scenario):
    from chamfer.automata import load_task
    from chamfer.scenarios import run_scenario

    task = load_task(ROOT / "docs" / "examples" / "first_task.yaml")
    sc = next(s for s in task.scenarios if s.name == scenario)
    _, problems = run_scenario(task, sc, sc.seeds[0])
    assert not problems


def _nav_pages(node) -> list[str]:
    if isinstance(node, str):
        return [node]
    if isinstance(node, dict):
        return [p for v in node.values() for p in _nav_pages(v)]
    return [p for v in node for p in _nav_pages(v)]


def test_every_page_is_in_the_nav_and_the_readme_links_the_main_ones():
    import yaml

    class Loader(yaml.SafeLoader):  # mkdocs.yml names a Python function for Mermaid
        pass

    Loader.add_multi_constructor("tag:yaml.org,2002:python/", lambda loader, suffix, node: None)
    config = yaml.load((ROOT / "mkdocs.yml").read_text(), Loader=Loader)
    nav = _nav_pages(config["nav"])
    pages = sorted(str(p.relative_to(ROOT / "docs")) for p in (ROOT / "docs").rglob("*.md"))
    assert sorted(set(nav)) == pages and len(nav) == len(set(nav))
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 300
    for page in ("getting-started", "task-language", "reference/task-files", "reference/api", "robots",
                 "parts", "choosing-a-search", "tuning", "results", "testing", "performance",
                 "architecture", "extending"):
        assert f"(docs/{page}.md)" in readme, page


@pytest.mark.parametrize("path", [p for paths in docgen.API.values() for p in paths])
def test_the_public_api_is_documented_and_its_parameters_are_its_own(path):
    import inspect
    import re

    obj = docgen._object(path)
    doc = inspect.cleandoc(obj.__doc__ or "")
    assert len(doc) > 40, f"{path} has no docstring"
    section = re.search(r"^Parameters[^\n]*:\n((?:[ ].*\n?|\n)*)", doc, re.M)
    if section:
        named = re.findall(r"^ {4}(\w+):", section.group(1), re.M)
        real = set(inspect.signature(obj).parameters)
        assert named and set(named) <= real, (path, set(named) - real)
