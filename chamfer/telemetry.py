"""Telemetry: the sinks a run reports to, and what they are told.

A sink hears ``open(info, sim)`` once, before the loop's clock and the robot's first
reading (``info``: the declared ``RunInfo``; ``sim``: the robot's ``sim_view()``, the
simulated world for a viewer, None on hardware): its set-up, files and viewers opened and
what is logged once. Then ``start(t)`` as the loop begins (``t``: the robot's time),
``state(t, leaf)`` for every change of the active state and ``event(ev)`` for every event
taken (the executor's listeners), ``tick(t, signals, behaviour, state)`` after every
tick's command (``state``: the active leaf), ``end(outcome, t, reason)`` when the run is
over and ``close()`` last (also after a fault, Ctrl-C or SIGTERM). Only ``open`` may be
slow; ``start`` and ``tick`` run inside the 1 kHz budget, so a slow sink decimates or
buffers there. ``Telemetry`` itself does nothing; ``Fanout`` feeds several sinks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from .eventlog import EventLog


@dataclass(frozen=True)
class RunInfo:
    """What telemetry knows of a run (it never sees the run's parts)."""

    task: str
    path: str | None
    seed: int
    controller: str
    robot: str
    axes: tuple[str, ...]
    states: tuple[str, ...]            # every state path of the program
    fixture: str | None
    scene_params: dict
    variables: dict                    # the task variables before the start ({robot: ...} ones
                                       # are measured as the loop begins: read them in signals)
    frame_origin: tuple[float, float, float]
    frame_yaw: float
    signals: dict                      # the tick's signal set, filled in place (read only)
    model_pose: Callable | None = None  # the law's internal model pose (NAC), if it has one
    start: dict | None = None          # the task's start pose (task frame, by axis)


class Telemetry:
    def open(self, info: RunInfo, sim=None) -> None: ...

    def start(self, t: float) -> None: ...

    def state(self, t: float, leaf: str) -> None: ...

    def event(self, ev) -> None: ...

    def tick(self, t: float, signals: dict, behaviour, state: str) -> None: ...

    def end(self, outcome: str, t: float, reason: str | None) -> None: ...

    def close(self) -> None: ...


class Fanout(Telemetry):
    def __init__(self, *sinks: Telemetry):
        self.sinks = sinks
        ticking = [s for s in sinks if type(s).tick is not Telemetry.tick]
        if len(ticking) == 1:   # the loop calls that sink's tick itself, not a loop over all
            self.tick = ticking[0].tick

    def open(self, info, sim=None):
        for s in self.sinks:
            s.open(info, sim)

    def start(self, t):
        for s in self.sinks:
            s.start(t)

    def state(self, t, leaf):
        for s in self.sinks:
            s.state(t, leaf)

    def event(self, ev):
        for s in self.sinks:
            s.event(ev)

    def tick(self, t, signals, behaviour, state):
        for s in self.sinks:
            s.tick(t, signals, behaviour, state)

    def end(self, outcome, t, reason):
        for s in self.sinks:
            s.end(outcome, t, reason)

    def close(self):
        for s in self.sinks:
            s.close()


def event_record(ev) -> dict:
    """An event as the logs write it (the JSON-lines log and the recording alike); a
    supervisor's fault carries its ``reason``."""
    rec = {"kind": "event", "t": float(ev.t), "name": ev.name, "from": ev.source,
           "to": ev.dest, "values": {k: float(v) for k, v in (ev.values or {}).items()}}
    if ev.reason is not None:
        rec["reason"] = ev.reason
    return rec


class EventLogSink(Telemetry):
    """Writes the run's header and every event to a JSON-lines file as they happen."""

    def __init__(self, path):
        self.log = EventLog(path)

    def open(self, info, sim=None):
        self.log.write({"kind": "run", "task": info.task, "seed": info.seed,
                        "controller": info.controller, "source": info.path})

    def event(self, ev):
        self.log.write(event_record(ev))

    def end(self, outcome, t, reason):
        """The last record: a log without it was cut off."""
        self.log.write({"kind": "end", "outcome": outcome, "t": float(t), "reason": reason})

    def close(self):
        self.log.close()
