"""The `chamfer` command as a user meets it: exit codes, one-line errors, the summary."""

import json
import os
from pathlib import Path

import pytest

from cli_helpers import chamfer, spawned

ROOT = Path(__file__).parent.parent
TASK = ROOT / "tasks" / "peg_in_hole.yaml"


def test_validate_accepts_the_default_task():
    r = spawned("validate", TASK)  # the command as a process: the entry point itself
    assert r.returncode == 0, r.stderr
    assert "ok" in r.stdout


@pytest.mark.parametrize("old,new,where,message", [
    ("skill: spiral", "skill: spirale", "skill", "unknown skill 'spirale'"),
    ("above: 8 N, hold: 20 ms", "above: 8 mm, hold: 20 ms", "contact", "expects force, got length"),
    ("to: insert}", "to: inserted_state}", "to", "unknown state 'inserted_state'"),
])
def test_broken_task_gives_one_line_with_its_line_number(tmp_path, old, new, where, message):
    text = TASK.read_text()
    assert old in text
    broken = tmp_path / "broken.yaml"
    broken.write_text(text.replace(old, new, 1))
    line = next(i for i, l in enumerate(broken.read_text().splitlines(), 1) if new in l)
    for cmd in ("validate", "run"):
        r = chamfer(cmd, broken, cwd=tmp_path)
        assert r.returncode == 2
        assert "Traceback" not in r.stderr
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1, r.stderr
        assert lines[0].startswith(f"{broken}:{line}:") and message in lines[0]


def test_missing_file_and_bad_set_are_usage_errors(tmp_path):
    r = chamfer("run", tmp_path / "nope.yaml")
    assert r.returncode == 2 and "no such task file" in r.stderr and "Traceback" not in r.stderr
    r = chamfer("run", TASK, "--set", "depth")
    assert r.returncode == 2 and "name=value" in r.stderr


def test_run_prints_summary_and_json_and_writes_the_event_log(tmp_path):
    log = tmp_path / "events.jsonl"
    r = chamfer("run", TASK, "--json", "--log", log, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["outcome"] == "accept"
    assert summary["visited"] == ["approach", "search", "insert", "accept"]
    assert [e["name"] for e in summary["events"]] == ["contact", "force_dropped", "inserted"]
    assert summary["real_time_factor"] > 0 and summary["peak_force"] > 0
    records = [json.loads(l) for l in log.read_text().splitlines()]
    assert records[0]["kind"] == "run"
    assert [r["name"] for r in records[1:-1]] == ["contact", "force_dropped", "inserted"]
    assert records[-1] == {"kind": "end", "outcome": "accept", "t": summary["sim_time"], "reason": None}


def test_run_reproduces_a_scenario_and_checks_it(tmp_path):
    # the summary a person reads (the run above is the same task's other run, as JSON)
    r = chamfer("run", TASK, "--scenario", "false found hole", "--log", tmp_path / "e.jsonl", cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "search → insert → search" in r.stdout and "as expected" in r.stdout
    for word in ("ACCEPT", "real time", "approach → search → insert → search", "insert → accept",
                 "peak contact force", "event log"):
        assert word in r.stdout
    r = chamfer("run", TASK, "--scenario", "nope", cwd=tmp_path)
    assert r.returncode == 2 and "no scenario 'nope'" in r.stderr


def test_unknown_robot_or_controller_is_one_line(tmp_path):
    for flag, value in (("--robot", "kinova_x"), ("--controller", "nak")):
        r = chamfer("run", TASK, flag, value, cwd=tmp_path)
        assert r.returncode == 2 and "Traceback" not in r.stderr
        assert r.stderr.strip().startswith(f"chamfer: unknown {flag[2:]} {value!r}")


def test_the_literature_alias_of_a_law_is_accepted_and_unknown_names_list_it(tmp_path):
    from chamfer.controllers import canonical

    assert canonical("ifc") == "implicit" and canonical("nac") == "nac"
    r = chamfer("sweep", TASK, "--controller", "nac,ifcc", "--trials", "1", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "unknown controller 'ifcc'" in r.stderr and "ifc (= implicit)" in r.stderr


def test_validate_checks_every_file_given_and_fails_if_any_is_bad(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(TASK.read_text().replace("skill: spiral", "skill: spirale"))
    r = chamfer("validate", TASK, bad, tmp_path / "missing.yaml", cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stdout.strip() == f"{TASK}: ok"
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 2 and "unknown skill 'spirale'" in lines[0] and "no such task file" in lines[1]


def test_an_internal_error_is_one_line_naming_where_its_traceback_went(tmp_path, monkeypatch, capsys):
    import tempfile

    from chamfer.cli_checks import EXIT_INTERNAL, internal_error

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))   # the traceback file lands here
    try:
        raise ZeroDivisionError("a bug of ours")
    except ZeroDivisionError as e:
        assert internal_error(e, "chamfer", "runs/x.events.jsonl") == EXIT_INTERNAL
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("chamfer: internal error (a bug, not your input): ZeroDivisionError: a bug of ours")
    assert line.endswith("; event log runs/x.events.jsonl")
    (saved,) = tmp_path.glob("chamfer-error-*.txt")
    assert f"traceback in {saved}" in line
    assert "Traceback" in saved.read_text() and 'raise ZeroDivisionError("a bug of ours")' in saved.read_text()


def test_a_reader_that_leaves_ends_the_command_quietly(tmp_path):
    """`chamfer schema | head`: the pipe closed before the schema is written is the reader's
    choice, not a bug: no internal-error line, no traceback file, SIGPIPE's exit status."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "chamfer.cli", "schema"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env={**os.environ, "TMPDIR": str(tmp_path)})
    proc.stdout.close()           # the reader gone before the first write
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 141
    assert err == "" and list(tmp_path.iterdir()) == []


def test_a_run_that_cannot_be_built_says_why_in_its_event_log_too(tmp_path, monkeypatch, capsys):
    """The scene passed the feasibility check but the run's own build refused it (here a
    calibration file that cannot be read): one located line, exit 2, and the event log
    already opened holds one complete record saying why no run followed."""
    from chamfer import cli, run

    def refuse(self, *a, **k):
        raise OSError("calibration file unreadable")

    monkeypatch.setattr(run.Run, "__init__", refuse)
    log = tmp_path / "e.jsonl"
    assert cli.main(["run", str(TASK), "--log", str(log), "--max-time", "0.1"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "cannot build the run: calibration file unreadable" in line
    (record,) = [json.loads(x) for x in log.read_text().splitlines()]
    assert record["kind"] == "end" and record["outcome"] == "error" and record["reason"] == line
