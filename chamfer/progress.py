"""Progress of a batch of work (sweep trials, tuning candidates, calibration passes).

One bar on a terminal: done/total, rate, elapsed and remaining time, and successes
so far when the work items have an outcome. Where the stream is not a terminal (a log
file, a pipe, CI) it prints nothing: the command's own summary follows.

    with Progress(len(trials), "trials") as bar:
        for r in results:
            bar.advance(success=r["outcome"] == "accept")
"""

from __future__ import annotations

import sys
from typing import TextIO

from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, ProgressColumn, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)
from rich.progress import Progress as _RichProgress
from rich.text import Text


class _Rate(ProgressColumn):
    """Items per minute (a trial takes seconds, a per-second rate reads as 0.3/s)."""

    def render(self, task) -> Text:
        speed = task.finished_speed or task.speed
        return Text("" if speed is None else f"{speed * 60:6.1f}/min", style="progress.data.speed")


class Progress:
    """A context manager; ``advance`` once per finished item. ``stream`` None: silent."""

    def __init__(self, total: int, what: str = "items", stream: TextIO | None = sys.stderr,
                 console: Console | None = None):
        if console is None and stream is not None:
            console = Console(file=stream, stderr=stream is sys.stderr)
        self.enabled = console is not None and console.is_terminal
        self.done = 0
        self.successes = 0
        self._counted = False   # whether any item reported an outcome
        self._what = what
        self._bar = None
        if self.enabled:
            self._bar = _RichProgress(
                TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                TextColumn("{task.fields[ok]}"), _Rate(), TimeElapsedColumn(), TextColumn("eta"),
                TimeRemainingColumn(), console=console, transient=False)
            self._task = self._bar.add_task(what, total=total, ok="")

    def __enter__(self) -> Progress:
        if self._bar is not None:
            self._bar.start()
        return self

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.stop()

    def advance(self, success: bool | None = None, n: int = 1) -> None:
        self.done += n
        if success is not None:
            self._counted = True
            self.successes += n if success else 0
        if self._bar is not None:
            ok = f"{self.successes} ok" if self._counted else ""
            self._bar.update(self._task, advance=n, ok=ok)

    def describe(self, text: str) -> None:
        """Replace the label (e.g. the best objective so far while tuning)."""
        if self._bar is not None:
            self._bar.update(self._task, description=text)
