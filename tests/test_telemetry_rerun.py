"""The Rerun sink, checked by reading the recording back with Rerun's own reader
(``rerun.chunk.RrdReader``): the entities, the scene against the MuJoCo model, the events
against the executor and the plain event log, the state timeline against the run, the
decimated series and markers against a per-tick probe of the same run; and that a failing
viewer side neither stops the run nor loses the event log."""

import json
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest

from chamfer import cli
from chamfer.automata import load_task
from chamfer.run import Run
from chamfer.telemetry import EventLogSink, Fanout, Telemetry

ROOT = Path(__file__).parent.parent
TASK = ROOT / "tasks" / "peg_in_hole.yaml"


@pytest.fixture(scope="module", autouse=True)
def _rerun():
    """rerun (and the sink and scene that import it) imported when these tests run, not
    when a worker collects them: about half a second of CPU the other worker is spared."""
    global rr, RrdReader, WRENCH_SCALE, RerunSink, grpc_url, VISIBLE_GROUPS, LIVE_BATCH, FILE_BATCH, LIVE_PERIOD
    import rerun as rr
    from rerun.chunk import RrdReader

    from chamfer.rerun_scene import VISIBLE_GROUPS
    from chamfer.rerun_sink import FILE_BATCH, LIVE_BATCH, LIVE_PERIOD, WRENCH_SCALE, RerunSink, grpc_url


class Probe(Telemetry):
    """Keeps, for every tick, what the recording should show at that tick."""

    def open(self, info, sim=None):
        self.info, self.sim, self.rows = info, sim, {}
        self.peg = mujoco.mj_name2id(sim.mj_model, mujoco.mjtObj.mjOBJ_BODY, "peg")
        self.k = 0

    def start(self, t):
        self._row(t, self.info.signals, None)   # tick 0: the loop begins

    def tick(self, t, signals, behaviour, state):
        self.k += 1
        self._row(t, signals, state)

    def _row(self, t, signals, state):
        mp = self.info.model_pose() if self.info.model_pose else None
        self.rows[self.k] = dict(signals, state=state, t=t,
                                 peg=self.sim.mj_data.xpos[self.peg].copy(),
                                 model=None if mp is None else np.array(mp))


def on_the_grid(rows, period):
    """Samples from the start (tick 0) every ``period`` s of simulated time, none missing
    (the loop's first tick, tick 1, runs at the start's time: the second sample is tick
    1 + period / dt)."""
    ticks, times = [k for k, _, _ in rows], [t for _, t, _ in rows]
    return (ticks[0] == 0 and np.all(np.diff(ticks[1:]) == round(period / 1e-3))
            and np.allclose(np.diff(times), period, rtol=0, atol=2e-9))


def record(tmp_path, *, rate=100.0, seed=1, max_time=None, batch=None):
    rrd, log = tmp_path / "run.rrd", tmp_path / "run.events.jsonl"
    sink = RerunSink(save=rrd, rate=rate, event_log=log, batch=batch)
    probe = Probe()
    run = Run(load_task(TASK), seed=seed, max_time=max_time,
              telemetry=Fanout(EventLogSink(log), sink, probe))
    result = run.execute()
    return run, result, sink, probe, rrd, log


class Recording:
    """Rows of an .rrd, by entity and component, as plain Python values."""

    def __init__(self, path):
        self.reader = RrdReader(path)
        self.chunks = self.reader.stream().to_chunks()
        self.entities = {c.entity_path for c in self.chunks}

    def rows(self, entity, component):
        """[(tick or None, sim_time s or None, value)] sorted by tick; static rows first."""
        out = []
        for c in self.chunks:
            if c.entity_path != entity:
                continue
            rb = c.to_record_batch()
            if component not in rb.schema.names:
                continue
            vals = rb.column(component).to_pylist()
            ticks = rb.column("tick").to_pylist() if "tick" in rb.schema.names else [None] * len(vals)
            times = (rb.column("sim_time").cast("int64").to_pylist()
                     if "sim_time" in rb.schema.names else [None] * len(vals))
            out += [(k, None if t is None else t / 1e9, v) for k, t, v in zip(ticks, times, vals)]
        return sorted(out, key=lambda r: -1 if r[0] is None else r[0])

    def instances(self, entity):
        """How many shapes an entity draws: the length of its sizes (radii, half sizes)
        column, 1 for a mesh."""
        for c in self.chunks:
            if c.entity_path == entity:
                names = c.to_record_batch().schema.names
                if any(n.startswith("Mesh3D:") for n in names):
                    return 1
                for n in names:
                    if n.endswith((":half_sizes", ":radii")):
                        return len(self.rows(entity, n)[0][2])
        raise KeyError(entity)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    # seed 6: the shortest nominal run (3.5 s simulated; seed 1 8.4 s), through all four
    # states, its search long enough for the attractor and the NAC model to part
    run, result, sink, probe, rrd, log = record(tmp_path_factory.mktemp("rerun"), seed=6)
    assert sink.error is None
    return run, result, probe, Recording(rrd), log


