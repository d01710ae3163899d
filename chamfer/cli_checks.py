"""Command-line values checked before any work starts: each bad one is one line, exit 2.

Numbers go through argparse ``type=`` functions (``--max-time nan``, ``--view-rate 0``,
``--seed -5`` are refused as they are parsed); output paths are tried for writing before
a scene is built, so a run or a sweep never ends in a traceback, or after all its work,
because its log could not be written; an error nobody foresaw is one line that says so
and where its traceback went.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

EXIT_USAGE = 2
EXIT_INTERNAL = 3  # not the user's input, not a task that failed: a bug of ours
EXIT_PIPE = 141    # the reader of stdout went away: what a shell shows for a process SIGPIPE ended


class Parser(argparse.ArgumentParser):
    """argparse, with its errors on one line (``chamfer run: --seed: ...``), not a usage
    block followed by the error."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: {message} (see {self.prog} --help)\n")


def positive_float(text: str) -> float:
    """A finite number > 0 (``--max-time``, ``--view-rate``)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return v


def seed(text: str) -> int:
    """A scene seed: an integer >= 0 (numpy's generators take no negative seed)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return v


def writable(path, what: str) -> str | None:
    """Why ``path`` cannot be written as ``what`` (None when it can): tried now, before
    any work. Missing parent folders are made (the run would make them); a file that did
    not exist is removed again."""
    p = Path(path)
    if p.is_dir():
        return f"cannot write the {what} {str(path)!r}: it is a directory"
    existed = p.exists()
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        with open(p, "a"):
            pass
    except (FileExistsError, NotADirectoryError):
        blocker = next((a for a in p.parents if a.exists() and not a.is_dir()), p.parent)
        return f"cannot write the {what} {str(path)!r}: {str(blocker)!r} is a file, not a folder"
    except OSError as e:
        return f"cannot write the {what} {str(path)!r}: {e.strerror or e}"
    if not existed:
        try:
            p.unlink()
        except OSError:
            pass
    return None


def reader_gone() -> int:
    """Stdout's reader went away (`chamfer schema | head`): stop without a word, as a tool
    that SIGPIPE ended would (Python ignores the signal and raises instead). Stdout is
    pointed at the null device so that the exit's flush of what is still buffered does
    not fail a second time."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):   # stdout without a descriptor (tests)
        pass
    return EXIT_PIPE


def internal_error(e: BaseException, prog: str, event_log=None) -> int:
    """One line for an error that is no one's input: what it was, where its traceback
    was written and where the run's event log is."""
    import tempfile  # here, not at the top: only a bug needs them, and every command
    import traceback  # (`chamfer --help` too) would pay their import

    where = ""
    try:
        with tempfile.NamedTemporaryFile("w", prefix="chamfer-error-", suffix=".txt",
                                         delete=False) as f:
            traceback.print_exception(type(e), e, e.__traceback__, file=f)
            where = f"; traceback in {f.name}"
    except OSError:
        pass
    log = f"; event log {event_log}" if event_log else ""
    print(f"{prog}: internal error (a bug, not your input): {type(e).__name__}: {e}{where}{log}",
          file=sys.stderr)
    return EXIT_INTERNAL
