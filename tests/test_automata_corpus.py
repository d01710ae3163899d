"""Broken task files, each with the one error (or, under --strict, the warning) it must
give: ``tests/data/broken/*.yaml`` start with ``# expect: LINE:COL: message`` (or
``# expect-warning: ...``). Checked through the loader and through the CLI, which must
print exactly that one line and exit 2, never a traceback."""

from pathlib import Path

import pytest

from chamfer.automata import TaskError, load_task, validate
from chamfer.cli import main
from chamfer.laws import known as known_laws
from chamfer.skills import REGISTRY as SKILLS

BROKEN = sorted((Path(__file__).parent / "data" / "broken").glob("*.yaml"))


def expected(path: Path) -> tuple[str, str]:
    """The expected line; ``{laws}`` and ``{skills}`` stand for the registries' names
    (the message lists them, and every new law or skill would otherwise change it)."""
    head = path.read_text().splitlines()[0]
    kind, _, rest = head.partition(": ")
    assert kind in ("# expect", "# expect-warning"), head
    rest = rest.replace("{laws}", known_laws()).replace("{skills}", ", ".join(sorted(SKILLS)))
    return kind[2:], rest


def test_corpus_is_large_and_covers_the_kinds():
    assert len(BROKEN) >= 40
    names = {p.stem for p in BROKEN}
    for needed in ("yaml_tab_indent", "detector_unit_mismatch", "expr_import", "expr_attribute",
                   "expr_lambda", "expr_huge_exponent", "nondeterminism_guards_overlap",
                   "warn_unreachable", "warn_no_path_to_accept", "transition_unknown_state"):
        assert needed in names


@pytest.mark.parametrize("path", BROKEN, ids=[p.stem for p in BROKEN])
def test_exact_message_and_line(path):
    kind, want = expected(path)
    if kind == "expect":
        with pytest.raises(TaskError) as info:
            load_task(path)
        e = info.value
        assert e.file == str(path)
        assert f"{e.line}:{e.col}: {e.message}" == want
    else:
        warnings = validate(path)
        assert f"{path}:{want.replace(': ', ': warning: ', 1)}" in warnings


@pytest.mark.parametrize("path", BROKEN, ids=[p.stem for p in BROKEN])
def test_cli_prints_one_located_line_and_exits_2(path, capsys):
    kind, want = expected(path)
    argv = ["validate", str(path)] + (["--strict"] if kind == "expect-warning" else [])
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "Traceback" not in "\n".join(err)
    if kind == "expect":
        assert err == [f"{path}:{want}"]
    else:
        assert f"{path}:{want.replace(': ', ': warning: ', 1)}" in err
