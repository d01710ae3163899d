"""The per-process cache of loaded parts and fixtures (scenes/parts.py ``loaded``): a hit
while every file read keeps its size and mtime, a reload when one changes, and at most
``_LOADED_MAX`` entries, the least recently used going first."""
import os

import pytest

from chamfer.scenes import parts


class _Source:
    """Stands in for a mesh source: records its loads, reads nothing."""

    loads: list = []

    def __init__(self, spec, which):
        self.spec, self.which = spec, which

    def load(self, *args):
        _Source.loads.append((self.which, self.spec["path"]))
        return self


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setattr(parts, "_LOADED", {})
    monkeypatch.setattr(parts, "source", _Source)
    monkeypatch.setattr(_Source, "loads", [])
    fixture = tmp_path / "fixture.stl"
    fixture.write_text("solid f\nendsolid f\n")

    def load(name: str):
        part = tmp_path / f"{name}.stl"
        if not part.exists():
            part.write_text("solid p\nendsolid p\n")
        return parts.loaded({"source": "mesh", "path": str(part)}, {"source": "mesh", "path": str(fixture)}, 0.2)

    return load, fixture


def test_the_same_mappings_are_loaded_once(cache):
    load, _ = cache
    first = load("a")
    assert load("a") == first
    assert len(_Source.loads) == 2            # the part and the fixture, once


def test_a_changed_file_is_loaded_again(cache):
    load, fixture = cache
    first = load("a")
    st = os.stat(fixture)
    os.utime(fixture, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000))
    again = load("a")
    assert again[0] is not first[0] and len(_Source.loads) == 4


def test_the_least_recently_used_entry_goes_first(cache, monkeypatch):
    load, _ = cache
    monkeypatch.setattr(parts, "_LOADED_MAX", 2)
    a, b = load("a"), load("b")
    assert load("a") == a                     # a used again: b is now the oldest
    load("c")
    assert len(parts._LOADED) == 2
    n = len(_Source.loads)
    assert load("a") == a and len(_Source.loads) == n          # kept
    load("b")
    assert len(_Source.loads) == n + 2                          # evicted, loaded anew
