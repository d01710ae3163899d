"""How a command stops on a signal: Ctrl-C (SIGINT) or ``kill``/a job scheduler (SIGTERM).

The standard: a fault at run time brings the robot to a safe state, says why and loses no
data. A signal is one such fault, and it can land on any bytecode, so one handler (``Stop``)
takes both signals for the command's whole span (``stops_on_signals``) and its *mode* says
what a signal does wherever it lands:

- ``RAISE``: at once (``Terminated`` for SIGTERM, ``KeyboardInterrupt`` for SIGINT). Before
  the event log is opened (nothing to lose: one line, exit 143 or 130), in the run's loop
  (the loop's ``except`` stops the robot and ends the logs) and after the run.
- ``HOLD``: noted, and raised where the mode turns back to ``RAISE`` (``arm``). From the
  event log's opening until the loop begins: a stop there is the loop's first act, so the
  log gets its header and its end and the summary is printed, whatever the set-up was doing.
  A second Ctrl-C raises at once (a person who will not wait for a long set-up).
- ``FINISH``: the files are closing. SIGTERM is ignored; a first Ctrl-C is noted and said, a
  second abandons the clean-up.

The handler turns ``RAISE`` into ``FINISH`` itself as it raises, so the code that catches
the stop already runs in the clean-up's mode: no bytecode lies between a stop and its
clean-up where another signal could cut it short. The loop turns to ``FINISH`` before it
leaves its ``try`` for the same reason.
"""

from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager

RAISE, HOLD, FINISH = "raise", "hold", "finish"
SIGNALS = (signal.SIGINT, signal.SIGTERM)
NAMES = {signal.SIGINT: "interrupted (SIGINT, Ctrl-C)", signal.SIGTERM: "terminated (SIGTERM)"}


class Terminated(KeyboardInterrupt):
    """SIGTERM, stopping a run the way Ctrl-C does."""


def stop_of(signum: int) -> KeyboardInterrupt:
    """The exception a signal stops the command with."""
    return Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def stop_reason(e: KeyboardInterrupt) -> str:
    """What a stop is called in the event log's end record and on the command line."""
    return NAMES[signal.SIGTERM if isinstance(e, Terminated) else signal.SIGINT]


class Stop:
    """The handler of ``signals`` while ``stops_on_signals`` (or a library run's own,
    ``Run.execute``) is in force; ``mode`` is one of RAISE, HOLD, FINISH (module doc)."""

    def __init__(self, signals=SIGNALS, mode: str = RAISE):
        self.signals, self.mode = tuple(signals), mode
        self.noted: int | None = None   # the first signal held (HOLD) or, in FINISH, a Ctrl-C
        self.sigterm = False            # one came, in any mode (a library run hands it on)
        self.old: dict = {}             # the handlers before, by signal (stops_on_signals)

    def __call__(self, signum, frame):
        self.sigterm = self.sigterm or signum == signal.SIGTERM
        if self.mode == RAISE:
            self.mode, self.noted = FINISH, None
            raise stop_of(signum)
        if self.mode == FINISH and signum != signal.SIGINT:
            return   # the files are closing: a SIGTERM must not cut them short
        if self.noted is None:
            self.noted = signum
            if signum == signal.SIGINT:
                print("chamfer: " + ("stopping as the set-up ends (Ctrl-C again to stop at once)"
                                     if self.mode == HOLD else
                                     "closing the files (Ctrl-C again to abandon them)"),
                      file=sys.stderr, flush=True)
        elif signum == signal.SIGINT and self.noted == signal.SIGINT:
            self.mode, self.noted = FINISH, None   # a second Ctrl-C: the person means it
            raise KeyboardInterrupt()

    def hold(self) -> None:
        """From now on a signal waits for ``arm`` (a second Ctrl-C does not)."""
        if self.mode == RAISE:
            self.mode = HOLD

    def arm(self) -> None:
        """A signal stops the command where it lands from now on; one held stops it here."""
        self.mode = RAISE
        held, self.noted = self.noted, None
        if held is not None:
            self.mode = FINISH
            raise stop_of(held)

    def finish(self) -> None:
        """The clean-up begins: SIGTERM ignored, a first Ctrl-C noted, a second abandons it.
        A signal held and not yet acted on is dropped (the clean-up is its stop)."""
        if self.mode != FINISH:
            self.mode, self.noted = FINISH, None

    def done(self) -> None:
        """The clean-up is over: signals stop the command at once again."""
        self.mode, self.noted = RAISE, None

    def release(self) -> None:
        """The handlers before are back (early, for a command that keeps Python's own)."""
        while self.old:
            s, handler = self.old.popitem()
            signal.signal(s, handler)

    @staticmethod
    def in_force() -> "Stop | None":
        """The ``Stop`` handling SIGINT now, if one does."""
        h = signal.getsignal(signal.SIGINT)
        return h if isinstance(h, Stop) else None


class NoStop:
    """Off the main thread no handler can be set: the modes are no-ops."""

    mode, sigterm = RAISE, False

    def hold(self):
        pass

    arm = finish = done = release = hold


@contextmanager
def stops_on_signals(signals=SIGNALS, mode: str = RAISE):
    """Within this block ``signals`` are handled by one ``Stop`` (yielded; ``NoStop`` off
    the main thread); the handlers before are given back as it ends. A signal still held
    when the block ends (no ``arm`` came to take it) stops the command there."""
    if threading.current_thread() is not threading.main_thread():
        yield NoStop()
        return
    stop = Stop(signals, mode)
    try:   # installed inside: one that stops the command at once still gives the rest back
        for s in signals:
            stop.old[s] = signal.signal(s, stop)
        yield stop
    finally:
        stop.release()
    if stop.mode == HOLD and stop.noted is not None:
        raise stop_of(stop.noted)
