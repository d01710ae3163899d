"""A sweep survives its workers: a dead worker is its trial's failure, Ctrl-C keeps the
finished trials, --out is checked before any trial runs and its JSON is strict."""

import json
import math
import multiprocessing as mp
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from chamfer import cli, sweep
from chamfer.pool import Failed, Processes, Serial
from sweep_helpers import csv_rows, wait_for

TASK = Path(__file__).parent.parent / "tasks" / "peg_in_hole.yaml"
SWEEP = [sys.executable, "-m", "chamfer.cli", "sweep", str(TASK), "--seed", "1", "--max-time", "3"]
# what the pool does with its workers is checked, not the compiled kernels (tests/test_jit.py):
# CHAMFER_JIT=0, the same numbers without numba's import and cache load in each process
PLAIN = dict(os.environ, CHAMFER_JIT="0")


def _die_on_two(n: int) -> int:
    """A work item whose worker is killed (as by the OOM killer or `kill -9`)."""
    if n == 2:
        os.kill(os.getpid(), signal.SIGKILL)
    if n == 3:
        raise ValueError("bad item")
    return n * 10


def test_a_killed_worker_fails_only_its_item_and_is_replaced():
    with Processes(2) as pool:
        got = dict(pool.map(_die_on_two, [0, 1, 2, 3, 4, 5]))
        assert got[2] == Failed("worker process killed by SIGKILL")
        assert got[3] == Failed("ValueError: bad item")
        assert {i: got[i] for i in (0, 1, 4, 5)} == {0: 0, 1: 10, 4: 40, 5: 50}
        assert dict(pool.map(_die_on_two, [7])) == {0: 70}   # the pool is still whole
    assert dict(Serial().map(_die_on_two, [3, 1])) == {0: Failed("ValueError: bad item"), 1: 10}


def _environment(name: str) -> str | None:
    return os.environ.get(name)


def test_a_worker_sees_this_processs_environment_as_its_pool_starts(monkeypatch):
    # a fork server's forks inherit the environment of its start, not of now
    name = "CHAMFER_TEST_WORKER_SEES"
    monkeypatch.delenv(name, raising=False)
    with Processes(1) as pool:
        assert dict(pool.map(_environment, [name])) == {0: None}
    monkeypatch.setenv(name, "changed")
    with Processes(1) as pool:
        assert dict(pool.map(_environment, [name])) == {0: "changed"}


def _processes() -> dict[int, tuple[int, bytes, str]]:
    """Every live process: its parent, command line and state."""
    out = {}
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            state, ppid = (d / "stat").read_text().rsplit(")", 1)[1].split()[:2]
            out[int(d.name)] = (int(ppid), (d / "cmdline").read_bytes(), state)
        except (OSError, IndexError, ValueError):
            continue
    return out


def _workers(pid: int) -> list[int]:
    """The worker processes of ``pid``: spawned by it, or forked by its fork server
    (neither the server itself nor its resource tracker)."""
    procs = _processes()
    servers = {p for p, (ppid, cmd, _) in procs.items() if ppid == pid and b"forkserver" in cmd}
    return [p for p, (ppid, cmd, _) in procs.items()
            if (ppid == pid and b"spawn_main" in cmd) or ppid in servers]


def _alive(pids: list[int]) -> list[int]:
    """Those of ``pids`` still running (an exited one not yet reaped is not)."""
    procs = _processes()
    return [p for p in pids if p in procs and procs[p][2] != "Z"]


