"""`chamfer sweep --ray`: the same trials as worker processes, on a local Ray cluster
(`ray start --head` on 127.0.0.1, started once for the module and stopped by it)."""

import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from chamfer import cli, sweep
from sweep_helpers import csv_rows, wait_for

ray = pytest.importorskip("ray")

TASK = Path(__file__).parent.parent / "tasks" / "peg_in_hole.yaml"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A 2-CPU head on 127.0.0.1 with its own token; yields (address, env, session id)."""
    port = _free_port()
    temp = Path(f"/tmp/chamfer-ray-{os.getpid()}")   # short: Ray's socket paths have a limit
    env = dict(os.environ, RAY_AUTH_TOKEN=secrets.token_hex(32))
    start = subprocess.Popen(
        [sys.executable, "-m", "ray.scripts.scripts", "start", "--head", f"--port={port}",
         "--node-ip-address=127.0.0.1", "--num-cpus=2", "--include-dashboard=false",
         # ports Ray would otherwise fix: another cluster (another test worker) may hold them
         f"--ray-client-server-port={_free_port()}", f"--dashboard-agent-listen-port={_free_port()}",
         f"--temp-dir={temp}", "--disable-usage-stats"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        start_new_session=True)   # every process of the cluster is in this session
    session = start.pid
    try:
        out, _ = start.communicate(timeout=600)
        assert start.returncode == 0, out
        yield f"127.0.0.1:{port}", env, session
    finally:
        for sig in (signal.SIGTERM, signal.SIGKILL):
            for pid in _session(session):
                try:
                    os.kill(pid, sig)
                except ProcessLookupError:
                    pass
            time.sleep(2)
        subprocess.run(["rm", "-rf", str(temp)], check=False)


def _session(sid: int, title: bytes = b"") -> list[int]:
    """The processes of session ``sid`` (the cluster's: Ray gives its workers their own
    process groups, not sessions), those whose title starts with ``title``."""
    out = []
    for d in Path("/proc").iterdir():
        try:
            if d.name.isdigit() and os.getsid(int(d.name)) == sid and \
                    (d / "cmdline").read_bytes().startswith(title):
                out.append(int(d.name))
        except (OSError, ProcessLookupError):
            continue
    return out


def _sweep(cluster, *args, **popen):
    address, env, _ = cluster
    return subprocess.Popen(
        [sys.executable, "-m", "chamfer.cli", "sweep", str(TASK), "--ray", address, *args],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)


def _tasks(session: int) -> list[int]:
    """Ray workers of the cluster that are running a trial (Ray titles them by task)."""
    return _session(session, b"ray::_call")


def test_ray_trials_equal_worker_process_trials(cluster, tmp_path):
    out = tmp_path / "a.json"
    proc = _sweep(cluster, "--trials", "4", "--seed", "7", "--out", str(out))
    _, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr
    theirs = json.loads(out.read_text())["trials"]
    ours = sweep.execute(sweep.plan(TASK, [None], 4, 7), jobs=2, progress=None)
    strip = lambda rs: [{k: v for k, v in r.items() if k != "wall_time"} for r in rs]
    assert strip(theirs) == strip(json.loads(json.dumps(ours)))
    assert {r["outcome"] for r in ours} == {"accept"}


def test_a_killed_ray_worker_is_that_trials_failure(cluster, tmp_path):
    out = tmp_path / "r.csv"
    proc = _sweep(cluster, "--trials", "4", "--seed", "1", "--max-time", "3", "--out", str(out))
    try:
        wait_for(lambda: len(csv_rows(out)) >= 1 and _tasks(cluster[2]))
        os.kill(_tasks(cluster[2])[0], signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        proc.kill()
    assert proc.returncode == 0, stderr
    rows = csv_rows(out)
    assert sorted(int(r["trial"]) for r in rows) == [0, 1, 2, 3]
    (dead,) = [r for r in rows if r["outcome"] == "error"]
    assert dead["fault"].startswith("Ray worker died")


def test_ctrl_c_cancels_the_outstanding_ray_tasks(cluster, tmp_path):
    out = tmp_path / "r.csv"
    proc = _sweep(cluster, "--trials", "12", "--seed", "1", "--max-time", "3", "--out", str(out),
                  start_new_session=True)
    try:
        wait_for(lambda: len(csv_rows(out)) >= 1)
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        proc.kill()
    assert proc.returncode == 130 and "Traceback" not in stderr, stderr
    assert 1 <= len(csv_rows(out)) < 12
    wait_for(lambda: not _tasks(cluster[2]), timeout=120)   # nothing left running on the cluster


def test_an_unreachable_ray_address_is_one_line(capsys):
    for bad in (f"127.0.0.1:{_free_port()}", "nowhere", "host:port"):
        assert cli.main(["sweep", str(TASK), "--trials", "2", "--ray", bad]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "chamfer sweep:" in err, err
