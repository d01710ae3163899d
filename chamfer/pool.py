"""Where trials run: in this process, in worker processes, or as tasks on a Ray cluster.

A pool maps a function over work items and yields ``(index, result)`` as each item
finishes, in any order. A worker that dies mid-item (killed, out of memory, a crash in
native code) or an item that raises does not end the batch: that item comes back as
``Failed`` with the reason and the others go on. ``KeyboardInterrupt`` in the caller
stops the workers and cancels what is outstanding; the results already yielded are the
caller's to keep.

The function must be importable by name (a module-level function): worker processes
do not inherit this one's memory (MuJoCo and pinocchio are not fork-safe once used) and
Ray ships it by name. Where the platform has it, a worker is forked from a fork server,
a process that imported the simulation and did nothing else; where not (Windows, macOS,
or this process changed what such a fork would inherit), a worker is spawned, a fresh
interpreter.
"""

from __future__ import annotations

import atexit
import gc
import inspect
import multiprocessing as mp
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
from collections import deque
from contextlib import contextmanager
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from multiprocessing.connection import wait


@dataclass(frozen=True)
class Failed:
    """An item that came back without a result: its worker died, or it raised."""

    reason: str


class PoolError(RuntimeError):
    """The pool cannot start (e.g. a Ray address that does not answer)."""


