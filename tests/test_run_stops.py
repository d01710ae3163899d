"""A signal at every phase of `chamfer run` (chamfer/stopping.py): it either stops the run
cleanly (the robot safe, the event log ending with its end record, the documented code) or,
before anything was opened, ends the command with one line and the shell's code; never a
traceback, never a log without its end.

Each case sends the signal to this process from a hook at a phase boundary: the command in
process through ``cli.main``, and the SIGTERM cases again as the command's own process."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from chamfer import cli

ROOT = Path(__file__).parent.parent
TASK = ROOT / "tasks" / "peg_in_hole.yaml"
NAMED = {signal.SIGTERM: "terminated (SIGTERM)", signal.SIGINT: "interrupted (SIGINT, Ctrl-C)"}
CODE = {signal.SIGTERM: 143, signal.SIGINT: 130}

# phase -> (module, attribute) whose first call sends the signal (the same names in the
# code before these stops were designed, so each case ran there too)
HOOKS = {
    "before the log opens": ("chamfer.cli", "_refuse_infeasible"),
    "while the run is built": ("chamfer.run", "compile_task"),
    "as the run starts": ("chamfer.run", "Run.execute"),
    "as the loop begins": ("chamfer.run", "Run._begin"),
    "right after the loop's last tick": ("chamfer.run", "finishing"),
    "while the files close": ("chamfer.telemetry", "EventLogSink.end"),
    "after the files are closed": ("chamfer.summary", "format_summary"),
}

# the hook as the child process installs it (the in-process cases use the same function)
HOOK_SOURCE = '''
import importlib, os, signal

def install(module, attr, signum, times=1):
    owner = importlib.import_module(module)
    path = attr.split(".")
    for name in path[:-1]:
        owner = getattr(owner, name)
    real, sent = getattr(owner, path[-1]), []

    def hooked(*args, **kwargs):
        if len(sent) < times:
            sent.append(signum)
            for _ in range(times):
                os.kill(os.getpid(), signum)
        return real(*args, **kwargs)

    setattr(owner, path[-1], hooked)
    return owner, path[-1], real
'''
_space: dict = {}
exec(HOOK_SOURCE, _space)
install = _space["install"]


@pytest.fixture
def hook():
    """``hook(phase, signum, times=1)``: the phase's first call sends ``signum`` (``times``
    over); undone after the test, and the signal handlers checked given back."""
    undo, before = [], {s: signal.getsignal(s) for s in NAMED}

    def put(phase, signum, times=1):
        undo.append(install(*HOOKS[phase], signum, times))

    yield put
    for owner, name, real in reversed(undo):
        setattr(owner, name, real)
    assert {s: signal.getsignal(s) for s in NAMED} == before, "a signal handler left installed"


def records(log: Path) -> list[dict]:
    return [json.loads(line) for line in log.read_text().splitlines()]


def run_args(log: Path) -> list[str]:
    return ["run", str(TASK), "--log", str(log), "--seed", "1", "--max-time", "0.05"]


def check(phase, signum, code, out, err, log: Path) -> None:
    """What each phase must leave, whichever way the command ran."""
    assert "Traceback" not in err and "internal error" not in err, err
    if phase == "before the log opens":
        assert code == CODE[signum] and err.splitlines() == [f"chamfer: {NAMED[signum]}"], (code, err)
        assert not log.exists() and out == ""
        return
    lines = records(log)
    assert lines[0]["kind"] == "run" and lines[-1]["kind"] == "end", lines
    if phase in ("while the run is built", "as the run starts", "as the loop begins"):
        # stopped as the loop began: the robot never moved, the summary says so
        assert code == 1 and "INTERRUPTED" in out, (code, out, err)
        assert lines[-1]["outcome"] == "interrupted" and lines[-1]["reason"] == NAMED[signum]
        assert lines[-1]["t"] == 0.0
    elif phase == "after the files are closed":   # complete files; the command stops there
        assert code == CODE[signum] and err.splitlines()[-1] == f"chamfer: {NAMED[signum]}", err
        assert lines[-1]["outcome"] == "timeout"
    else:   # the run had ended: it keeps its outcome, its files complete, its summary
        assert code == 1 and "TIMEOUT" in out and lines[-1]["outcome"] == "timeout", (code, out, err)
        if signum == signal.SIGINT:
            assert "Ctrl-C again" in err


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
@pytest.mark.parametrize("phase", list(HOOKS))
def test_a_signal_at_each_phase_stops_run_cleanly(phase, signum, hook, tmp_path, capsys, monkeypatch):
    from chamfer.hardware.adeptone import AdeptOne

    written, write = [], AdeptOne.write

    def counted(self, tau):   # each command to the motors (the simulation steps in it)
        written.append(tau)
        write(self, tau)

    monkeypatch.setattr(AdeptOne, "write", counted)
    hook(phase, signum)
    log = tmp_path / "ev.jsonl"
    code = cli.main(run_args(log))
    out, err = capsys.readouterr()
    check(phase, signum, code, out, err, log)
    if phase in ("before the log opens", "while the run is built", "as the run starts", "as the loop begins"):
        assert written == []   # nothing was commanded to the motors


# where the process and the in-process command could differ: no handler of the command's
# yet (its default ends a process at once), or none any more
@pytest.mark.parametrize("phase", ["before the log opens", "while the run is built",
                                   "right after the loop's last tick", "after the files are closed"])
def test_sigterm_at_each_phase_of_the_command_as_its_own_process(phase, tmp_path):
    """SIGTERM's default ends a process at once: the command as a process, hooked the same."""
    log = tmp_path / "ev.jsonl"
    module, attr = HOOKS[phase]
    code = (HOOK_SOURCE + f"install({module!r}, {attr!r}, {int(signal.SIGTERM)})\n"
            "import sys\nfrom chamfer import cli\nsys.exit(cli.main(sys.argv[1:]))\n")
    # CHAMFER_JIT=0: the stops are checked, not the kernels (no numba import and cache load)
    env = dict(os.environ, CHAMFER_JIT="0", PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-c", code, *run_args(log)], capture_output=True, text=True,
                       env=env, cwd=tmp_path, timeout=300)
    check(phase, signal.SIGTERM, p.returncode, p.stdout, p.stderr, log)