def test_expected_entities(recorded):
    run, _, _, rec, _ = recorded
    m = run.robot.mj_model
    expected = {"/task", "/events", "/automaton/state", "/world", "/world/floor",
                "/world/peg", "/world/peg/cylinders", "/world/link1", "/world/link2", "/world/quill",
                "/world/fixture", "/world/task_frame/attractor", "/world/task_frame/model",
                "/world/task_frame/wrench", "/signals/events/fz", "/signals/events/z"}
    expected.add("/world/fixture/plate_mesh")  # the display mesh, not the collision boxes
    expected |= {f"/signals/{g}/{n}" for g, names in
                 [("force", "fx fy fz"), ("torque", "tx ty tz"), ("position", "x y z rz"),
                  ("attractor", "ax ay az arz")] for n in names.split()}
    assert expected <= rec.entities, sorted(expected - rec.entities)
    assert rec.reader.blueprints(), "no default blueprint in the file"
    shapes = [e for e in rec.entities if e.count("/") == 3 and e.startswith("/world/")
              and not e.startswith("/world/task_frame")]
    drawn = sum(rec.instances(e) for e in shapes)
    visible = [g for g in range(m.ngeom) if m.geom_group[g] in VISIBLE_GROUPS and m.geom_rgba[g][3] > 0]
    assert drawn + 1 == len(visible) < m.ngeom  # the floor sits directly under world
    assert len(shapes) < drawn  # a body's boxes are one entity: link1's, the fixture's
    assert "/world/fixture/plate_0" not in rec.entities  # collision boxes stay hidden


def test_scene_matches_the_model(recorded):
    run, _, _, rec, _ = recorded
    m, d = run.robot.mj_model, run.robot.mj_data
    peg = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "peg")
    (_, _, radii), = rec.rows("/world/peg/cylinders", "Cylinders3D:radii")
    (_, _, lengths), = rec.rows("/world/peg/cylinders", "Cylinders3D:lengths")
    (_, _, colors), = rec.rows("/world/peg/cylinders", "Cylinders3D:colors")
    (_, _, centers), = rec.rows("/world/peg/cylinders", "Cylinders3D:centers")
    (_, _, labels), = rec.rows("/world/peg/cylinders", "Cylinders3D:labels")
    assert radii[0] == pytest.approx(m.geom_size[peg][0], rel=1e-6)
    assert lengths[0] == pytest.approx(2 * m.geom_size[peg][1], rel=1e-6)
    assert centers[0] == pytest.approx(m.geom_pos[peg], abs=1e-6) and labels == ["peg"]
    r, g, b, a = (np.round(m.geom_rgba[peg] * 255)).astype(int)
    assert colors[0] == (int(r) << 24) | (int(g) << 16) | (int(b) << 8) | int(a)  # RGBA packed

    plate = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "plate_mesh")
    (_, _, verts), = rec.rows("/world/fixture/plate_mesh", "Mesh3D:vertex_positions")
    (_, _, pos), = rec.rows("/world/fixture/plate_mesh", "Transform3D:translation")
    mesh = m.geom_dataid[plate]
    va, vn = m.mesh_vertadr[mesh], m.mesh_vertnum[mesh]
    assert np.asarray(verts).reshape(-1, 3) == pytest.approx(m.mesh_vert[va:va + vn], abs=1e-7)
    assert pos[0] == pytest.approx(m.geom_pos[plate], abs=1e-6)
    # The fixture does not move: its pose is logged once, static, where MuJoCo has it.
    fixture = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "fixture")
    rows = rec.rows("/world/fixture", "Transform3D:translation")
    assert [k for k, _, _ in rows] == [None]
    assert rows[0][2][0] == pytest.approx(d.xpos[fixture], abs=1e-6)


