"""Files a command writes for its user, whole or not at all.

A tuning result, a calibration, an identified robot or a sweep's summary replaces what
was at its path. Written in place, a signal, a full disk or a crash half-way leaves half
a file where a good one was, and the next run reads it. Written to a temporary file
beside it and renamed over it (``os.replace``: atomic on one file system), a reader sees
the old file or the new one, never a part.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path


def write_whole(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` through a rename; an existing file's permissions
    are kept, and a failed write leaves it as it was (and no temporary file)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.part")
    try:
        tmp.write_text(text, encoding="utf-8")
        if path.exists():
            os.chmod(tmp, stat.S_IMODE(path.stat().st_mode))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
