"""`chamfer ARGS` for the tests, as a user's shell runs it.

``chamfer`` calls ``chamfer.cli.main`` in this process, from ``cwd``, its output captured,
the environment restored after it (``--calibration`` sets a variable). A spawned CLI
costs two seconds of CPU for its interpreter and imports before it does anything; tests
of what a command prints and returns get the same from this process. ``spawned`` is the
user's own process (``python -m chamfer.cli``): kept for the tests of the entry point
and of commands with worker processes (``--jobs 2``: a spawned worker starts from its
parent's main module, which in this process is pytest's)."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass


@dataclass
class Result:
    returncode: int
    stdout: str
    stderr: str


def chamfer(*args, cwd=None) -> Result:
    from chamfer.cli import main

    out, err = io.StringIO(), io.StringIO()
    here, env = os.getcwd(), dict(os.environ)
    try:
        if cwd is not None:
            os.chdir(cwd)
        with redirect_stdout(out), redirect_stderr(err):
            code = main([str(a) for a in args])
    finally:
        os.chdir(here)
        os.environ.clear()
        os.environ.update(env)
    return Result(code, out.getvalue(), err.getvalue())


def spawned(*args, cwd=None, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "chamfer.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, env=env)
