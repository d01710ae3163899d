"""The Rerun telemetry sink: a run streamed to a viewer or recorded to an ``.rrd`` file.

Logged once, at ``open`` (before the loop's clock: the loop pays none of it), static: the
scene from the MuJoCo model (``rerun_scene``), the markers' styles, the layout. Logged at
``start``: the task (name, file, parameters, its variables as they start) and the first
sample (the moving bodies' first poses). Logged at the event's exact times (simulated,
tick, wall clock), sent on the ticks after it, one log call a tick: every event as a
``TextLog`` entry on ``events`` with its record as JSON (the same fields as the plain
event log), supervisor faults at level ERROR; the active state path as a ``StateChange``
on ``automaton/state``; event markers on ``signals/events/*``.
Logged decimated (``rate`` Hz, default 100): moving body poses, per-axis time series of
force, torque, position and attractor, the attractor and the NAC model as markers and the
sensed force as an arrow at the tool.

Why the batching: one ``rr.log`` costs 40-90 µs and one ``send_columns`` ~200-300 µs
whatever its length (engineering notes; measured again here), while the tick budget is
1 ms and the tick itself ~75 µs. So ``tick`` only copies a few floats into preallocated
numpy rows when a sample is due, and every ``batch`` samples the rows go out as three
Arrow record batches (signals, bodies, markers), each carrying many entities in one call
(0.3-1 ms each; the bodies' 2 ms with multi_tier's 18 moving bodies: the cost is per
entity, nearly independent of the number of rows). The three are sent on three
consecutive ticks, never together, so one tick never pays more than one of them. The
SDK's own threads do the I/O: nothing here waits for a viewer.

How large a batch: a viewer watching live sees a sample one batch late. A live
destination (``connect``, ``spawn``, ``serve``) sends a batch once it holds ``LIVE_BATCH``
samples (half a second at 100 Hz, on hardware the viewer's latency) and its first sample
is ``LIVE_PERIOD`` old by the wall clock: a simulation at 20 times real time fills 50
samples in 25 ms, and a person watching needs no more than ten pictures a second, so
there a batch holds some 200 (at most ``FILE_BATCH``). A file has nobody waiting for it:
``FILE_BATCH`` samples a batch, a fifth of the sends and so of the recording's CPU on the
loop's thread and Rerun's. What a batch holds is sent at ``close`` (the end of every
run, a fault's included); a process killed outright loses at most one batch of samples
from the file, never an event (the JSON-lines event log is written as they happen).

A logging failure must never stop the control loop: every hook catches its exceptions,
reports the first one on stderr and turns the sink off. The JSON-lines event log is a
separate sink and is written before this one sees the event.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
import uuid
from collections import deque
from collections.abc import Callable
from operator import itemgetter
from pathlib import Path

import numpy as np
import numpy.ma  # noqa: F401 - Rerun's vector encoders reach for np.ma on first use: loaded
#                 with the sink (~13 ms), not inside the run's first tick
import pyarrow as pa
import rerun as rr
from rerun.chunk import Chunk

from chamfer.automata.schema import SEPARATOR
from chamfer.automata.signals import WRENCH, attractor_name

from .rerun_layout import EVENTS, STATE, blueprint, series_path, task_eye
from .rerun_scene import body_names, body_path, log_scene, moving_bodies, xyzw
from .eventlog import dumps
from .telemetry import Telemetry, event_record

APP_ID = "chamfer"
LIVE_BATCH = 50     # samples: 0.5 s behind the loop at the default 100 Hz
LIVE_PERIOD = 0.1   # s of wall clock: a live viewer's ten updates a second
FILE_BATCH = 1000   # samples: 10 s at 100 Hz; ~1-2 MB of rows for a robot and its fixture
# Arrow length: 2 mm per newton, so the ~10-20 N of a search reads as 2-4 cm.
WRENCH_SCALE = 0.002
_NS = 1e9
# Timelines: simulated time, the tick number, and the wall clock (on hardware the one that
# matters; in simulation it shows the real-time factor).
TIMELINES = ("sim_time", "tick", "wall_time")
_INDEX_META = {name: {b"rerun:kind": b"index", b"rerun:index_name": name.encode()}
               for name in TIMELINES}


def grpc_url(addr: str) -> str:
    """``--connect`` takes a URL or host:port (the viewer's default port is 9876)."""
    if "://" in addr:
        return addr
    host, _, port = addr.rpartition(":") if ":" in addr else (addr, "", "9876")
    return f"rerun+http://{host or '127.0.0.1'}:{port or 9876}/proxy"


def display_available() -> bool:
    """Whether a spawned viewer can open a window (Linux needs X11 or Wayland; macOS and
    Windows always have a desktop session when a user runs the command)."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def viewer_reachable(url: str, timeout: float = 1.0) -> bool:
    """A TCP probe of the viewer's port. Without it, the SDK retries a dead address until
    the end of the run and then waits 5-10 s to give up; with it, we say so at once."""
    rest = url.split("://", 1)[-1].split("/", 1)[0]
    host, _, port = rest.rpartition(":")
    try:
        with socket.create_connection((host or "127.0.0.1", int(port or 9876)), timeout=timeout):
            return True
    except (OSError, ValueError):
        return False


class _Stream:
    """One entity's component columns of the batched data: where they go and their Arrow
    fields. The fields come from a one-row chunk built by Rerun itself (so the datatype
    and the component descriptors are exactly what ``send_columns`` would produce), once
    per kind of column in a process; an entity's own fields differ only in its path."""

    _templates: dict = {}

    def __init__(self, entity: str, kind: str):
        path = entity.encode()
        self.fields = [pa.field(f"{entity}:{f.name}", f.type, metadata={**f.metadata, b"rerun:entity_path": path})
                       for f in self._template(kind)]

    @classmethod
    def _template(cls, kind: str) -> list:
        if kind not in cls._templates:
            one, vec = [0.0], [[0.0, 0.0, 0.0]]
            columns = {"scalars": lambda: rr.Scalars.columns(scalars=one),
                       "pose": lambda: rr.Transform3D.columns(translation=vec, quaternion=[[0, 0, 0, 1]]),
                       "points": lambda: rr.Points3D.columns(positions=vec),
                       "arrows": lambda: rr.Arrows3D.columns(origins=vec, vectors=vec)}[kind]()
            chunk = Chunk.from_columns("template", [rr.TimeColumn("tick", sequence=[0])], columns)
            cls._templates[kind] = [f for f in chunk.to_record_batch().schema
                                    if f.metadata.get(b"rerun:kind") == b"data"]
        return cls._templates[kind]


def _scalar_column(field: pa.Field, values: np.ndarray) -> pa.Array:
    n = len(values)
    return pa.ListArray.from_arrays(pa.array(np.arange(n + 1, dtype=np.int32)),
                                    pa.array(values, pa.float64()), type=field.type)


def _vector_column(field: pa.Field, values: np.ndarray) -> pa.Array:
    n, w = values.shape
    inner = pa.FixedSizeListArray.from_arrays(
        pa.array(np.ascontiguousarray(values, dtype=np.float32).ravel()), type=field.type.value_type)
    return pa.ListArray.from_arrays(pa.array(np.arange(n + 1, dtype=np.int32)), inner, type=field.type)


class RerunSink(Telemetry):
    """Stream a run to Rerun. Destinations (any combination): ``save`` an .rrd file,
    ``connect`` to a running viewer (URL or host:port), ``spawn`` a new viewer, ``serve``
    from a gRPC server hosted here on that port (chamfer/serve.py adds the web viewer and
    keeps it up after the run: ``close`` then leaves the stream open for it). ``rate``:
    samples per simulated second; ``batch``: the samples a send holds at least (default by
    destination, see the module's docstring); ``live``: batch as for a viewer watching
    (default: if one may be); ``clock``: the wall clock."""

    def __init__(self, *, save: str | Path | None = None, connect: str | None = None,
                 spawn: bool = False, rate: float = 100.0, batch: int | None = None,
                 event_log: str | Path | None = None, show_collision: bool = False,
                 serve: int | None = None, live: bool | None = None,
                 clock: Callable[[], float] = time.time):
        if rate <= 0:
            raise ValueError(f"view rate must be positive, got {rate}")
        self.save, self.connect, self.spawn, self.serve = save, connect, spawn, serve
        self.server_uri: str | None = None
        self.period = 1.0 / rate
        if live is None:
            live = bool(connect or spawn or serve is not None)
        if batch is None:  # live: a viewer waits for every batch; a file only: nobody does
            batch = LIVE_BATCH if live else FILE_BATCH
        self.batch = max(1, int(batch))           # samples a batch holds at least
        self._rows = max(self.batch, FILE_BATCH) if live else self.batch   # and at most
        self.min_wait = LIVE_PERIOD if live else 0.0   # s (wall) from its first sample
        self.clock = clock   # the wall clock (the recording's wall_time timeline)
        self.event_log = event_log
        self.show_collision = show_collision  # also the convex pieces MuJoCo collides
        self.enabled = False
        self.error: str | None = None
        self.stopped_at: float | None = None  # simulated time of the failure, if in the run
        self.rec: rr.RecordingStream | None = None
        self._pending: deque = deque()

    # ------------------------------------------------------------------ hooks
    def open(self, info, sim=None) -> None:
        try:
            self._open(info, sim)
            self.enabled = True
        except Exception as e:  # noqa: BLE001 - any failure of the viewer side
            self._fail(e)

    def start(self, t) -> None:
        """The loop begins: the first sample, the moving bodies' poses with it, and the
        task as it starts (its variables measured on the robot included; logged on the
        first tick, as the events are: see ``_later``)."""
        if not self.enabled:
            return
        try:
            variables = {k: self._env[k] for k in self.info.variables}   # as they start
            self._pending.append(lambda: self._log_task(self.info, variables))
            self._sample(t, self._env)
            self._next = t + self.period
        except Exception as e:  # noqa: BLE001
            self._fail(e, t)

    def state(self, t, leaf) -> None:
        if not self.enabled:
            return
        try:
            lanes = self._lanes(leaf)
            self._later(t, STATE, lambda: (rr.StateChange(state=lanes),))
        except Exception as e:  # noqa: BLE001
            self._fail(e, t)

    def tick(self, t, signals, behaviour, state):
        if not self.enabled:
            return
        try:
            self._k += 1
            self._ahead = 1  # from now on events and states arrive inside the next tick
            if self._pending:
                self._pending.popleft()()
            if t + 1e-9 < self._next:
                return
            self._next = max(self._next + self.period, t + 0.5 * self.period)
            self._sample(t, signals)
        except Exception as e:  # noqa: BLE001
            self._fail(e, t)

    def event(self, ev) -> None:
        if not self.enabled:
            return
        try:
            r = event_record(ev)
            text, level, record = _event_text(r), _event_level(r), dumps(r)
            fz, z = self._env["fz"], self._env["z"]   # the signal set of this very tick
            self._later(ev.t, EVENTS, lambda: (rr.TextLog(text, level=level), rr.AnyValues(event=record)))
            self._later(ev.t, series_path("events", "fz"), lambda: (rr.Scalars(fz),))
            self._later(ev.t, series_path("events", "z"), lambda: (rr.Scalars(z),))
        except Exception as e:  # noqa: BLE001
            self._fail(e, ev.t)

    def close(self) -> None:
        if self.rec is None:
            return
        try:
            if self.enabled:
                while self._pending:
                    self._pending.popleft()()
                if self._n:
                    self._flush()
                    while self._pending:
                        self._pending.popleft()()
        except Exception as e:  # noqa: BLE001
            self._fail(e)
        try:
            # A viewer that went away must not hang the end of a run: bounded flush.
            self.rec.flush(timeout_sec=5.0)
            if self.serve is None:  # a served stream stays up for its late viewers
                self.rec.disconnect()
        except Exception as e:  # noqa: BLE001
            self._fail(e)
        self.enabled = False

    # ------------------------------------------------------------ internals
    def _fail(self, e: Exception, t: float | None = None) -> None:
        """``t``: the simulated time of the hook that failed (None: at the start or close)."""
        if self.error is None:
            self.error = f"{type(e).__name__}: {e}"
            self.stopped_at = t
            when = "" if t is None else f" at t = {t:.3f} s"
            print(f"chamfer: rerun logging stopped{when} ({self.error}); the run and its event "
                  "log go on", file=sys.stderr)
        self.enabled = False
        self._pending.clear()

    def _open(self, info, sim) -> None:
        self.info = info
        axes = tuple(info.axes)
        self.axes = axes
        depth = max(p.count(SEPARATOR) + 1 for p in info.states)
        # the camera on the task frame, wide enough for the part's approach from its start
        bp = blueprint(axes, depth, task_eye(info.frame_origin, max(0.12, 3 * abs((info.start or {}).get("z", 0.0)))))
        rec = rr.RecordingStream(APP_ID, recording_id=uuid.uuid4())
        self.rec = rec
        sinks = []
        if self.spawn:
            if not display_available():
                raise RuntimeError("no display for a viewer (DISPLAY and WAYLAND_DISPLAY unset)")
            rr.spawn(connect=False, hide_welcome_screen=True)
            sinks.append(rr.GrpcSink())
        if self.connect:
            url = grpc_url(self.connect)
            if viewer_reachable(url):
                sinks.append(rr.GrpcSink(url))
            elif not self.save:
                raise RuntimeError(f"no Rerun viewer at {url}")
            else:  # still record: the file is the part that does not need the viewer
                print(f"chamfer: no Rerun viewer at {url}; recording to {self.save} only",
                      file=sys.stderr)
        if self.save:
            Path(self.save).parent.mkdir(parents=True, exist_ok=True)
            sinks.append(rr.FileSink(str(self.save)))
        if self.serve is not None:
            server = rr.GrpcServerSink(port=self.serve)
            self.server_uri = server.uri
            sinks.append(server)
        if not sinks:
            raise ValueError("RerunSink needs at least one of save, connect, spawn, serve")
        rec.set_sinks(*sinks, default_blueprint=bp)
        rec.send_recording_name(f"{info.task} seed {info.seed}")

        # the simulated world, when there is one (on hardware: no scene, no body poses)
        self._m, self._d = (sim.mj_model, sim.mj_data) if sim is not None else (None, None)
        self._moving = moving_bodies(self._m) if sim is not None else []
        names = body_names(self._m) if sim is not None else []
        self._body_paths = [body_path(names, b) for b in self._moving]
        self._env = info.signals
        self._model = info.model_pose

        self._depth = depth
        self._k = 0
        self._ahead = 0
        if sim is not None:  # static geometry; the moving bodies' poses come with the samples
            log_scene(rec, self._m, self._d, show_collision=self.show_collision)
        self._log_styles()

        # Preallocated rows: one sample is a handful of float copies.
        self._sig_keys = list(WRENCH) + list(axes) + [attractor_name(a) for a in axes]
        self._get_sig = itemgetter(*self._sig_keys)  # one C call instead of a comprehension
        # MuJoCo's arrays are views of mjData's buffers, fixed for its life: a sample
        # copies every body's pose whole (~1 µs) and the moving ones are picked per batch
        # (picking them per sample, a fancy index, cost 15-20 µs).
        self._xpos_live, self._xquat_live = (self._d.xpos, self._d.xquat) if sim is not None else (None, None)
        n, nb = self._rows, (self._m.nbody if sim is not None else 0)
        self._t = np.zeros(n)
        self._tick = np.zeros(n, dtype=np.int64)
        self._wall = np.zeros(n)
        self._sig = np.zeros((n, len(self._sig_keys)))
        self._xpos = np.zeros((n, nb, 3))
        self._xquat = np.zeros((n, nb, 4))
        self._mpose = np.zeros((n, len(axes)))
        self._n = 0
        self._next = 0.0
        self._xyz = [axes.index(a) if a in axes else None for a in ("x", "y", "z")]
        self._build_streams(axes)

    def _build_streams(self, axes):
        self._sig_streams = [_Stream(series_path(group, name), "scalars")
                             for group, name in _signal_series(axes)]
        self._body_streams = [_Stream(p, "pose") for p in self._body_paths]
        self._att_stream = _Stream("world/task_frame/attractor", "points")
        self._model_stream = _Stream("world/task_frame/model", "points")
        self._arrow_stream = _Stream("world/task_frame/wrench", "arrows")

    def _log_task(self, info, variables: dict) -> None:
        text = ""
        try:
            text = Path(info.path).read_text(encoding="utf-8")
        except (OSError, TypeError):
            pass
        params = {k: float(v) for k, v in info.scene_params.items()}
        # as they start (a variable may be measured on the robot, {robot: ...}); booleans,
        # strings and lists too (the memory of layers seen, §5.6)
        variables = {k: v if isinstance(v, (bool, str, tuple, list)) else float(v)
                     for k, v in variables.items()}
        md = [f"# {info.task}", "",
              f"- file: `{info.path}`", f"- seed: {info.seed}",
              f"- controller: {info.controller}", f"- fixture: {info.fixture}",
              f"- scene parameters (SI): {json.dumps(params)}",
              f"- variables (SI): {json.dumps(variables)}"]
        if self.event_log:
            md.append(f"- event log: `{self.event_log}`")
        if text:
            md += ["", "```yaml", text.rstrip(), "```"]
        self.rec.log("task", rr.TextDocument("\n".join(md), media_type=rr.MediaType.MARKDOWN),
                     rr.AnyValues(name=info.task, file=str(info.path), seed=int(info.seed),
                                  controller=info.controller, params=json.dumps(params),
                                  event_log=str(self.event_log or "")),
                     static=True)

    def _log_styles(self) -> None:
        # A series' line needs no style of its own: the viewer names it after its entity's
        # last part (fx, z, ...) as we would, and a style is one more entity to log.
        rec = self.rec
        for name in ("fz", "z"):
            rec.log(series_path("events", name),
                    rr.SeriesPoints(names="event", markers="diamond", marker_sizes=6.0,
                                    colors=[(230, 60, 60)]), static=True)
        rec.log("world/task_frame", rr.Transform3D(
            translation=self.info.frame_origin,
            rotation_axis_angle=rr.RotationAxisAngle(axis=[0, 0, 1], radians=float(self.info.frame_yaw))),
            static=True)
        rec.log("world/task_frame/attractor", rr.Points3D.from_fields(
            colors=[(255, 140, 0)], radii=[0.004], labels=["attractor"]), static=True)
        rec.log("world/task_frame/model", rr.Points3D.from_fields(
            colors=[(0, 190, 230)], radii=[0.003], labels=["NAC model"]), static=True)
        rec.log("world/task_frame/wrench", rr.Arrows3D.from_fields(colors=[(220, 30, 30)]), static=True)
        rec.log(STATE, rr.StateConfiguration(values=list(self.info.states)), static=True)

    def _lanes(self, state) -> list[str]:
        """The state path as the timeline's lanes, one per nesting level."""
        parts = (state or "").split(SEPARATOR)
        return [SEPARATOR.join(parts[: i + 1]) if i < len(parts) and state else ""
                for i in range(self._depth)]

    def _later(self, t, entity, parts: Callable[[], tuple]) -> None:
        """Log ``parts()`` on ``entity`` at this moment's times (simulated ``t``, the tick,
        the wall clock), on a later tick: one log call a tick. An event's three logs and a
        state change cost 1-2 ms together, more than a 1 kHz tick's whole budget on a real
        robot (measured over the AdeptOne's servo link, where a late tick is a missed
        command)."""
        k, wall = self._k + self._ahead, self.clock()   # events arrive inside a tick, before its tick()

        def log():
            self._set_time(t, k, wall)
            self.rec.log(entity, *parts())

        self._pending.append(log)

    def _set_time(self, t, k, wall: float | None = None) -> None:
        self.rec.set_time("sim_time", duration=t)
        self.rec.set_time("tick", sequence=k)
        self.rec.set_time("wall_time", timestamp=self.clock() if wall is None else wall)

    def _sample(self, t, signals) -> None:
        i = self._n
        self._t[i] = t
        self._tick[i] = self._k
        self._wall[i] = wall = self.clock()
        self._sig[i] = self._get_sig(signals)
        if self._d is not None:
            self._xpos[i] = self._xpos_live
            self._xquat[i] = self._xquat_live
        if self._model is not None:
            self._mpose[i] = self._model()
        self._n = n = i + 1
        if n >= self.batch and (n == self._rows or wall - self._wall[0] >= self.min_wait):
            self._flush()

    def _flush(self) -> None:
        """Queue the buffered rows as record batches (signals, moving bodies if any,
        markers), one sent per tick."""
        n = self._n
        self._n = 0
        if self._pending:  # a flush still being sent (batch < 3), an event: finish them first
            while self._pending:
                self._pending.popleft()()
        index = [pa.array((self._t[:n] * _NS).astype(np.int64), pa.duration("ns")),
                 pa.array(self._tick[:n].copy()),
                 pa.array((self._wall[:n] * _NS).astype(np.int64), pa.timestamp("ns"))]
        sig = self._sig[:n].copy()
        xpos, xquat = self._xpos[:n, self._moving], xyzw(self._xquat[:n, self._moving])
        mpose = self._mpose[:n].copy() if self._model is not None else None
        self._pending.append(lambda: self._send(index, self._signal_columns(sig)))
        if self._body_streams:  # none on hardware (no simulated world), and Rerun refuses an empty batch
            self._pending.append(lambda: self._send(index, self._body_columns(xpos, xquat)))
        self._pending.append(lambda: self._send(index, self._marker_columns(sig, mpose)))

    def _send(self, index, columns) -> None:
        fields = [pa.field(name, a.type, metadata=_INDEX_META[name])
                  for name, a in zip(TIMELINES, index)]
        fields += [f for f, _ in columns]
        batch = pa.RecordBatch.from_arrays(index + [a for _, a in columns], schema=pa.schema(fields))
        rr.send_record_batch(batch, recording=self.rec)

    def _signal_columns(self, sig):
        return [(s.fields[0], _scalar_column(s.fields[0], sig[:, j]))
                for j, s in enumerate(self._sig_streams)]

    def _body_columns(self, xpos, xquat):
        cols = []
        for j, s in enumerate(self._body_streams):
            for f in s.fields:
                v = xpos[:, j] if f.name.endswith("translation") else xquat[:, j]
                cols.append((f, _vector_column(f, v)))
        return cols

    def _marker_columns(self, sig, mpose):
        na = len(self.axes)
        pose = sig[:, 6:6 + na]
        att = sig[:, 6 + na:6 + 2 * na]
        cols = []
        f = self._att_stream.fields[0]
        cols.append((f, _vector_column(f, self._xyz_of(att))))
        if mpose is not None:
            f = self._model_stream.fields[0]
            cols.append((f, _vector_column(f, self._xyz_of(mpose))))
        for f in self._arrow_stream.fields:
            v = self._xyz_of(pose) if f.name.endswith("origins") else sig[:, 0:3] * WRENCH_SCALE
            cols.append((f, _vector_column(f, v)))
        return cols

    def _xyz_of(self, pose):
        out = np.zeros((len(pose), 3))
        for j, i in enumerate(self._xyz):
            if i is not None:
                out[:, j] = pose[:, i]
        return out


def _signal_series(axes):
    """(group, name) of every time series, in the order of the sampled row."""
    return ([("force", n) for n in WRENCH[:3]] + [("torque", n) for n in WRENCH[3:]]
            + [("position", a) for a in axes] + [("attractor", attractor_name(a)) for a in axes])


def _event_level(r: dict) -> str:
    if r.get("reason") is not None:
        return rr.TextLogLevel.ERROR   # the safety supervisor stopped the run
    if r.get("to") == "fault":
        return rr.TextLogLevel.WARN    # the program itself gave up
    return rr.TextLogLevel.INFO


def _event_text(r: dict) -> str:
    vals = "  ".join(f"{k}={v:.4g}" for k, v in r["values"].items())
    text = f"{r['name']}: {r['from']} → {r['to']}   {vals}"
    if r.get("reason"):
        text = f"{r['name']}: {r['reason']} ({r['from']} → {r['to']})   {vals}"
    return text