def test_task_is_described(recorded):
    run, _, _, rec, log = recorded
    (_, _, (text,)), = rec.rows("/task", "TextDocument:text")
    assert run.task.name in text and str(run.task.path) in text
    assert "hole_diameter" in text and str(log) in text


def test_events_equal_the_executor_and_the_event_log(recorded):
    run, _, _, rec, log = recorded
    rows = rec.rows("/events", "event")
    got = [json.loads(v[0]) for _, _, v in rows]
    ex = run.executor.events
    assert len(ex) >= 3  # contact, force_dropped, inserted at least
    assert [(e["name"], e["from"], e["to"]) for e in got] == [(e.name, e.source, e.dest) for e in ex]
    for e, r, (k, t, _) in zip(ex, got, rows):
        assert r["t"] == e.t and t == pytest.approx(e.t, abs=1e-9)
        assert r["values"] == pytest.approx({k2: float(v) for k2, v in e.values.items()})
    plain = [json.loads(line) for line in log.read_text().splitlines()]
    plain = [p for p in plain if p["kind"] == "event"]
    assert plain == [{k: v for k, v in r.items() if k != "reason"} for r in got]
    texts = rec.rows("/events", "TextLog:text")
    assert all(e.name in v[0] and e.dest in v[0] for e, (_, _, v) in zip(ex, texts))


def test_state_timeline_matches_the_run(recorded):
    run, result, probe, rec, _ = recorded
    rows = rec.rows("/automaton/state", "StateChange:state")
    states = [v[0] for _, _, v in rows]
    assert states == result.visited == ["approach", "search", "insert", "accept"]
    assert rows[0][:2] == (0, 0.0)
    for (k, t, v), e in zip(rows[1:], run.executor.events):
        assert t == pytest.approx(e.t, abs=1e-9)
        assert probe.rows[k]["state"] == v[0] and probe.rows[k - 1]["state"] != v[0]


def test_series_are_decimated_samples_of_the_ticks(recorded):
    run, result, probe, rec, _ = recorded
    fz = rec.rows("/signals/force/fz", "Scalars:scalars")
    z = rec.rows("/signals/position/z", "Scalars:scalars")
    # 100 Hz on a 1 kHz loop: one row every 10 ticks, none lost between batches.
    assert len(fz) == pytest.approx(result.sim_time * 100, abs=2)
    assert on_the_grid(fz, 0.01)
    for k, t, v in fz:
        assert t == pytest.approx(probe.rows[k]["t"], abs=1e-9) and v == [probe.rows[k]["fz"]]
    assert [v for _, _, v in z] == [[probe.rows[k]["z"]] for k, _, _ in z]
    assert max(abs(v[0]) for _, _, v in fz) > 8  # the contact is in the data, not zeros
    # The wall clock is a third timeline, on the batched series and the events alike.
    for entity in ("/signals/force/fz", "/events", "/automaton/state"):
        chunks = [c for c in rec.chunks if c.entity_path == entity]
        assert all("wall_time" in c.timeline_names for c in chunks if not c.is_static), entity
    walls = [w for c in rec.chunks if c.entity_path == "/signals/force/fz" and not c.is_static
             for w in c.to_record_batch().column("wall_time").cast("int64").to_pylist()]
    assert walls == sorted(walls) and 0 < (walls[-1] - walls[0]) / 1e9 < result.wall_time


def test_markers_bodies_and_wrench_arrow(recorded):
    run, _, probe, rec, _ = recorded
    att = rec.rows("/world/task_frame/attractor", "Points3D:positions")
    model = rec.rows("/world/task_frame/model", "Points3D:positions")
    arrows = rec.rows("/world/task_frame/wrench", "Arrows3D:vectors")
    origins = rec.rows("/world/task_frame/wrench", "Arrows3D:origins")
    # one row per sample, the first at the start (tick 0): the peg's first pose with it
    peg = rec.rows("/world/peg", "Transform3D:translation")
    assert len(att) == len(model) == len(arrows) == len(peg) > 100 and peg[0][0] == 0
    for (k, _, a), (_, _, mo), (_, _, w), (_, _, o), (_, _, p) in zip(att, model, arrows, origins, peg):
        row = probe.rows[k]
        assert a[0] == pytest.approx([row["ax"], row["ay"], row["az"]], abs=1e-6)
        assert mo[0] == pytest.approx(row["model"][:3], abs=1e-6)
        assert w[0] == pytest.approx(np.array([row["fx"], row["fy"], row["fz"]]) * WRENCH_SCALE, abs=1e-6)
        assert o[0] == pytest.approx([row["x"], row["y"], row["z"]], abs=1e-6)
        assert p[0] == pytest.approx(row["peg"], abs=1e-6)
    # The attractor and the NAC model are different markers: they part during the search.
    assert max(np.linalg.norm(np.subtract(a[0], mo[0])) for (_, _, a), (_, _, mo) in zip(att, model)) > 1e-3


