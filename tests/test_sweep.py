"""`chamfer sweep`: deterministic for a seed, same scenes for every controller, statistics."""

import json
import math
from pathlib import Path

from chamfer import sweep

TASK = Path(__file__).parent.parent / "tasks" / "peg_in_hole.yaml"


def test_plan_gives_every_controller_the_same_seeds():
    trials = sweep.plan(TASK, ["nac", "implicit"], 3, 40)
    assert [t.seed for t in trials if t.controller == "nac"] == [40, 41, 42]
    assert [t.seed for t in trials if t.controller == "implicit"] == [40, 41, 42]


def test_summary_counts_successes_and_names_the_failures():
    rows = sweep.summarise([
        {"controller": "nac", "outcome": "accept", "sim_time": 8.0, "peak_force": 14.0, "fault": ""},
        {"controller": "nac", "outcome": "accept", "sim_time": 10.0, "peak_force": 16.0, "fault": ""},
        {"controller": "ifc", "outcome": "fault", "sim_time": 30.0, "peak_force": 15.0, "fault": "",
         "last_event": "done", "last_state": "search"},
        {"controller": "ifc", "outcome": "fault", "sim_time": 3.0, "peak_force": 250.0,
         "fault": "contact force 250.0 N above the limit 200 N", "last_event": "fault", "last_state": "search"},
        {"controller": "ifc", "outcome": "fault", "sim_time": 31.0, "peak_force": 15.0, "fault": "",
         "last_event": "done", "last_state": "search"},
    ])
    nac, ifc = rows
    assert (nac["successes"], nac["trials"]) == (2, 2)
    assert nac["time_mean"] == 9.0 and math.isclose(nac["time_std"], math.sqrt(2))
    assert ifc["successes"] == 0 and math.isnan(ifc["time_mean"])
    assert ifc["common_failure"] == "done in search (2)"
    assert "nac" in sweep.format_table(rows)


def test_a_small_sweep_is_deterministic(tmp_path, monkeypatch):
    from chamfer.scenes import display

    shown, extrude = [], display.extrude
    monkeypatch.setattr(display, "extrude", lambda *a, **k: shown.append(display._SHOWN.get()) or extrude(*a, **k))
    trials = sweep.plan(TASK, ["nac"], 2, 5, max_time=4.0)
    a = sweep.execute(trials, jobs=1, progress=None)
    assert shown and not any(shown)   # a trial's world is built without display meshes
    b = sweep.execute(trials, jobs=1, progress=None)
    strip = lambda rs: [{k: v for k, v in r.items() if k != "wall_time"} for r in rs]
    assert strip(a) == strip(b)
    out = tmp_path / "r.csv"
    sweep.write(a, sweep.summarise(a), out)
    assert out.read_text().splitlines()[0].startswith("controller,trial,seed,outcome")


def test_a_sweep_on_another_robot_reports_the_law_that_robot_ran():
    trials = sweep.plan(TASK, [None], 1, 3, max_time=0.3, robot="kinova")
    assert trials[0].robot == "kinova" and trials[0].controller is None
    (r,) = sweep.execute(trials, jobs=1, progress=None)
    assert r["controller"] == "current_impedance"   # the Kinova's law for a nac task
    assert "current_impedance" in sweep.format_table(sweep.summarise([r])).splitlines()[2]


def test_progress_shows_count_and_successes_on_a_terminal_and_nothing_elsewhere():
    import io

    from rich.console import Console

    from chamfer.progress import Progress

    term = io.StringIO()
    with Progress(4, "trials", console=Console(file=term, force_terminal=True, width=100)) as bar:
        for ok in (True, False, True):
            bar.advance(success=ok)
    assert "3/4" in term.getvalue() and "2 ok" in term.getvalue()
    pipe = io.StringIO()
    with Progress(4, "trials", pipe) as bar:
        bar.advance(success=True)
    assert pipe.getvalue() == "" and (bar.done, bar.successes) == (1, 1)


def test_sweep_plot_draws_a_png(tmp_path):
    from chamfer.plots import plot_sweep

    results = [{"controller": c, "seed": s, "outcome": "accept" if s % 3 else "timeout",
                "sim_time": 5.0 + s / 10} for c in ("nac", "implicit") for s in range(30)]
    plot_sweep(results, tmp_path / "s.png")
    assert (tmp_path / "s.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_json_out_is_never_an_empty_file(tmp_path, monkeypatch):
    # a reader polling --out while the sweep starts (a dashboard, Ctrl-C's test) must find
    # either no file or a whole one: the JSON file is only ever written through a rename
    out, seen = tmp_path / "r.json", []
    dump = sweep.Writer._dump

    def spy(self, rows, results):
        seen.append(out.exists() and out.read_text() == "")
        dump(self, rows, results)

    monkeypatch.setattr(sweep.Writer, "_dump", spy)
    sweep.Writer(out)
    assert seen == [False] and json.loads(out.read_text())["trials"] == []
