"""Property test with a seeded mutator: thousands of random corruptions of valid task
files (lines deleted, duplicated, swapped, re-indented; tokens replaced by other tokens
or by hostile ones; characters inserted or dropped). Every case must either load, or
raise TaskError with a one-line ``file:line:col: message`` whose line exists; a case
that loads must also check, draw, compile and run a few ticks without an exception
outside the executor's fault path. Anything else (KeyError, TypeError, a traceback) is
a loader bug, and the failing case is printed so it can be replayed."""

import gc
import random
import re
from pathlib import Path

import numpy as np
import pytest

from chamfer.automata import Executor, TaskError, compile_task
from chamfer.automata.graph import render
from chamfer.automata.loader import load_task_text
from chamfer.signal_stage import SignalStage
from chamfer.automata.validate import check

ROOT = Path(__file__).parent.parent
SOURCES = [ROOT / "tasks" / "peg_in_hole.yaml", ROOT / "tasks" / "multi_tier.yaml",
           ROOT / "tests" / "data" / "minimal.yaml"]
HOSTILE = ["__import__('os')", "().__class__", "lambda: 1", "**", "9 ** 9 ** 9", "1e999", "-1e308",
           "nan", "[", "]", "{", "}", ":", "&a", "*a", "!!python/object:os.system", "'", '"', "\t",
           "- ", "~", "null", "true", "0", "-0", "reset(search)", "reset(nowhere)", "layer[0]",
           "x.real", "len(tops)", "tops + [1]", "'s' * 9", "not", "and", "in", "mm", "N*m", "deg",
           "Hz", "1 s", "-15 N", "resume: true", "history: shallow", "priority: 1", "use: nope",
           "if: true", "{on: done, to: fault}", "states: {}", "initial: []", "final: true", "<<: *a"]
TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|\d+(?:\.\d+)?|[^\sA-Za-z0-9_]")
CASES = 2000


def mutate(text: str, rng: random.Random, vocab: list[str]) -> str:
    lines = text.splitlines()
    for _ in range(rng.randint(1, 3)):
        if not lines:
            break
        i = rng.randrange(len(lines))
        op = rng.randrange(7)
        if op == 0:
            del lines[i]
        elif op == 1:
            lines.insert(i, lines[i])
        elif op == 2:
            j = rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == 3:
            lines[i] = (" " * rng.choice([1, 2, 4])) + lines[i] if rng.random() < 0.5 else lines[i].lstrip()
        elif op in (4, 5):
            toks = list(TOKEN.finditer(lines[i]))
            if toks:
                m = rng.choice(toks)
                new = rng.choice(HOSTILE if op == 5 else vocab)
                lines[i] = lines[i][:m.start()] + new + lines[i][m.end():]
        else:
            k = rng.randrange(len(lines[i]) + 1)
            if rng.random() < 0.5:
                lines[i] = lines[i][:k] + rng.choice(" :,{}[]#'\"-\t*&!|>") + lines[i][k:]
            else:
                lines[i] = lines[i][:k] + lines[i][k + 1:]
    return "\n".join(lines) + "\n"


def exercise(task) -> None:
    check(task)
    render(task, "mermaid")
    render(task, "dot")
    ex = Executor(compile_task(task), task.axes)
    sb = SignalStage(task.axes)
    n = len(task.axes)
    pose = np.zeros(n)
    ex.start(sb.update(0.0, pose, np.zeros(n), np.zeros(6)), pose)
    for k in range(1, 30):
        fz = 40.0 if k % 10 < 5 else 0.0
        ex.tick(sb.update(k * 0.01, pose, np.zeros(n), [0, 0, fz, 0, 0, 0]), pose)


@pytest.fixture
def collector_off():
    """The cyclic garbage collector paused: each load's tree outlives its young
    generations, so it would sweep the whole process heap every few loads (a fifth to a
    quarter of the CPU of 2,000 loads). It only frees reference cycles; no case relies on
    that. The cycles left (about 50 MB) are freed at the end, in this test's time."""
    gc.disable()
    yield
    gc.enable()
    gc.collect()