def test_kill_9_of_a_worker_is_that_trials_failure_and_the_sweep_finishes(tmp_path):
    out = tmp_path / "r.csv"
    proc = subprocess.Popen([*SWEEP, "--trials", "4", "--jobs", "2", "--out", str(out)],
                            env=PLAIN, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: len(csv_rows(out)) >= 1)   # both workers are now inside a trial
        workers = _workers(proc.pid)
        if "forkserver" in mp.get_all_start_methods():   # forks: no interpreter's start each
            assert all(b"forkserver" in _processes()[w][1] for w in workers), workers
        os.kill(workers[0], signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        proc.kill()
    assert proc.returncode == 0, stderr
    rows = csv_rows(out)
    assert sorted(int(r["trial"]) for r in rows) == [0, 1, 2, 3]
    dead = [r for r in rows if r["outcome"] == "error"]
    assert len(dead) == 1 and dead[0]["fault"] == "worker process killed by SIGKILL"
    assert " 0/4 " in stdout   # one row: the dead trial counts under the law the others ran


def _strict_json(text: str):
    def refuse(name):
        raise ValueError(f"not JSON: {name}")
    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize("jobs, sig", [("1", signal.SIGINT), ("2", signal.SIGINT), ("2", signal.SIGTERM)])
def test_ctrl_c_stops_cleanly_and_keeps_the_finished_trials(tmp_path, jobs, sig):
    out = tmp_path / "r.json"
    # its own process group, signalled as a terminal does on Ctrl-C
    proc = subprocess.Popen([*SWEEP, "--trials", "8", "--jobs", jobs, "--out", str(out)],
                            env=PLAIN, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        wait_for(lambda: out.exists() and _strict_json(out.read_text())["trials"])
        workers = _workers(proc.pid)
        assert len(workers) == (0 if jobs == "1" else int(jobs))
        if sig == signal.SIGINT:   # the terminal signals the whole group
            os.killpg(proc.pid, sig)
        else:                      # `kill PID`: the parent alone
            os.kill(proc.pid, sig)
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        proc.kill()
    assert proc.returncode == 130
    assert "Traceback" not in stderr, stderr
    data = _strict_json(out.read_text())
    done = len(data["trials"])
    assert 1 <= done < 8 and data["summary"][0]["trials"] == done
    assert f"interrupted: {done} of 8 finished" in stdout
    assert not _alive(workers)   # stopped with it, not orphaned


def test_an_unwritable_out_fails_before_any_trial(tmp_path, capsys):
    for bad in (tmp_path / "no" / "dir" / "r.json", tmp_path, tmp_path / "r.txt"):
        assert cli.main(["sweep", str(TASK), "--trials", "50", "--out", str(bad)]) == 2
        captured = capsys.readouterr()
        assert captured.out == "" and len(captured.err.strip().splitlines()) == 1, captured.err


def test_out_json_is_strict_and_csv_has_no_nan(tmp_path):
    trial = sweep.plan(TASK, ["nac"], 1, 3)[0]
    results = [sweep.failed(trial, "worker process killed by SIGKILL")]
    rows = sweep.summarise(results)
    assert math.isnan(rows[0]["time_mean"])
    sweep.write(results, rows, tmp_path / "r.json")
    data = _strict_json((tmp_path / "r.json").read_text())
    assert data["summary"][0]["time_mean"] is None and data["trials"][0]["sim_time"] is None
    assert data["summary"][0]["common_failure"] == "error: worker process killed by SIGKILL (1)"
    sweep.write(results, rows, tmp_path / "r.csv")
    (row,) = csv_rows(tmp_path / "r.csv")
    assert row["sim_time"] == "" and row["outcome"] == "error"


@pytest.mark.skipif("forkserver" not in mp.get_all_start_methods(), reason="no fork server here")
def test_the_fork_server_preloads_numba_without_scipy_linalg(tmp_path):
    """The server imports numba's array registries as chamfer/jit.py does (SciPy's BLAS
    probe answered "none"): its workers inherit numba without ``scipy.linalg``."""
    env = {k: v for k, v in os.environ.items() if k != "CHAMFER_JIT"}   # kernels compiled
    out = tmp_path / "r.csv"
    proc = subprocess.Popen([*SWEEP, "--trials", "2", "--jobs", "2", "--out", str(out)],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: _workers(proc.pid))   # a worker forked: the preload is done
        procs = _processes()
        (server,) = [p for p, (ppid, cmd, _) in procs.items() if ppid == proc.pid and b"forkserver" in cmd]
        maps = Path(f"/proc/{server}/maps").read_text()
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=300)
    finally:
        proc.kill()
    assert "numba" in maps and "scipy/linalg" not in maps