class Serial:
    """Items one after another in this process (``--jobs 1``)."""

    workers = 1

    def map(self, fn: Callable, items: Sequence) -> Iterator[tuple[int, object]]:
        for i, item in enumerate(items):
            yield i, _call(fn, item)

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _serve(conn) -> None:
    """A worker process: run items from the parent until it sends None. Ctrl-C is the
    parent's to handle (the terminal sends SIGINT to the whole process group)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        try:
            job = conn.recv()
        except EOFError:   # the parent has gone (killed, or stopped while starting this one)
            return
        if job is None:
            # Everything alive now is left to the exit, uncollected: the interpreter's
            # last collections over a trial's heap (MuJoCo, pinocchio, the kernels) cost
            # about 0.5 s of CPU, which close() would wait out. Results went by the pipe.
            gc.freeze()
            return
        fn, i, item = job
        conn.send((i, _call(fn, item)))


def _call(fn: Callable, item):
    try:
        from .extensions import load  # a worker knows the extensions its parent does

        load()
        return fn(item)
    except Exception as e:  # noqa: BLE001 - the item's failure, reported as its result
        return Failed(f"{type(e).__name__}: {e}")


def _death(code: int | None) -> str:
    if code is not None and code < 0:
        try:
            return f"worker process killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"worker process killed by signal {-code}"
    return f"worker process exited with code {code}"


# What every worker needs before its first item, imported once in the fork server
# instead of in each worker: numpy, MuJoCo, pinocchio and the robots, laws, skills and
# scenes a run builds (about 0.5 s of CPU a worker); with compiled kernels (chamfer/jit.py)
# numba and the modules numba imports on its first compile or cache load in a process
# (numba/core/cpu.py, load_additional_registries), about 0.5 s more; its array registries
# first, as chamfer/jit.py loads them (without scipy.linalg). A name a numba version lacks
# is skipped (the server ignores an ImportError).
# The kernels themselves still load in each worker: which ones is the item's robot's.
PRELOAD = ("chamfer.run", "chamfer.automata", "chamfer.scenarios", "chamfer.scenes.display",
           "chamfer.sweep")
PRELOAD_NUMBA = ("numba", "chamfer.jit_registries", "numba.np.arrayobj", "numba.np.npyimpl",
                 "numba.typed", "numba.experimental.jitclass", "numba.cpython.unicode",
                 "numba.np.random.generator_methods", "numba.np.polynomial.polynomial_functions")
_server: list = []   # what the fork server inherited from this process when it started


def _inherited() -> tuple:
    """What a fork of the fork server has from this process as it was when the server
    started, not as it is now: the environment (the preloaded imports read it: BLAS
    threads, MuJoCo's GL, numba's settings; and the worker's own reads), where those
    imports were found (``sys.path``, a relative entry by the working directory then) and
    the files behind stdout and stderr. The working directory, ``sys.path`` and
    ``__main__`` themselves are set in each worker as for a spawned one."""
    streams = []
    for fd in (1, 2):
        try:
            st = os.fstat(fd)
            streams.append((st.st_dev, st.st_ino))
        except OSError:
            streams.append(None)
    return dict(os.environ), [os.path.abspath(p) for p in sys.path], streams


def _context():
    """The start method of a pool's workers: forks of the fork server while this process
    is as the server inherited it, else spawned interpreters, as before the server."""
    spawn = mp.get_context("spawn")
    if sys.platform == "darwin" or "forkserver" not in mp.get_all_start_methods():
        return spawn   # macOS: a fork of a process holding its system frameworks may crash
    from multiprocessing import forkserver

    if not _server:
        if getattr(forkserver._forkserver, "_forkserver_pid", None) is not None:
            return spawn   # started by other code here: what it inherited is unknown
        from . import jit

        forkserver.set_forkserver_preload(list(PRELOAD + (PRELOAD_NUMBA if jit.requested() else ())))
        state = _inherited()
        # Started with Ctrl-C ignored, which it keeps from birth: a Ctrl-C during its
        # imports would print their traceback (the server ignores SIGINT only after
        # them). Its workers ignore it too (_serve). A Ctrl-C in the milliseconds of
        # the server's fork and exec is lost.
        try:
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
        except ValueError:   # not the main thread: no handler to swap
            previous = None
        try:
            forkserver.ensure_running()
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        _server.append(state)
        atexit.register(_stop_server)
    return mp.get_context("forkserver") if _inherited() == _server[0] else spawn


def _stop_server() -> None:
    """At this process's exit: the fork server killed, not left to end as an interpreter
    does, collecting the heap of its imports (about 0.3 s of CPU, which a caller reading
    a command's output until its end would wait out too). It holds no work: the pools'
    workers were stopped by close(), or are by multiprocessing's own exit handler, which
    runs after this one and reads a dead server's worker as exited. The server running
    now: one that died is started again by a pool's next worker, in the state the first
    was started in (``_context``)."""
    from multiprocessing import forkserver

    pid = getattr(forkserver._forkserver, "_forkserver_pid", None)
    if pid is not None:
        try:
            os.kill(pid, signal.SIGTERM)
        except OSError:
            pass


class Processes:
    """``jobs`` worker processes, kept for the pool's life (a fresh one replaces a worker
    that died), each fed one item at a time so a death costs only that item."""

    def __init__(self, jobs: int):
        self.workers = jobs
        self._procs: list = []   # [process, connection, (index) or None]

    def _start(self):
        ctx = _context()   # at each start: this process may have changed since the last
        parent, child = ctx.Pipe()
        p = ctx.Process(target=_serve, args=(child,), daemon=True)
        p.start()
        child.close()
        entry = [p, parent, None]
        self._procs.append(entry)
        return entry

    def map(self, fn: Callable, items: Sequence) -> Iterator[tuple[int, object]]:
        todo = deque(range(len(items)))
        while len(self._procs) < min(self.workers, len(items)):
            self._start()
        for entry in self._procs:
            entry[2] = None

        def feed(entry) -> None:
            if todo and entry[2] is None:
                i = todo.popleft()
                entry[2] = i
                entry[1].send((fn, i, items[i]))

        for entry in list(self._procs):
            feed(entry)
        while any(e[2] is not None for e in self._procs):
            busy = [e for e in self._procs if e[2] is not None]
            ready = set(wait([e[1] for e in busy] + [e[0].sentinel for e in busy]))
            for entry in busy:
                proc, conn, i = entry
                if conn in ready:
                    try:
                        j, result = conn.recv()
                    except (EOFError, OSError):   # died while sending: handled below
                        pass
                    else:
                        entry[2] = None
                        yield j, result
                        feed(entry)
                        continue
                if proc.sentinel in ready or not proc.is_alive():
                    proc.join()
                    conn.close()
                    self._procs.remove(entry)
                    yield i, Failed(_death(proc.exitcode))
                    if todo:
                        feed(self._start())

    def close(self) -> None:
        for proc, conn, i in self._procs:
            try:
                if i is None:
                    conn.send(None)   # idle: a clean exit
                else:
                    proc.terminate()  # interrupted mid-item
            except OSError:
                pass
        for proc, conn, _ in self._procs:
            proc.join(timeout=5)
            if proc.is_alive():
                proc.kill()
                proc.join()
            conn.close()
        self._procs = []

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


WAIT_SLICE = 0.1   # s: the longest Ray.map waits in Ray before Ctrl-C can stop it


class Ray:
    """Items as Ray tasks, one CPU each, no retries (a retried trial would hide a crash).

    ``address``: ``local`` starts Ray in this process with ``cpus`` CPUs, ``auto`` joins
    the cluster this machine belongs to, ``HOST:PORT`` that cluster's head. The cluster's
    workers need chamfer installed and the task files at the same paths."""

    def __init__(self, address: str, cpus: int | None = None):
        host, sep, port = address.rpartition(":")
        if address not in ("local", "auto"):
            if not sep or not port.isdigit():
                raise PoolError(f"--ray expects local, auto or HOST:PORT, got {address!r}")
            # ray.init retries an unreachable head for a minute: ask the port first
            try:
                socket.create_connection((host or "127.0.0.1", int(port)), timeout=3).close()
            except OSError as e:
                raise PoolError(f"no Ray cluster at {address}: {e.strerror or e}") from None
        try:
            import ray
        except ImportError:
            raise PoolError("Ray is not installed (pip install 'chamfer[ray]')") from None
        self._ray = ray
        import logging

        kwargs = dict(logging_level=logging.ERROR, log_to_driver=False, configure_logging=True)
        try:
            if address == "local":
                with _one_fixed_node(ray):
                    ray.init(num_cpus=cpus, include_dashboard=False, **kwargs)
            else:
                ray.init(address=address, **kwargs)
        except Exception as e:  # noqa: BLE001 - Ray raises bare Exception on a start-up timeout
            what = "start Ray here" if address == "local" else f"join the Ray cluster at {address}"
            first = next((line for line in str(e).splitlines() if line.strip()), type(e).__name__)
            raise PoolError(f"cannot {what}: {first}") from None
        self.workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._remote = None
        self._local = address == "local"

    def map(self, fn: Callable, items: Sequence) -> Iterator[tuple[int, object]]:
        ray = self._ray
        if self._remote is None:
            self._remote = ray.remote(num_cpus=1, max_retries=0)(_call)
        refs = {self._remote.remote(fn, item): i for i, item in enumerate(items)}
        try:
            while refs:
                # in slices: within ray.wait, Ctrl-C is seen only about once a second
                done, _ = ray.wait(list(refs), num_returns=1, timeout=WAIT_SLICE)
                for ref in done:
                    i = refs.pop(ref)
                    try:
                        result = ray.get(ref)
                    except ray.exceptions.RayError as e:   # the worker or its node died
                        result = Failed(_ray_reason(e))
                    yield i, result
        finally:
            # Ctrl-C or the caller stopped early: the outstanding trials are not cancelled
            # one by one. ray.cancel(force=True) races a trial finishing at that moment and
            # Ray aborts the driver (RAY_CHECK "Tried to complete task that was not
            # pending", still in 2.61); close() disconnects the driver instead, and the
            # cluster kills the workers of a job whose driver has gone.
            refs.clear()

    def close(self) -> None:
        if self._local:
            # The cluster started here: ray.shutdown() stops its processes one by one,
            # SIGTERM and up to 1 s each. The autoscaler's monitor (started only where
            # _one_fixed_node could not leave it out), stopped after the GCS server,
            # spends that second on SIGTERM telling the stopped GCS that it died (Ray
            # 2.61); killed first, the stop takes the rest's time only. Ray's own node
            # object (private: if it is not there, the plain shutdown).
            node = getattr(getattr(getattr(self._ray, "_private", None), "worker", None), "_global_node", None)
            try:
                node.kill_monitor(check_alive=False)
            except Exception:  # noqa: BLE001 - best effort: shutdown() below stops it anyway
                pass
        self._ray.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


@contextmanager
def _one_fixed_node(ray):
    """``ray.init``'s own cluster inside started as ``ray_head``'s is: no autoscaler's
    monitor (one node of fixed size has nothing to scale) and no log monitor (the driver
    does not ask for its workers' output, ``log_to_driver`` off): two Python processes
    less, about 1.4 s of CPU at start. ``ray.init`` has no switch for either; its node's
    parameters (Ray's private ``RayParams``) take them as defaults here. If those names
    are not there (Ray's private layout moved), both start, as they did."""
    try:
        import ray._private.parameter as parameter

        init = parameter.RayParams.__init__
        names = inspect.signature(init).parameters
    except (ImportError, AttributeError, TypeError, ValueError):
        names = {}
    if not {"no_monitor", "include_log_monitor"} <= names.keys():
        yield
        return

    def fixed(self, *args, **kwargs):
        kwargs.setdefault("no_monitor", True)
        kwargs.setdefault("include_log_monitor", False)
        init(self, *args, **kwargs)

    parameter.RayParams.__init__ = fixed
    try:
        yield
    finally:
        parameter.RayParams.__init__ = init


@dataclass(frozen=True)
class RayHead:
    """A running ``ray_head``: its ``address`` (HOST:PORT), the ``env`` a driver needs
    (its auth token) and the ``session`` id its processes share."""

    address: str
    env: dict
    session: int


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def session_processes(sid: int, title: bytes = b"") -> list[int]:
    """The live processes of session ``sid`` whose command line starts with ``title``
    (Ray gives its workers their own process groups, not sessions; Linux /proc). A
    process that has exited but is not yet reaped (a zombie) is not counted."""
    out = []
    for d in Path("/proc").iterdir():
        try:
            if d.name.isdigit() and os.getsid(int(d.name)) == sid and \
                    (d / "cmdline").read_bytes().startswith(title) and \
                    (d / "stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
                out.append(int(d.name))
        except (OSError, ProcessLookupError, IndexError):
            continue
    return out


# `ray start` with Ray's client server left out: chamfer's drivers join by the cluster's
# address, never by ray://, and the server is a Python process of its own (about 1 s of
# CPU to start). `ray start` has no switch for it: it starts one whenever Ray's client
# dependencies import (and refuses a port of 0), so it is told here that they do not.
# Without that name (Ray's private layout moved) the server starts, on the free port
# given as the first argument.
_START_WITHOUT_CLIENT_SERVER = """
import sys
import ray.scripts.scripts as scripts
port = sys.argv.pop(1)
if hasattr(scripts, "get_ray_client_dependency_error"):
    scripts.get_ray_client_dependency_error = lambda: ImportError("no ray:// driver here")
else:
    sys.argv.append(f"--ray-client-server-port={port}")
sys.argv[0] = "ray"
scripts.main()
"""


@contextmanager
def ray_head(cpus: int = 2, timeout: float = 600.0, env: dict | None = None):
    """A local Ray cluster for trying and measuring: ``ray start --head`` on 127.0.0.1
    with ``cpus`` CPUs and a fresh auth token (Ray 2.61 starts none without one), free
    ports, no dashboard, no autoscaler, no client server. ``env``: variables for the
    cluster's processes beside this one's (its workers inherit the raylet's
    environment), also in the yielded ``env`` for drivers. Stopped on exit by killing the
    processes of its own session, not by ``ray stop``, which stops every Ray cluster this
    user runs on the machine."""
    port = free_port()
    temp = Path(f"/tmp/chamfer-ray-{os.getpid()}-{port}")  # short: Ray's socket paths have a limit
    env = dict(os.environ, **(env or {}), RAY_AUTH_TOKEN=secrets.token_hex(32))
    start = subprocess.Popen(
        [sys.executable, "-c", _START_WITHOUT_CLIENT_SERVER, str(free_port()),
         "start", "--head", f"--port={port}", "--node-ip-address=127.0.0.1", f"--num-cpus={cpus}",
         "--include-dashboard=false",
         # a port Ray would otherwise fix: another local cluster may hold it
         f"--dashboard-agent-listen-port={free_port()}", f"--temp-dir={temp}", "--disable-usage-stats",
         # no driver here asks for its workers' output (chamfer.pool.Ray: log_to_driver
         # off): the process that would stream it is not started; one node of fixed
         # size: no autoscaler's monitor either
         "--include-log-monitor=false", "--no-monitor"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        start_new_session=True)   # every process of the cluster is in this session
    try:
        out, _ = start.communicate(timeout=timeout)
        if start.returncode != 0:
            raise PoolError(f"ray start failed: {out.strip().splitlines()[-1] if out.strip() else start.returncode}")
        yield RayHead(f"127.0.0.1:{port}", env, start.pid)
    finally:
        start.kill()
        start.wait()
        # SIGKILL at once: the GCS server, the raylet and a worker do not end on SIGTERM
        # at all (8 s watched, Ray 2.61), so a grace for the others was always waited out
        # in full; the cluster keeps nothing (its temp dir goes next). Until the session
        # is empty: a process forked as its parent was killed is killed on the next round.
        end = time.monotonic() + 10.0   # a guard: a killed process is gone in milliseconds
        while (left := session_processes(start.pid)) and time.monotonic() < end:
            for pid in left:
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            time.sleep(0.02)
        subprocess.run(["rm", "-rf", str(temp)], check=False)


def _ray_reason(e: Exception) -> str:
    name = type(e).__name__
    first = next((line.strip() for line in str(e).splitlines() if line.strip()), "")
    if "WorkerCrashed" in name or "died" in first.lower():
        return f"Ray worker died ({name})"
    return f"{name}: {first}"[:200]


@contextmanager
def sigterm_as_interrupt():
    """SIGTERM (a job scheduler's stop, `kill`) handled as Ctrl-C: the workers are
    stopped and the finished results kept, instead of the parent dying alone and its
    workers running on."""
    def interrupt(signum, frame):
        raise KeyboardInterrupt

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:   # not the main thread: leave the default
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def make_pool(jobs: int = 1, ray: str | None = None):
    """The pool a command line asks for: ``--ray ADDRESS``, else ``--jobs N``."""
    if ray:
        return Ray(ray, cpus=jobs)
    return Serial() if jobs <= 1 else Processes(jobs)
