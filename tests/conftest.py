"""Shared test setup: decompositions of the user's meshes (scenes/convex.py) are cached
in a temporary directory for the session, never in the user's cache directory. Set at
configure time so the scenarios collected from tasks/ and examples/ use it too."""

import os
import shutil
import tempfile

_made: list[str] = []


def pytest_configure(config):
    if "CHAMFER_CACHE_DIR" not in os.environ:
        _made.append(tempfile.mkdtemp(prefix="chamfer-convex-"))
        os.environ["CHAMFER_CACHE_DIR"] = _made[-1]


def pytest_unconfigure(config):
    for d in _made:
        shutil.rmtree(d, ignore_errors=True)
        if os.environ.get("CHAMFER_CACHE_DIR") == d:
            del os.environ["CHAMFER_CACHE_DIR"]