def test_ctrl_c_twice_while_the_run_is_built_stops_at_once_with_the_logs_ended(hook, tmp_path, capsys):
    """A person who will not wait for the set-up: the second Ctrl-C stops it where it is;
    no run began (the log holds only its end record), nothing moved, exit 1."""
    hook("while the run is built", signal.SIGINT, times=2)
    log = tmp_path / "ev.jsonl"
    assert cli.main(run_args(log)) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and "while setting up the run (nothing moved)" in err, err
    assert records(log) == [{"kind": "end", "outcome": "interrupted", "t": 0.0,
                             "reason": NAMED[signal.SIGINT]}]


def test_a_signal_between_the_loops_break_and_its_clean_up_is_a_clean_stop(tmp_path, capsys, monkeypatch):
    """The loop turns to the clean-up's mode before it leaves its ``try``: a signal just
    before that (here: as the turn is called) is still the loop's, caught and ended."""
    from chamfer.stopping import Stop

    finish, sent = Stop.finish, []

    def late(self):
        if not sent and self.mode == "raise":   # the loop's own turn, after its break
            sent.append(True)
            os.kill(os.getpid(), signal.SIGTERM)
        finish(self)

    monkeypatch.setattr(Stop, "finish", late)
    log = tmp_path / "ev.jsonl"
    assert cli.main(run_args(log)) == 1 and sent
    assert "INTERRUPTED" in capsys.readouterr().out
    end = records(log)[-1]
    assert end["kind"] == "end" and end["outcome"] == "interrupted" and end["reason"] == NAMED[signal.SIGTERM]


@pytest.mark.parametrize("signum, phase", [(signal.SIGINT, "right after the loop's last tick"),
                                           (signal.SIGTERM, "while the files close")], ids=["SIGINT", "SIGTERM"])
def test_a_library_run_ends_its_logs_and_hands_sigterm_on(signum, phase, tmp_path):
    """``Run.execute`` without the command: a Ctrl-C right after the loop's last tick does
    not cut the log; a SIGTERM while the files close does not cut them either, and is not
    swallowed: once they are closed it reaches the handler that was there before (here
    one that records it; by default it would end the process)."""
    from chamfer.automata import load_task
    from chamfer.run import Run
    from chamfer.telemetry import EventLogSink

    log, seen = tmp_path / "ev.jsonl", []

    def recorder(signum, frame):
        seen.append(signum)

    old = signal.signal(signal.SIGTERM, recorder)
    try:
        run = Run(load_task(TASK), seed=1, max_time=0.05, telemetry=EventLogSink(log))
        undo = install(*HOOKS[phase], signum)
        try:
            r = run.execute()
        except KeyboardInterrupt:
            pytest.fail("the Ctrl-C escaped the run's clean-up")
        finally:
            setattr(*undo)
        assert signal.getsignal(signal.SIGTERM) is recorder   # given back
    finally:
        signal.signal(signal.SIGTERM, old)
    assert r.outcome == "timeout" and records(log)[-1] == {"kind": "end", "outcome": "timeout",
                                                           "t": pytest.approx(r.sim_time), "reason": None}
    assert seen == ([signal.SIGTERM] if signum == signal.SIGTERM else [])
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


SWEEP_HOOK = '''
import os, signal, sys
import chamfer.sweep as sweep
from chamfer import cli

finish, row, state = sweep.Writer.finish, sweep._csv_row, []

def finishing(self, *args):
    state.append("finish")
    return finish(self, *args)

def row_once_finishing(result):   # the first row of the rewrite: the file already truncated
    if state == ["finish"]:
        state.append("sent")
        os.kill(os.getpid(), int(sys.argv[1]))
    return row(result)

sweep.Writer.finish, sweep._csv_row = finishing, row_once_finishing
code = cli.main(sys.argv[2:])
assert state == ["finish", "sent"], state
sys.exit(code)
'''


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_a_signal_while_the_sweep_rewrites_its_out_file_does_not_cut_it(signum, tmp_path):
    """`chamfer sweep --out r.csv` rewrites the file whole in plan order at its end (the
    CSV truncated first): a signal then lets it finish (a second Ctrl-C would abandon it)."""
    import csv

    out = tmp_path / "r.csv"
    env = dict(os.environ, CHAMFER_JIT="0", PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-c", SWEEP_HOOK, str(int(signum)), "sweep", str(TASK), "--trials", "3",
                        "--jobs", "1", "--seed", "1", "--max-time", "0.05", "--out", str(out)],
                       capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert "Traceback" not in p.stderr, p.stderr
    assert p.returncode == 0, (p.returncode, p.stderr)
    with out.open() as f:
        rows = list(csv.DictReader(f))
    assert [int(r["trial"]) for r in rows] == [0, 1, 2] and all(r["outcome"] == "timeout" for r in rows)