def test_view_rate_is_configurable(tmp_path):
    _, result, sink, _, rrd, _ = record(tmp_path, rate=20.0, max_time=1.0)
    rows = Recording(rrd).rows("/signals/force/fz", "Scalars:scalars")
    assert sink.error is None
    assert len(rows) == pytest.approx(result.sim_time * 20, abs=1)
    assert on_the_grid(rows, 0.05)


def test_a_failing_recorder_stops_logging_not_the_run(tmp_path, monkeypatch, capsys):
    def broken(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(rr, "send_record_batch", broken)
    # to the search (contact made): the run goes on to its time limit, events logged; a
    # viewer's batch size, so the first send fails half a second in, not at close
    run, result, sink, _, _, log = record(tmp_path, max_time=4.0, batch=LIVE_BATCH)
    assert result.outcome == "timeout" and result.sim_time == pytest.approx(4.0, abs=2e-3)
    assert run.executor.events
    assert sink.error == "OSError: disk full" and not sink.enabled
    assert sink.stopped_at == pytest.approx(0.5, abs=0.02)  # the first batch, not the close
    assert f"rerun logging stopped at t = {sink.stopped_at:.3f} s" in capsys.readouterr().err
    plain = [json.loads(x) for x in log.read_text().splitlines()]
    assert [p["name"] for p in plain if p["kind"] == "event"] == [e.name for e in run.executor.events]


def test_a_recorder_that_cannot_open_leaves_the_run_alone(tmp_path):
    (tmp_path / "file").write_text("not a folder")
    log = tmp_path / "ev.jsonl"
    sink = RerunSink(save=tmp_path / "file" / "run.rrd")
    run = Run(load_task(TASK), seed=1, max_time=4.0, telemetry=Fanout(EventLogSink(log), sink))
    result = run.execute()
    assert result.outcome == "timeout" and result.sim_time == pytest.approx(4.0, abs=2e-3)
    assert sink.error is not None and run.executor.events
    assert len([x for x in log.read_text().splitlines() if '"event"' in x]) == len(run.executor.events)


def test_connect_to_no_viewer_gives_up_at_once(tmp_path):
    sink = RerunSink(connect="127.0.0.1:9")  # the discard port: nothing listens
    run = Run(load_task(TASK), seed=1, max_time=0.2, telemetry=sink)
    result = run.execute()
    assert result.ticks >= 200 and "no Rerun viewer" in sink.error


def test_batch_size_follows_the_destination(tmp_path):
    """A live viewer gets a batch every half second; a file alone, fewer and larger ones."""
    assert RerunSink(save=tmp_path / "r.rrd").batch == FILE_BATCH > LIVE_BATCH
    for live in ({"connect": "127.0.0.1:9"}, {"spawn": True}, {"serve": 9000}):
        assert RerunSink(save=tmp_path / "r.rrd", **live).batch == LIVE_BATCH, live
        assert RerunSink(**live).batch == LIVE_BATCH, live
    assert RerunSink(save=tmp_path / "r.rrd", batch=7).batch == 7
    assert RerunSink(save=tmp_path / "r.rrd", live=True).batch == LIVE_BATCH
    # a file-only run shorter than a batch: everything sent at close, nothing lost
    _, result, sink, probe, rrd, _ = record(tmp_path, max_time=1.5)
    assert sink.error is None and result.sim_time * 100 < FILE_BATCH
    rows = Recording(rrd).rows("/signals/force/fz", "Scalars:scalars")
    assert on_the_grid(rows, 0.01) and rows[-1][0] > max(probe.rows) - 10
    assert len(rows) == pytest.approx(result.sim_time * 100, abs=1)


@pytest.mark.parametrize("step, rows", [
    (0.01, (50, 50)),       # real time, 100 Hz: LIVE_BATCH's 50 samples are half a second
    (0.0005, (150, 202)),   # twenty times faster: LIVE_PERIOD's 0.1 s of wall clock
])
def test_a_live_viewer_gets_a_batch_once_it_is_both_long_and_old(tmp_path, monkeypatch, capsys, step, rows):
    """On hardware a live viewer's batch is LIVE_BATCH samples; in a fast simulation it
    waits for LIVE_PERIOD of wall time (read from a fake clock stepping ``step`` a call)."""
    assert (LIVE_BATCH, LIVE_PERIOD) == (50, 0.1)   # what the expected rows assume
    sent = []
    real = rr.send_record_batch

    def counted(batch, **kw):
        if any(n.endswith("Scalars:scalars") for n in batch.schema.names):
            sent.append(batch.num_rows)
        return real(batch, **kw)

    monkeypatch.setattr(rr, "send_record_batch", counted)
    now = [1.0e9]

    def clock():
        now[0] += step
        return now[0]

    # a viewer address nobody listens on: the file is recorded, batched as for the viewer
    sink = RerunSink(save=tmp_path / "r.rrd", connect="127.0.0.1:9", clock=clock)
    run = Run(load_task(TASK), seed=1, max_time=3.0, telemetry=sink)
    run.execute()
    assert sink.error is None and "recording to" in capsys.readouterr().err
    assert RerunSink(save=tmp_path / "r.rrd", live=True).min_wait == LIVE_PERIOD
    low, high = rows
    assert len(sent) >= 2 and all(low <= n <= high for n in sent[:-1]), sent   # the last: at close
    assert sum(sent) == pytest.approx(300, abs=2)


def test_sinks_open_before_the_loop_s_clock_and_the_robot_s_first_reading(monkeypatch):
    """A sink's set-up (a recording's layout and scene) must not sit between the robot's
    first reading and its first command, nor count in the run's wall time."""
    heard = []

    class Order(Telemetry):
        def open(self, info, sim=None):
            heard.append(("open", time.perf_counter()))
            time.sleep(0.2)   # a slow set-up

        def start(self, t):
            heard.append(("start", t))

        def tick(self, t, signals, behaviour, state):
            if heard[-1][0] != "tick":
                heard.append(("tick", t))

    run = Run(load_task(TASK), seed=1, max_time=0.05, telemetry=Order())
    read, write = run.robot.read, run.robot.write
    monkeypatch.setattr(run.robot, "read", lambda: heard.append(("read", None)) or read())
    monkeypatch.setattr(run.robot, "write", lambda *a: heard.append(("write", None)) or write(*a))
    result = run.execute()
    kinds = [k for k, _ in heard]
    assert kinds[:5] == ["open", "read", "start", "read", "write"], kinds[:6]
    assert result.wall_time <= time.perf_counter() - heard[0][1] - 0.2   # the set-up is not in it


def test_the_loop_s_ticks_make_one_log_call_each_at_most(tmp_path, monkeypatch):
    """An event's entry, its two markers and the state change it makes are logged on the
    ticks after it, one each: together they cost 1-2 ms, more than a 1 kHz tick has on a
    real robot's link. Their times are the event's (test_events_equal_..., test_state_...)."""
    calls, closing = [], []
    real = rr.RecordingStream.log

    def counted(self, entity, *parts, **kw):
        calls.append((sink.enabled and not closing, getattr(sink, "_k", -1), entity))
        return real(self, entity, *parts, **kw)

    class Closing(Telemetry):   # after the loop: what is still queued goes out at once
        def end(self, outcome, t, reason):
            closing.append(t)

    monkeypatch.setattr(rr.RecordingStream, "log", counted)
    sink = RerunSink(save=tmp_path / "r.rrd")
    run = Run(load_task(TASK), seed=6, telemetry=Fanout(Closing(), sink))
    result = run.execute()
    assert result.outcome == "accept" and sink.error is None and closing
    in_loop = [(k, e) for on, k, e in calls if on and k > 0]   # the loop's ticks, from the first
    per_tick = {}
    for k, e in in_loop:
        per_tick.setdefault(k, []).append(e)
    assert len(in_loop) >= 3 * (len(run.executor.events) - 1) + len(result.visited) - 1   # the last: at the close
    assert max(len(v) for v in per_tick.values()) == 1, {k: v for k, v in per_tick.items() if len(v) > 1}


def test_on_hardware_the_recording_has_the_signals_and_no_scene(tmp_path, monkeypatch):
    """A real robot has no simulated world (``sim_view()`` is None): no scene, no body
    poses, the series and events as ever."""
    rrd = tmp_path / "hw.rrd"
    sink = RerunSink(save=rrd)
    run = Run(load_task(TASK), seed=1, max_time=1.0, telemetry=sink)
    monkeypatch.setattr(run.robot, "sim_view", lambda: None)
    run.execute()
    assert sink.error is None
    rec = Recording(rrd)
    assert not {e for e in rec.entities if e.startswith("/world/") and not e.startswith("/world/task_frame")}
    assert on_the_grid(rec.rows("/signals/force/fz", "Scalars:scalars"), 0.01)
    assert len(rec.rows("/world/task_frame/wrench", "Arrows3D:vectors")) == pytest.approx(101, abs=1)


def test_grpc_url():
    assert grpc_url("localhost:9877") == "rerun+http://localhost:9877/proxy"
    assert grpc_url("rerun+http://h:1/proxy") == "rerun+http://h:1/proxy"


def test_cli_save_writes_the_event_log_beside_the_recording(tmp_path, capsys):
    rrd = tmp_path / "out" / "run.rrd"
    code = cli.main(["run", str(TASK), "--save", str(rrd), "--max-time", "0.5", "--view-rate", "50"])
    assert code == 1  # timeout: not accepted
    assert rrd.is_file() and (tmp_path / "out" / "run.events.jsonl").is_file()
    assert "recording" in capsys.readouterr().out
    rows = Recording(rrd).rows("/signals/force/fz", "Scalars:scalars")
    assert len(rows) == pytest.approx(25, abs=1)


def test_cli_errors(tmp_path, monkeypatch, capsys):
    assert cli.main(["view", str(tmp_path / "missing.rrd")]) == 2
    assert cli.main(["run", str(TASK), "--save", str(tmp_path / "r.rrd"), "--view-rate", "0"]) == 2
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    assert cli.main(["run", str(TASK), "--viewer", "--log", str(tmp_path / "e.jsonl")]) == 2
    assert "needs a display" in capsys.readouterr().err
    assert not (tmp_path / "e.jsonl").exists()
    (tmp_path / "r.rrd").write_bytes(b"")
    assert cli.main(["view", str(tmp_path / "r.rrd")]) == 2  # no display: one clear line
    assert "needs a display" in capsys.readouterr().err


def test_a_supervisor_fault_is_an_error_entry(tmp_path):
    rrd, log = tmp_path / "f.rrd", tmp_path / "f.events.jsonl"
    run = Run(load_task(TASK), seed=1, telemetry=Fanout(EventLogSink(log), RerunSink(save=rrd)))
    run.safety.limits.max_force = 12.0  # below the 15 N the approach presses with
    result = run.execute()
    assert result.outcome == "fault"
    rec = Recording(rrd)
    levels = [v[0] for _, _, v in rec.rows("/events", "TextLog:level")]
    texts = [v[0] for _, _, v in rec.rows("/events", "TextLog:text")]
    fault = run.executor.events[-1]
    assert fault.reason and levels[-1] == "ERROR" and fault.reason in texts[-1]
    assert set(levels[:-1]) <= {"INFO"}
    assert json.loads(rec.rows("/events", "event")[-1][2][0])["reason"] == fault.reason
    assert [v[0] for _, _, v in rec.rows("/automaton/state", "StateChange:state")][-1] == "fault"


def test_tasks_with_list_and_bool_variables_record(tmp_path):
    """multi_tier keeps `tops: []` and `located: false`: the task description must take
    them (a float() of the list once switched recording off at the start)."""
    from chamfer.automata import load_task as load

    sink = RerunSink(save=tmp_path / "mt.rrd", rate=100.0)
    run = Run(load(TASK.parent / "multi_tier.yaml"), seed=1, max_time=0.3, telemetry=sink)
    run.execute()
    assert sink.error is None
    (_, _, (text,)), = Recording(tmp_path / "mt.rrd").rows("/task", "TextDocument:text")
    assert '"tops": []' in text and '"located": false' in text
    # measured on the robot as the loop begins, after the recording opened: its value
    assert run.executor.env["push_x"] > 50 and f'"push_x": {run.executor.env["push_x"]}' in text


def test_a_body_s_primitives_are_one_entity_each_kind_posed_as_in_the_model(tmp_path):
    """Boxes, cylinders, capsules, spheres and ellipsoids of one body are instances of one
    archetype per kind, each at its geom's pose in the body; a capsule spans the same
    segment as MuJoCo's; meshes stay entities of their own, even one named like a kind."""
    from chamfer.rerun_scene import log_scene

    xml = """<mujoco><asset><mesh name="m" vertex="0 0 0 1 0 0 0 1 0 0 0 1"/></asset>
      <worldbody><body name="part" pos="0.1 0.2 0.3" euler="0 0 30"><freejoint/>
        <geom name="b1" type="box" size="0.01 0.02 0.03" pos="0.01 0 0" euler="10 20 30" rgba="1 0 0 1"/>
        <geom name="b2" type="box" size="0.04 0.05 0.06" pos="0 0.02 0" rgba="0 1 0 1"/>
        <geom name="c" type="cylinder" size="0.01 0.05" pos="0 0 0.1" euler="90 0 0"/>
        <geom name="k" type="capsule" size="0.01 0.04" pos="0.02 0.03 0.04" euler="30 40 50"/>
        <geom name="s" type="sphere" size="0.02" pos="0 0 -0.1"/>
        <geom name="e" type="ellipsoid" size="0.01 0.02 0.03" euler="0 45 0"/>
        <geom name="boxes" type="mesh" mesh="m"/>
      </body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    rrd = tmp_path / "scene.rrd"
    rec = rr.RecordingStream("chamfer-test")
    rec.set_sinks(rr.FileSink(str(rrd)))
    logged = log_scene(rec, m, d)
    rec.flush()
    rec.disconnect()
    assert logged == {"world/part/boxes": 2, "world/part/cylinders": 1, "world/part/capsules": 1,
                      "world/part/ellipsoids": 2, f"world/part/boxes_{m.ngeom - 1}": 1}
    got = Recording(rrd)
    one = lambda e, c: np.asarray(got.rows(e, c)[0][2])  # noqa: E731 - the static row's value
    gid = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n)  # noqa: E731
    q = lambda g: m.geom_quat[g][[1, 2, 3, 0]]  # noqa: E731 - Rerun's x, y, z, w

    assert list(one("/world/part/boxes", "Boxes3D:labels")) == ["b1", "b2"]
    assert one("/world/part/boxes", "Boxes3D:half_sizes") == pytest.approx(
        np.array([m.geom_size[gid("b1")], m.geom_size[gid("b2")]]), abs=1e-7)
    assert one("/world/part/boxes", "Boxes3D:centers") == pytest.approx(
        np.array([m.geom_pos[gid("b1")], m.geom_pos[gid("b2")]]), abs=1e-7)
    assert one("/world/part/boxes", "Boxes3D:quaternions") == pytest.approx(
        np.array([q(gid("b1")), q(gid("b2"))]), abs=1e-6)
    assert list(one("/world/part/boxes", "Boxes3D:colors")) == [0xFF0000FF, 0x00FF00FF]
    assert one("/world/part/ellipsoids", "Ellipsoids3D:half_sizes") == pytest.approx(
        np.array([[0.02] * 3, [0.01, 0.02, 0.03]]), abs=1e-7)
    assert one("/world/part/cylinders", "Cylinders3D:lengths") == pytest.approx(np.array([0.1]), abs=1e-7)

    # Rerun's capsule runs from its translation along its own +z for `length`.
    k = gid("k")
    (start,), (length,) = one("/world/part/capsules", "Capsules3D:translations"), \
        one("/world/part/capsules", "Capsules3D:lengths")
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, m.geom_quat[k])
    axis = rot.reshape(3, 3)[:, 2]
    half = m.geom_size[k][1]
    assert np.asarray(start) == pytest.approx(m.geom_pos[k] - half * axis, abs=1e-6)
    assert np.asarray(start) + length * axis == pytest.approx(m.geom_pos[k] + half * axis, abs=1e-6)
    assert got.rows(f"/world/part/boxes_{m.ngeom - 1}", "Mesh3D:vertex_positions")
