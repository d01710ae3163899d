"""Shared test setup: decompositions of the user's meshes are cached in a temporary
directory, never in the user's cache (scenes/convex.py: CHAMFER_CACHE_DIR)."""

import os
import tempfile

import pytest


@pytest.fixture(autouse=True, scope="session")
def _convex_cache():
    with tempfile.TemporaryDirectory(prefix="chamfer-convex-") as d:
        old = os.environ.get("CHAMFER_CACHE_DIR")
        os.environ["CHAMFER_CACHE_DIR"] = d
        yield d
        if old is None:
            os.environ.pop("CHAMFER_CACHE_DIR", None)
        else:
            os.environ["CHAMFER_CACHE_DIR"] = old
