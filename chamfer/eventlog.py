"""The plain event log: one JSON object per line, flushed as written, so it survives a
crash of the process (the last line may be lost, never the ones before)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path


def json_safe(value):
    """A copy fit for strict JSON: NaN and ±inf become null (``json.dumps`` would write
    ``NaN``/``Infinity``, which no strict parser reads); numpy scalars become floats."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if hasattr(value, "item") and hasattr(value, "dtype"):  # a numpy scalar
        return json_safe(value.item())
    return value


def dumps(record) -> str:
    """One record as strict JSON (see ``json_safe``)."""
    return json.dumps(json_safe(record), allow_nan=False, default=float)


class EventLog:
    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "w", encoding="utf-8")

    def write(self, record: dict) -> None:
        self._f.write(dumps(record) + "\n")
        self._f.flush()

    def close(self) -> None:
        if not self._f.closed:
            self._f.flush()
            os.fsync(self._f.fileno())
            self._f.close()