@pytest.mark.usefixtures("collector_off")
def test_mutated_task_files_never_raise_anything_but_located_task_errors():
    rng = random.Random(20240611)
    texts = [p.read_text() for p in SOURCES]
    vocab = sorted({t for text in texts for t in TOKEN.findall(text)})
    loaded = errors = 0
    for case in range(CASES):
        text = mutate(rng.choice(texts), rng, vocab)
        try:
            task = load_task_text(text, "m.yaml")
        except TaskError as e:
            errors += 1
            s = str(e)
            assert "\n" not in s and re.match(r"^(m\.yaml|<override [^>]*>):\d+:\d+: \S", s), (case, s)
            assert 1 <= e.line <= text.count("\n") + 1, (case, s)
            continue
        except Exception as e:  # noqa: BLE001 - the property under test
            raise AssertionError(f"case {case}: {type(e).__name__}: {e}\n---\n{text}") from e
        loaded += 1
        try:
            exercise(task)
        except Exception as e:  # noqa: BLE001
            raise AssertionError(f"case {case} loads but fails: {type(e).__name__}: {e}\n---\n{text}") from e
    # both outcomes are exercised in quantity (a mutator that only breaks YAML proves little)
    assert errors > CASES // 4 and loaded > CASES // 20, (errors, loaded)



def _full_python_error(text: str) -> str:
    """The located error of the whole text read by the pure-Python parser."""
    import yaml

    from chamfer.automata import source
    with pytest.raises(yaml.MarkedYAMLError) as e:
        source._parse(text, "m.yaml", yaml.SafeLoader)
    m, e = e.value.problem_mark, e.value
    return f"m.yaml:{m.line + 1}:{m.column + 1}: YAML syntax error: " + " ".join(filter(None, [e.context, e.problem]))


def test_a_yaml_error_read_from_the_last_key_libyaml_read_is_the_whole_texts():
    import yaml

    from chamfer.automata import source

    head = "name: a\nrobot: adeptone\nstates:\n  s: {final: true}\n"
    bad = "scenarios:\n  - {seed: 1\n    x: 2\n"
    deep = "scenarios:\n  - name: n\n    expect:\n      outcome: accept\n      visited: [a\n        b: 1\n"
    flow = "scenarios:\n  - expect: {outcome: accept,\n      paths: {a: [x,\n          y]},\n      visited: [a, b}\n"
    texts = {"after a top-level key": head + bad,
             "a tab above it (libyaml reads it as a blank)": head.replace("a\n", "a\t\n", 1) + bad,
             "a tag above it (libyaml ends it at a flow indicator)":
                 head.replace("{final: true}", "{final: !!str, y: 1}") + bad,
             "an anchor above it": head.replace("adeptone", "&r adeptone") + bad,
             "an explicit document": "---\n" + head + bad,
             "a complex key above it": "? [a]\n: 1\n" + head + bad,
             "after a nested key": head + deep,
             "a dash and a key on one line": head + deep.replace("n\n    expect", "n\n  - expect"),
             "an item not on its dash's line": head + deep.replace("- name", "-\n    name"),
             "an alias after the key": head + deep.replace("[a", "[*a"),
             "a key first on its line in a flow mapping": head + flow,
             "an item first on its line in nested flow collections": head + flow.replace("y]}", "y}}")}
    for why, text in texts.items():
        with pytest.raises(TaskError) as e:
            source.parse_yaml(text, "m.yaml")
        if why == "an alias after the key":   # refused as read, where it is
            with pytest.raises(TaskError) as whole:
                source._parse(text, "m.yaml", yaml.SafeLoader)
            assert str(e.value) == str(whole.value) == \
                "m.yaml:9:17: YAML aliases (*name) are not allowed in task files"
        else:
            assert str(e.value) == _full_python_error(text), why
    # where it restarts: the last key (or flow-sequence item) first on its line libyaml
    # read, above any tab or tag, with the keys and dashes of the block collections that
    # enclose it and the openers of the flow collections
    restart = {why: source._restart(text, 99) for why, text in texts.items()}
    below = [(4, 0, "k:"), (5, 2, "-"), (6, 4, "k:")]
    above = [(4, 0, "k:"), (5, 2, "-"), (5, 4, "k:")]   # the block entries above a flow collection
    assert restart == {"after a top-level key": (4, []), "a tab above it (libyaml reads it as a blank)": (4, []),
                       "a tag above it (libyaml ends it at a flow indicator)": (4, []),
                       "an anchor above it": (1, []), "an explicit document": (0, []),
                       "a complex key above it": (0, []),
                       "after a nested key": (8, below), "an alias after the key": (8, below),
                       "a dash and a key on one line": (8, [(4, 0, "k:"), (6, 2, "-"), (6, 4, "k:")]),
                       "an item not on its dash's line": (4, []),
                       "a key first on its line in a flow mapping": (8, [*above, (5, 7, "{")]),
                       "an item first on its line in nested flow collections":
                           (7, [*above, (5, 7, "{k: {k: [")])}
    assert source._restart(head + bad, 1) == (1, [])
    assert source._restart(head + deep, 7) == (7, below)
    assert source._restart(head + deep, 6) == (6, below[:2])
