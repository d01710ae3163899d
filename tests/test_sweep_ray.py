"""`chamfer sweep --ray`: the same trials as worker processes, on a local Ray cluster
(`ray start --head` on 127.0.0.1, started once for the module and stopped by it)."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from chamfer import cli, sweep
from chamfer.pool import Processes, free_port, ray_head, session_processes
from sweep_helpers import csv_rows, wait_for

ray = pytest.importorskip("ray")

TASK = Path(__file__).parent.parent / "tasks" / "peg_in_hole.yaml"


# The pools are checked here, not the compiled kernels (tests/test_jit.py): CHAMFER_JIT=0
# gives the same numbers without numba's import and its cache's loading in each driver
# and worker (about 0.5 s of CPU a process, more than two short trials gain from them).
PLAIN = {"CHAMFER_JIT": "0"}


@pytest.fixture(scope="module")
def cluster():
    """A 2-CPU head on 127.0.0.1 with its own token; yields (address, env, session id)."""
    with ray_head(2, env=PLAIN) as head:
        yield head.address, head.env, head.session


def _sweep(cluster, *args, task=TASK, **popen):
    address, env, _ = cluster
    return subprocess.Popen(
        [sys.executable, "-m", "chamfer.cli", "sweep", str(task), "--ray", address, *args],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)


def _tasks(session: int) -> list[int]:
    """Ray workers of the cluster that are running a trial (Ray titles them by task)."""
    return session_processes(session, b"ray::_call")


def test_ray_trials_equal_worker_process_trials_and_a_killed_worker_is_its_trials_failure(
        cluster, tmp_path, monkeypatch):
    # Four trials on two CPUs (more trials than workers); one Ray worker is killed inside
    # its trial. That trial is an error and the sweep finishes; every other trial, the
    # one run on the worker started in the dead one's place included, equals the local
    # pool's (worker processes) in every field but wall time.
    out = tmp_path / "r.json"
    proc = _sweep(cluster, "--trials", "4", "--seed", "1", "--max-time", "3", "--out", str(out))
    try:
        # killed at the first sight of a running trial, with three more to come: waiting for
        # one to finish first raced the last ones' ends (the worker killed had just finished)
        running = []
        wait_for(lambda: running.extend(_tasks(cluster[2])) or running)
        os.kill(running[0], signal.SIGKILL)
        # the local pool's trials meanwhile, on one worker process (it takes the environment
        # at spawn): the trials' numbers do not depend on how many workers share them, and a
        # second one would cost its imports again
        monkeypatch.setenv("CHAMFER_JIT", "0")
        with Processes(1) as pool:
            ours = sweep.execute(sweep.plan(TASK, [None], 4, 1, max_time=3.0), pool=pool, progress=None)
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        proc.kill()
    assert proc.returncode == 0, stderr
    theirs = json.loads(out.read_text())["trials"]
    assert sorted(r["trial"] for r in theirs) == [0, 1, 2, 3]
    (dead,) = [r for r in theirs if r["outcome"] == "error"]
    assert dead["fault"].startswith("Ray worker died")
    strip = lambda rs: [{k: v for k, v in r.items() if k != "wall_time"} for r in rs if r["trial"] != dead["trial"]]
    assert strip(theirs) == strip(json.loads(json.dumps(ours)))
    assert len({r["peak_force"] for r in ours}) == 4 and "error" not in {r["outcome"] for r in ours}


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


def test_the_head_starts_no_client_server(cluster):
    # the drivers join by address, never by ray://: ray_head leaves Ray's client server out
    # (a Python process of its own), and the cluster ran the sweeps above without it
    def cmdline(pid):
        try:
            return Path(f"/proc/{pid}/cmdline").read_bytes()
        except OSError:
            return b""

    cluster_processes = [cmdline(pid) for pid in session_processes(cluster[2])]
    assert any(b"raylet" in c for c in cluster_processes)
    assert not [c for c in cluster_processes if b"ray.util.client.server" in c]


def test_an_unreachable_ray_address_is_one_line(capsys):
    for bad in (f"127.0.0.1:{free_port()}", "nowhere", "host:port"):
        assert cli.main(["sweep", str(TASK), "--trials", "2", "--ray", bad]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "chamfer sweep:" in err, err


def test_the_pool_bench_compares_every_field_but_wall_time():
    import importlib.util

    spec = importlib.util.spec_from_file_location("bench_pool", TASK.parent.parent / "bench" / "pool.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    a = [{"trial": 0, "seed": 1, "outcome": "accept", "sim_time": 8.3, "wall_time": 2.0}]
    assert bench.difference(a, [dict(a[0], wall_time=9.0)]) == ""
    assert "sim_time 8.3 / 8.4" in bench.difference(a, [dict(a[0], sim_time=8.4)])
    assert bench.difference(a, a + a) == "1 trials against 2"
    busy = bench.figures("p", {"wall": 10.0, "load": 0.0, "trials": [dict(a[0], wall_time=15.0)]}, 2)
    assert (busy["busy"], busy["trials_per_s"], busy["successes"]) == (0.75, 0.1, 1)


def test_a_local_cluster_stops_its_monitor_first_and_a_joined_one_only_disconnects():
    # --ray local: the autoscaler's monitor is killed before ray.shutdown(), which would
    # give it a 1 s SIGTERM grace it always waits out; a joined cluster is not ours to stop
    from types import SimpleNamespace

    from chamfer.pool import Ray

    calls = []
    node = SimpleNamespace(kill_monitor=lambda check_alive: calls.append(("kill_monitor", check_alive)))
    fake = SimpleNamespace(_private=SimpleNamespace(worker=SimpleNamespace(_global_node=node)),
                           shutdown=lambda: calls.append("shutdown"))
    for local, expected in ((True, [("kill_monitor", False), "shutdown"]), (False, ["shutdown"])):
        pool = object.__new__(Ray)
        pool._ray, pool._local = fake, local
        calls.clear()
        pool.close()
        assert calls == expected
    fake._private.worker._global_node = None    # no node object (Ray's private layout moved)
    pool._local = True
    calls.clear()
    pool.close()
    assert calls == ["shutdown"]
    # the names the stop relies on, in the Ray installed
    import ray._private.node
    import ray._private.worker

    assert hasattr(ray._private.worker, "_global_node") and callable(ray._private.node.Node.kill_monitor)


def test_a_local_cluster_starts_neither_monitor():
    # --ray local: ray.init's node of fixed size, its output not streamed to the driver,
    # starts no autoscaler's monitor and no log monitor; what a caller gives is kept, and
    # Ray's parameters are its own again after the start
    import ray._private.parameter as parameter

    from chamfer.pool import _one_fixed_node

    with _one_fixed_node(ray):
        inside = parameter.RayParams(num_cpus=1)
        given = parameter.RayParams(num_cpus=1, no_monitor=False, include_log_monitor=True)
    after = parameter.RayParams(num_cpus=1)
    assert (inside.no_monitor, inside.include_log_monitor) == (True, False)
    assert (given.no_monitor, given.include_log_monitor) == (False, True)
    assert (after.no_monitor, after.include_log_monitor) == (False, None)
