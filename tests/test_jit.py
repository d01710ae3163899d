"""chamfer/jit.py's plain(): a kernel first resolved inside is its Python function there
and compiled after it; the feasibility check measures its robot that way, in a world
without display meshes (no numba, no trimesh for one look at the start pose)."""

import sys
from pathlib import Path

import numpy as np
import pytest

from chamfer import jit
from chamfer.automata.loader import load_task
from chamfer.feasibility import measure

TASK = Path(__file__).resolve().parent.parent / "tasks" / "peg_in_hole.yaml"


def _add(a, b):
    return a + b


def test_a_kernel_first_resolved_plain_is_python_there_and_compiled_after(monkeypatch):
    k = jit.Kernel(_add)
    compiled = object()
    monkeypatch.setattr(jit, "enabled", lambda: True)
    monkeypatch.setattr(k, "jitted", lambda: compiled)
    with jit.plain():
        assert k.resolve() is _add and not k.compiled
        assert k(1.0, 2.0) == 3.0 and k._resolved is _add
    assert k._resolved is None and not k.compiled        # unresolved again, as before
    assert k.resolve() is compiled and k.compiled
    with jit.plain():
        assert k.resolve() is compiled and k.compiled    # already compiled: kept
    assert k._resolved is compiled


def test_a_kernel_another_process_is_compiling_is_waited_for(monkeypatch, tmp_path):
    """The lock file beside the cache: held elsewhere (another open file, as another
    process holds it), the kernel waits; released, it compiles (or loads) at once."""
    import fcntl
    import threading

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(jit, "_numba", lambda: None)
    k, compiled, done = jit.Kernel(_add), object(), threading.Event()
    monkeypatch.setattr(k, "_compile", lambda nb: compiled)
    got = []
    with open(tmp_path / f"{_add.__module__}._add.lock", "a") as other:
        fcntl.flock(other, fcntl.LOCK_EX)
        thread = threading.Thread(target=lambda: (got.append(k.jitted()), done.set()))
        thread.start()
        assert not done.wait(0.3) and got == []
    assert done.wait(30) and got == [compiled]
    thread.join()


def _boom(*args, **kw):
    raise AssertionError("compiled or extruded for the check")


@pytest.mark.parametrize("robot", ["adeptone", "kinova"])
def test_the_check_measures_without_compiling_a_kernel_or_making_a_display_mesh(monkeypatch, robot):
    import trimesh

    for mod in [m for name, m in sys.modules.items() if name.startswith("chamfer")]:
        for k in [v for v in vars(mod).values() if isinstance(v, jit.Kernel)]:
            for attr, value in (("_resolved", None), ("compiled", False)):
                monkeypatch.setattr(k, attr, value)
    monkeypatch.setattr(jit.Kernel, "jitted", _boom)
    monkeypatch.setattr(trimesh.creation, "extrude_polygon", _boom)
    at = measure(load_task(TASK), robot)
    assert np.isfinite(at.J).all() and np.isfinite(at.gravity).all()
    at.travel("z", -1)   # the walk after the check's robot is gone: its kinematics still run
    assert all(k._resolved is None for mod in list(sys.modules.values()) if getattr(mod, "__name__", "").startswith("chamfer")
               for k in vars(mod).values() if isinstance(k, jit.Kernel))


LOADS_A_KERNEL = r"""
import sys
from chamfer import jit
from chamfer.safety import BROKEN
BROKEN.resolve()
assert BROKEN.compiled, "numba missing or CHAMFER_JIT=0"
print(sorted(m for m in sys.modules if m == "scipy.linalg" or m.startswith("scipy.linalg.")))
"""


def test_a_process_that_loads_a_compiled_kernel_does_not_import_scipy_linalg():
    """numba's BLAS probe (its array registries' import) is answered without SciPy's
    linear algebra, which no kernel calls: about 0.3 s of CPU a process."""
    import os
    import subprocess

    env = {k: v for k, v in os.environ.items() if k != jit.ENV}
    out = subprocess.run([sys.executable, "-c", LOADS_A_KERNEL], capture_output=True, text=True,
                         timeout=300, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split("\n")[-2] == "[]"


def test_after_numba_loads_blas_is_there_for_code_that_calls_it():
    """The probe's module is hidden only while numba's registries import: np.dot in
    compiled code still finds SciPy's BLAS, and an import of it works as before."""
    nb = jit._numba()   # a dependency (pyproject)
    assert jit._BLAS_PROBE not in sys.modules or sys.modules[jit._BLAS_PROBE] is not None
    dot = nb.njit(lambda a, b: np.dot(a, b))
    a = np.arange(9.0).reshape(3, 3)
    assert np.array_equal(dot(a, a), a @ a)
    import scipy.linalg.cython_blas  # noqa: F401
