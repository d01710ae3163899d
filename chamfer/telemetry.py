"""Telemetry hook points of the run loop.

The loop calls ``start`` once, ``event`` for every fired event, ``tick`` every tick and
``close`` at the end (also after a fault or Ctrl-C). A sink that is slow must decimate
or buffer in ``tick``: it runs inside the 1 kHz budget. ``Telemetry`` itself does
nothing; ``Fanout`` feeds several sinks.
"""

from __future__ import annotations

from .eventlog import EventLog


class Telemetry:
    def start(self, run) -> None: ...

    def tick(self, t: float, signals: dict, behaviour, state: str) -> None: ...

    def event(self, ev) -> None: ...

    def close(self) -> None: ...


class Fanout(Telemetry):
    def __init__(self, *sinks: Telemetry):
        self.sinks = sinks

    def start(self, run):
        for s in self.sinks:
            s.start(run)

    def tick(self, t, signals, behaviour, state):
        for s in self.sinks:
            s.tick(t, signals, behaviour, state)

    def event(self, ev):
        for s in self.sinks:
            s.event(ev)

    def close(self):
        for s in self.sinks:
            s.close()


class EventLogSink(Telemetry):
    """Writes the run's header and every event to a JSON-lines file as they happen."""

    def __init__(self, path):
        self.log = EventLog(path)

    def start(self, run):
        self.log.write({"kind": "run", "task": run.task.name, "seed": run.seed,
                        "controller": run.controller_name, "source": run.task.path})

    def event(self, ev):
        self.log.write({"kind": "event", "t": ev.t, "name": ev.name, "from": ev.source,
                        "to": ev.dest, "values": {k: float(v) for k, v in (ev.values or {}).items()}})

    def close(self):
        self.log.close()
