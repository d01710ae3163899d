"""What the tests of a running `chamfer sweep` (worker processes, Ray) share: the rows
its --out CSV holds so far, and a wait that guards against a hang."""

import csv
import time
from pathlib import Path


def csv_rows(path: Path) -> list[dict]:
    """The trials written to a sweep's --out CSV so far (none before it exists)."""
    return list(csv.DictReader(path.open())) if path.exists() else []


def wait_for(predicate, timeout: float = 600.0) -> None:
    """Until ``predicate()`` holds: a guard against a hang, not a timing."""
    end = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < end, "timed out"
        time.sleep(0.05)
