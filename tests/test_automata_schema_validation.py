"""`chamfer schema` as an editor uses it: every task file we ship validates against it,
and a file the loader rejects for its shape is rejected by the schema too."""

import json
from pathlib import Path

import re

import jsonschema
import pytest
import yaml

from chamfer.automata.jsonschema import task_schema


class Yaml12(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """Booleans as YAML 1.2 (and yaml-language-server) read them: only true/false. PyYAML's
    1.1 rules would turn the key ``on:`` into True. libyaml's parser where PyYAML has it
    (the resolver and constructor are the same Python ones: the same values)."""


Yaml12.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag != "tag:yaml.org,2002:bool"]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
Yaml12.add_implicit_resolver("tag:yaml.org,2002:bool",
                             re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))


def load(path):
    """The file as the editor's JSON sees it: a mapping's keys are strings (a seed of
    ``paths: {1: [...]}`` is "1")."""
    return json.loads(json.dumps(yaml.load(path.read_text(), Loader=Yaml12)))

ROOT = Path(__file__).parent.parent
TASKS = sorted((ROOT / "tasks").glob("*.yaml"))
# the examples too: their scenes come from the user's own part files (fixture: {mesh: ...})
EXAMPLES = sorted((ROOT / "examples").glob("*.yaml"))


@pytest.fixture  # per test: each test that validates builds the schema (mutation testing sees it)
def validator():
    return jsonschema.Draft202012Validator(task_schema())


def test_the_schema_is_a_draft_2020_12_schema():
    """Checked against the metaschema once (a quarter of a second): the tests below
    validate with the same schema, built anew for each."""
    jsonschema.Draft202012Validator.check_schema(task_schema())


@pytest.mark.parametrize("path", TASKS + EXAMPLES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_shipped_task_files_validate(validator, path):
    errors = sorted(validator.iter_errors(load(path)), key=str)
    assert not errors, "\n".join(f"{'/'.join(map(str, e.path))}: {e.message}" for e in errors[:5])


def test_shape_errors_are_caught(validator):
    doc = load(TASKS[0])
    doc["controller"]["type"] = "nak"
    doc["states"][next(iter(doc["states"]))]["behavior"] = {}  # American spelling: unknown key
    messages = [e.message for e in validator.iter_errors(doc)]
    assert any("nak" in m for m in messages) and any("behavior" in m for m in messages)


def _peg():
    """The reference task with a composite state: ``search`` chooses its first child."""
    doc = load(ROOT / "tests" / "data" / "peg_in_hole.yaml")
    doc["states"]["search"].update(
        initial=[{"if": "z > 10 mm", "to": "wide"}, {"to": "narrow"}],
        states={"wide": {"transitions": [{"on": "done", "to": "fault"}]},
                "narrow": {"transitions": [{"on": "done", "to": "fault"}]}})
    return doc


def test_initial_choices_and_a_success_rate_validate(validator):
    doc = _peg()
    doc["scenarios"].append({"name": "rate", "trials": 10, "expect": {"success_rate": {"at_least": 0.8}}})
    assert not list(validator.iter_errors(doc))


def test_an_expectation_per_robot_validates(validator):
    doc = _peg()
    doc["scenarios"][0]["expect"].update(outcome={"adeptone": "accept", "kinova_gen3_lite": "fault"},
                                         visited={"adeptone": ["approach", "accept"], "kinova": ["approach"]},
                                         events={"adeptone": ["contact"], "kinova": []})
    assert not list(validator.iter_errors(doc))


def test_paths_per_seed_validate_for_every_robot_and_per_robot(validator):
    doc = _peg()
    doc["scenarios"][0]["expect"]["paths"] = {"1": ["approach", "accept"]}
    assert not list(validator.iter_errors(doc))
    doc["scenarios"][0]["expect"]["paths"] = {"adeptone": {"1": ["approach", "accept"]}, "kinova": {}}
    assert not list(validator.iter_errors(doc))


def _search(**kw):
    return lambda d: d["states"]["search"].update(**kw)


# what the loader refuses for its shape, the schema refuses too (an editor shows it)
@pytest.mark.parametrize("edit", [
    _search(states=3),
    _search(initial=[{"if": "z > 10 mm"}]),                      # a choice needs 'to'
    _search(initial=[{"when": "z > 10 mm", "to": "wide"}]),
    lambda d: d["scenarios"][0].update(trials="ten"),
    lambda d: d["scenarios"][0].update(trials=0),
    lambda d: d["detectors"].update(both={"any": "contact"}),
    lambda d: d["detectors"].update(both={"all": ["contact"]}),
    lambda d: d["controller"].update(springs="robots"),
    lambda d: d["scenarios"][0]["expect"].update(visited={"adeptone": ["approach"], "ur5": ["approach"]}),
    lambda d: d["scenarios"][0]["expect"].update(outcome={"adeptone": "accept", "kinova": "success"}),
    lambda d: d["scenarios"][0]["expect"].update(events=[3]),
    lambda d: d["scenarios"][0]["expect"].update(paths={"one": ["approach"]}),   # a seed is a number
    lambda d: d["scenarios"][0]["expect"].update(paths={"1": "approach"}),        # a path is a list
    lambda d: d["scene"].update(fixture=3),
    lambda d: d["scene"].update(fixture={"mesh": "plate.stl", "mjcf": "cell.xml"}),  # one source
    lambda d: d["scene"].update(part={"mesh": "peg.stl", "sectors": 721}),
], ids=["states", "choice-without-to", "choice-key", "trials-text", "trials-0", "any-not-list",
        "all-of-one", "law-choice", "visited-unknown-robot", "outcome-per-robot-value",
        "event-not-a-name", "paths-seed-a-word", "paths-not-a-list", "fixture-a-number", "fixture-two-sources", "part-sectors"])
def test_the_schema_refuses_what_the_loader_refuses_for_its_shape(validator, edit):
    doc = _peg()
    edit(doc)
    assert list(validator.iter_errors(doc))
