"""Shared test setup: decompositions of the user's meshes (scenes/convex.py) are cached
in a temporary directory for the session, never in the user's cache directory. Set at
configure time so the scenarios collected from tasks/ and examples/ use it too."""

import gc
import json
import os
import shutil
import signal
import tempfile
from pathlib import Path

import pytest

_made: list[str] = []


def pytest_configure(config):
    # A shell without job control starts a background command with SIGINT ignored, and an
    # ignored signal stays ignored across exec: every `chamfer` a test spawns would then
    # ignore the Ctrl-C the tests send it. Give this process (and so its children and
    # xdist's workers) a terminal's default.
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if "CHAMFER_CACHE_DIR" not in os.environ:
        _made.append(tempfile.mkdtemp(prefix="chamfer-convex-"))
        os.environ["CHAMFER_CACHE_DIR"] = _made[-1]
    # Compiled kernels (chamfer/jit.py) in the user's numba cache, named now: a test that
    # gives a command another HOME (its own tmp_path) would otherwise have that command
    # compile every kernel again (about 7 s of CPU), and so would a worker whose first
    # kernel is resolved inside such a test.
    from chamfer import jit

    os.environ["NUMBA_CACHE_DIR"] = jit.cache_dir()


def pytest_unconfigure(config):
    for d in _made:
        shutil.rmtree(d, ignore_errors=True)
        if os.environ.get("CHAMFER_CACHE_DIR") == d:
            del os.environ["CHAMFER_CACHE_DIR"]


class UserData:
    """The user's data directory of one test (``XDG_DATA_HOME`` and ``HOME`` in its
    tmp_path, no ``$CHAMFER_CALIBRATION_DIR``), and what the installed package held
    before: ``package_unchanged()`` says whether the package's files are as they were."""

    def __init__(self, root):
        from chamfer.hardware.calibration_files import package_root
        from chamfer.scenes.base import HERE as scenes

        self.calibration = root / "data" / "chamfer" / "calibration"
        # In a checkout the package root is the repository: its hidden folders (.git, a
        # CI's .venv of several GB) are no part of the package and are not read.
        self.roots = (package_root(), scenes)
        self.before = self._files()

    def _files(self):
        files = {}
        for root in self.roots:
            for folder, dirs, names in os.walk(root):
                dirs[:] = sorted(d for d in dirs if not d.startswith(".") and d != "__pycache__")
                for name in names:
                    if not name.startswith("."):
                        path = os.path.join(folder, name)
                        with open(path, "rb") as f:
                            files[path] = f.read()
        return files

    def package_unchanged(self) -> bool:
        return self._files() == self.before


@pytest.fixture
def user_data(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.delenv("CHAMFER_CALIBRATION_DIR", raising=False)
    return UserData(tmp_path)


# -- sharing the tests out (pytest-xdist, --dist loadgroup in pyproject) ------------------
# Each worker takes the next work unit when it runs low. Units go out longest first, so
# the last to start are short and the workers finish together; a long test started last
# would leave the other worker idle until it ends. tests/costs.json: the units of about
# 2.5 s or more, in CPU seconds from a timed run (the Ray module in wall seconds: its
# cluster's processes are not the test's); a unit not in it counts as short.
COSTS = json.loads((Path(__file__).parent / "costs.json").read_text())


def _unit(item) -> str:
    """A test module with a module- or class-scoped fixture is one unit (its fixture runs
    once, on one worker); every other test, and every scenario seed, is its own."""
    if isinstance(item, pytest.Function):
        defs = item._fixtureinfo.name2fixturedefs.values()
        if any(d[-1].scope in ("module", "class") for d in defs if d):
            return item.nodeid.split("::")[0]
    return item.nodeid


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(session, config, items):
    if not hasattr(config, "workerinput"):   # not an xdist worker: collection order
        return
    units: dict[str, list] = {}
    for item in items:
        units.setdefault(_unit(item), []).append(item)
    order = sorted(units, key=lambda u: -COSTS.get(u, 0))   # stable: collection order within
    items[:] = [item for u in order for item in units[u]]
    for u in order:
        for item in units[u]:
            item.add_marker(pytest.mark.xdist_group(u))



def pytest_collection_finish(session):
    # What collection built (MuJoCo's, pinocchio's and numba's modules, every task file's
    # tree, the items) lives to the end: out of the collector's reach. And young
    # collections fourteen times rarer: a test's scenes, parsed trees and run results
    # survive a few hundred allocations anyway, and each collection that finds them alive
    # walks them again (about 5-10 % of the suite's CPU, measured on the scenario and loader
    # modules). Cycles are still freed, a little later.
    gc.freeze()
    gc.set_threshold(10_000, 20, 20)
