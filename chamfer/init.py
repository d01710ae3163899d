"""`chamfer init DIR`: a new project that passes `chamfer test` and `pytest` as generated.

    DIR/
      tasks/peg_in_hole.yaml   the shipped peg-in-hole with two scenarios, and the schema
                               modeline for editors (task.schema.json beside it)
      task.schema.json         `chamfer schema`, for the YAML language server
      pyproject.toml           the pytest plugin's ini option: chamfer_tasks = ["tasks"]
      .gitignore               runs/ and *.rrd
      README.md                the three commands

Existing files are never overwritten: a name already there is an error and nothing is
written.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from .examples import resolve

MODELINE = "# yaml-language-server: $schema=../task.schema.json\n"
# quick scenarios (a few simulated seconds each): the project's tests stay fast
SCENARIOS = """scenarios:
  - name: nominal                   # the hole anywhere within +-15 mm: found by the spiral
    seeds: [1]
    expect: {outcome: accept, time_below: 30 s, peak_force_below: 80 N,
             visited: [approach, search, insert, accept]}
  - name: hole right below          # seed 16 draws the hole under the start: no search
    seeds: [16]
    expect: {outcome: accept, time_below: 10 s, visited: [approach, accept]}
"""

PYPROJECT = """[project]
name = "{name}"
version = "0.1.0"
description = "Assembly programs for Chamfer"
requires-python = ">=3.11"
dependencies = ["chamfer"]

[tool.pytest.ini_options]
# the Chamfer pytest plugin: one test per scenario seed of every task file under tasks/
chamfer_tasks = ["tasks"]
"""

GITIGNORE = """# Chamfer's event logs and Rerun recordings
runs/
*.rrd
__pycache__/
.pytest_cache/
"""

README = """# {name}

Chamfer task files: `tasks/*.yaml`, each with its scenarios (`chamfer examples` lists the
shipped ones; `chamfer examples --copy .` brings them here to borrow from).

    chamfer run tasks/peg_in_hole.yaml           # one run, a summary
    chamfer test tasks/ --jobs 2                 # every scenario seed, a table; exit 1 on a failure
    pytest                                       # the same scenarios as tests (CI)

"""


def task_text() -> str:
    """The shipped peg-in-hole with this project's two scenarios and the modeline."""
    text = resolve("peg_in_hole").read_text(encoding="utf-8")
    text = re.sub(r"^# yaml-language-server:.*\n", "", text)
    body = text.split("\nscenarios:", 1)[0].rstrip("\n")
    return MODELINE + body + "\n\n" + SCENARIOS


def files(name: str) -> dict[str, str]:
    from chamfer.automata.jsonschema import task_schema

    return {"tasks/peg_in_hole.yaml": task_text(),
            "task.schema.json": json.dumps(task_schema(), indent=2) + "\n",
            "pyproject.toml": PYPROJECT.format(name=name),
            ".gitignore": GITIGNORE,
            "README.md": README.format(name=name)}


class Refused(Exception):
    """Something is in the way; nothing was written."""


def init(folder: Path) -> list[Path]:
    if folder.exists() and not folder.is_dir():
        raise Refused(f"chamfer init: {folder} exists and is not a directory")
    name = re.sub(r"[^A-Za-z0-9._-]+", "-", folder.resolve().name).strip("-.") or "assembly"
    planned = {folder / rel: text for rel, text in files(name).items()}
    there = [str(p) for p in planned if p.exists()]
    if there:
        raise Refused(f"chamfer init: {', '.join(there)} already there; nothing written")
    for path, text in planned.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return list(planned)


def main(args) -> int:
    folder = Path(args.dir)
    written = init(folder)
    print(f"created {folder}: " + ", ".join(str(p.relative_to(folder)) for p in written))
    print(f"  cd {folder} && chamfer test tasks/ && pytest")
    return 0
