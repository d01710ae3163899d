"""What a command builds before it answers: ``main`` builds the argument parser of the
command given alone, with every command still listed by ``--help`` and among the
choices; a wrong scene parameter is refused at its line, in a fresh interpreter as a
user runs it."""

import subprocess
import sys
from pathlib import Path

import pytest

from chamfer import cli, cli_checks

TASKS = Path(__file__).resolve().parent.parent / "tasks"


def test_a_wrong_scene_parameter_is_still_refused_at_its_line(tmp_path):
    """An unknown fixture parameter is one located line naming the one it resembles."""
    text = (TASKS / "peg_in_hole.yaml").read_text()
    assert "  params:\n" in text
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("  params:\n", "  params:\n    hole_diametre: 58 mm\n", 1))
    out = subprocess.run([sys.executable, "-m", "chamfer.cli", "validate", str(bad)], capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 2 and out.stdout == ""
    line = out.stderr.strip()
    assert line.startswith(f"{bad}:") and "did you mean 'hole_diameter'" in line and "\n" not in line


def test_main_builds_the_parser_of_the_command_given_alone(monkeypatch, capsys):
    made = []

    class Counted(cli_checks.Parser):
        def __init__(self, *args, **kw):
            made.append(kw.get("prog"))
            super().__init__(*args, **kw)

    monkeypatch.setattr(cli, "Parser", Counted)
    assert cli.main(["schema", "--bogus"]) == 2
    assert made == ["chamfer", "chamfer schema"]
    assert capsys.readouterr().err == "chamfer: unrecognized arguments: --bogus (see chamfer --help)\n"


def test_every_command_is_listed_and_its_own_options_are_parsed(capsys):
    assert cli.main(["--help"]) == 0
    listing = " ".join(capsys.readouterr().out.split())   # as read, not as wrapped
    for name, text, _ in cli.COMMANDS:
        assert f" {name} {text} " in listing
    assert cli.main(["bogus"]) == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'bogus' (choose from " + ", ".join(f"'{n}'" for n, _, _ in cli.COMMANDS) + ")" in err
    assert cli.main(["run", "--help"]) == 0
    assert "--max-time MAX_TIME" in capsys.readouterr().out
    assert cli.main(["run", str(TASKS / "peg_in_hole.yaml"), "--max-time", "nan"]) == 2
    assert "--max-time: expected a finite number > 0, got 'nan'" in capsys.readouterr().err


@pytest.mark.parametrize("argv, said", [
    (["validate", "run"], "run: no such task file or shipped example"),
    (["graph", "--format", "png", "schema"], "chamfer graph: argument --format: invalid choice: 'png'")])
def test_a_word_naming_another_command_changes_nothing(argv, said, capsys):
    """Both named commands get parsers; the first is still the command."""
    assert cli.main(argv) == 2
    assert capsys.readouterr().err.startswith(said)
