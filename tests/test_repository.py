"""Chamfer in a user's own repository: shipped examples by name, `chamfer test`, the
pytest plugin, statistical scenarios (the bound's arithmetic), `chamfer examples`."""

import math
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from chamfer.examples import catalogue, description, resolve, shipped_root, task_files
from chamfer.statistical import RateReport, lower_bound, min_trials

from cli_helpers import chamfer, spawned

ROOT = Path(__file__).parent.parent
TASK = ROOT / "tasks" / "peg_in_hole.yaml"
# seed 16 draws the hole under the start: the peg drops in, a short run
# The spawned commands check what is run and reported, not the compiled kernels
# (tests/test_jit.py does): CHAMFER_JIT=0 gives the same numbers in plain Python without
# numba's import and cache load in each process. Never set in this process's own
# environment: a kernel resolves once per process (chamfer/jit.py), and every later test
# here would run it in Python.
PLAIN = dict(os.environ, CHAMFER_JIT="0")
QUICK = "  - name: drop in\n    seeds: [16]\n    expect: {outcome: accept, time_below: 10 s, visited: [approach, accept]}\n"


def two_files(folder: Path, scenarios: str = QUICK) -> Path:
    """A user's folder: a task file whose detectors live in a file it includes."""
    text = TASK.read_text()
    head, rest = text.split("\ndetectors:\n", 1)
    detectors, body = rest.split("\ninitial:", 1)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "common.yaml").write_text("# shared detectors\ndetectors:\n" + detectors)
    body = body.split("\nscenarios:\n")[0]
    (folder / "cell.yaml").write_text("include: common.yaml\n" + head + "\ninitial:" + body
                                      + "\nscenarios:\n" + scenarios)
    return folder


def pytest_in(folder: Path, *args) -> tuple[int, str]:
    """``pytest ARGS`` as a user runs it in ``folder`` (its ini file, the plugin by its entry
    point), in this process: a fresh interpreter would first spend about a second of CPU
    on its start and imports. Returns the exit code and what it printed."""
    import contextlib
    import io

    out, here = io.StringIO(), os.getcwd()
    try:
        os.chdir(folder)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            code = pytest.main([str(a) for a in args])
    finally:
        os.chdir(here)
    return int(code), out.getvalue()


# -- examples by name -------------------------------------------------------------------

def test_shipped_examples_resolve_by_name_and_list_with_descriptions(tmp_path):
    shipped = catalogue()
    assert {"peg_in_hole", "multi_tier", "sun_gear"} <= set(shipped)
    assert resolve("peg_in_hole") == resolve("peg_in_hole.yaml") == resolve("tasks/peg_in_hole") == TASK.resolve()
    assert shipped["peg_in_hole"].description.startswith("Peg-in-hole on a simulated AdeptOne")
    r = chamfer("examples", cwd=tmp_path)
    assert r.returncode == 0
    lines = r.stdout.splitlines()
    assert len(lines) == len(shipped) and any(re.match(r"peg_in_hole\s+Peg-in-hole", l) for l in lines)


def test_a_name_that_is_neither_file_nor_example_is_one_line_exit_2(tmp_path):
    for cmd in (("run", "peg_in_hol"), ("validate", "peg_in_hol"), ("graph", "peg_in_hol"),
                ("sweep", "peg_in_hol"), ("test", "peg_in_hol")):
        r = chamfer(*cmd, cwd=tmp_path)
        assert r.returncode == 2, cmd
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "peg_in_hol" in lines[0] and "peg_in_hole" in lines[0], (cmd, r.stderr)


def test_validate_and_graph_take_an_example_name(tmp_path):
    assert chamfer("validate", "peg_in_hole", cwd=tmp_path).returncode == 0
    assert "approach" in chamfer("graph", "peg_in_hole", cwd=tmp_path).stdout


def _shipped_files(source: str) -> dict[str, bytes]:
    root = shipped_root(source)
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file() and p.suffix != ".pyc"
            and not any(x.startswith((".", "__")) for x in p.relative_to(root).parts)}


def test_examples_copy_brings_the_files_to_edit(tmp_path):
    import mujoco

    from chamfer.scene_check import load

    mine = tmp_path / "mine"
    r = chamfer("examples", "--copy", mine, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (mine / "tasks" / "peg_in_hole.yaml").read_text() == TASK.read_text()
    for ex in catalogue().values():  # every example, with what it includes
        assert (mine / ex.qualified).with_suffix(ex.path.suffix).is_file()
    # every shipped file, byte for byte (the parts' meshes and MJCF files too), nothing more
    copied = {p.relative_to(mine).as_posix(): p.read_bytes() for p in mine.rglob("*") if p.is_file()}
    assert copied == {f"{s}/{rel}": b for s in ("tasks", "examples") for rel, b in _shipped_files(s).items()}
    # and the copy stands alone: what a task file reads resolves inside it
    plain, from_files = [], []
    for path in task_files(mine):
        task = load(path)   # its includes, and its scene's files found (the loader's checks)
        (from_files if task.scene.fixture_file is not None else plain).append(path)
        for spec in (task.scene.fixture_file, task.scene.part):
            if spec:
                assert Path(spec["path"]).is_relative_to(mine), spec
                if spec["source"] == "mjcf":   # its meshes, from the copy's folder
                    mujoco.MjModel.from_xml_path(spec["path"])
    assert from_files and chamfer("validate", *plain, cwd=tmp_path).returncode == 0
    # A scene from files is also built and placed by `chamfer validate`; the copies are the
    # shipped bytes, reading only the copy's files, and tests/test_scene_parts.py validates
    # the shipped ones (--strict): built again here, they would cost ~3 s of CPU for no check.


def test_descriptions_come_from_the_field_or_the_first_comment(tmp_path):
    f = tmp_path / "a.yaml"
    f.write_text("# yaml-language-server: $schema=x.json\n# First line, goes on\n# here. Second one.\nrobot: adeptone\n")
    assert description(f) == "First line, goes on here."
    f.write_text("# a comment\ndescription: 'Press fit, 3 mm'\nrobot: adeptone\n")
    assert description(f) == "Press fit, 3 mm"


def test_task_files_skip_fragments_and_foreign_yaml(tmp_path):
    two_files(tmp_path / "cell")
    (tmp_path / "cell" / ".github").mkdir()
    (tmp_path / "cell" / ".github" / "ci.yaml").write_text("robot: nope\n")
    (tmp_path / "cell" / "other.yaml").write_text("jobs: {build: 1}\n")
    assert [p.name for p in task_files(tmp_path / "cell")] == ["cell.yaml"]


# -- chamfer test -----------------------------------------------------------------------

def test_chamfer_test_passes_a_folder_then_names_the_broken_expectation(tmp_path):
    folder = two_files(tmp_path / "cell", QUICK + QUICK.replace("drop in", "drop in fast")
                       .replace("time_below: 10 s", "time_below: 0.5 s"))
    junit = tmp_path / "report.xml"
    # worker processes: the command as its own process (a spawned worker starts from it)
    r = spawned("test", folder, "--jobs", "2", "--junit", junit, cwd=tmp_path, env=PLAIN)
    assert r.returncode == 1, r.stdout + r.stderr
    fails = [l for l in r.stdout.splitlines() if l.startswith("FAIL")]
    assert len(fails) == 1
    assert "cell.yaml" in fails[0] and "'drop in fast'" in fails[0] and "seed 16" in fails[0]
    assert "expected below 0.5 s" in fails[0]
    assert re.search(r"drop in\s+│\s+1/1", r.stdout)
    suite = ET.parse(junit).getroot().find("testsuite")
    assert suite.get("tests") == "2" and suite.get("failures") == "1"
    # -k selects (a glob here): only the scenario that holds
    r = chamfer("test", folder / "cell.yaml", "-k", "*in", cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "1/1 scenarios as expected" in r.stdout


def test_chamfer_test_bad_input_is_exit_2(tmp_path):
    assert chamfer("test", tmp_path, cwd=tmp_path).returncode == 2  # no task files
    folder = two_files(tmp_path / "cell")
    r = chamfer("test", folder, "-k", "nothing-like-it", cwd=tmp_path)
    assert r.returncode == 2 and "no scenarios match" in r.stderr
    (folder / "cell.yaml").write_text((folder / "cell.yaml").read_text().replace("skill: spiral", "skill: spirale"))
    r = chamfer("test", folder, cwd=tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and "unknown skill 'spirale'" in r.stderr


def test_chamfer_test_robot_runs_the_scenarios_there_under_its_own_bounds(tmp_path):
    folder = two_files(tmp_path / "cell", QUICK.replace(
        "time_below: 10 s", "time_below: {adeptone: 10 s}, peak_force_below: {adeptone: 80 N, kinova: 0.01 N}"))
    assert chamfer("test", folder, cwd=tmp_path).returncode == 0      # the file's robot, its bounds
    r = chamfer("test", folder, "--robot", "kinova_gen3_lite", cwd=tmp_path)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "scenario 'drop in': no time_below for kinova; not checked" in r.stderr
    fails = [l for l in r.stdout.splitlines() if l.startswith("FAIL")]
    assert len(fails) == 1 and "expected below 0.01 N" in fails[0] and "took" not in fails[0]
    r = chamfer("test", folder, "--robot", "ur5", cwd=tmp_path)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "unknown robot 'ur5'" in r.stderr


def test_chamfer_test_robot_holds_a_path_and_outcome_per_robot_to_that_robots_own(tmp_path):
    """visited and outcome per robot resolve as a bound does: the Kinova's list is the one
    its run is held to (here one it does not follow, so it fails), and an outcome the
    mapping gives only the AdeptOne is not checked there, said on stderr."""
    folder = two_files(tmp_path / "cell", QUICK.replace(
        "outcome: accept, time_below: 10 s, visited: [approach, accept]",
        "outcome: {adeptone: accept}, time_below: 10 s,\n"
        "             visited: {adeptone: [approach, accept], kinova: [approach, fault]}, exact: true"))
    r = chamfer("test", folder, "--robot", "kinova", cwd=tmp_path)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "scenario 'drop in': no outcome for kinova; not checked" in r.stderr
    fails = [l for l in r.stdout.splitlines() if l.startswith("FAIL")]
    assert len(fails) == 1 and "expected exactly ['approach', 'fault']" in fails[0], fails
    assert "outcome" not in fails[0]


def test_chamfer_test_set_file_applies_overrides_as_run_does(tmp_path):
    # seed 16 drops in within the approach: 3.4 s at the file's 1500 N·s/m, 1.2 s at 500
    folder = two_files(tmp_path / "cell", QUICK.replace("time_below: 10 s", "time_below: 2 s"))
    damping = "states.approach.behaviour.damping.z"
    best = tmp_path / "best.yaml"
    best.write_text(f"# as chamfer tune --out writes it\n{damping}: 500 N*s/m\n")
    assert chamfer("test", folder, cwd=tmp_path).returncode == 1   # the file's own values: too slow
    r = chamfer("test", folder, "--set-file", best, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert chamfer("test", folder, "--set-file", best, "--set", f"{damping}=1500 N*s/m",
                   cwd=tmp_path).returncode == 1   # --set wins
    for text, why in ((f"{damping}.nope: 1 N\n", f"{damping}.nope"),     # unknown path
                      ("nosuch.path: 3\n", "no 'nosuch' in the task file"),
                      (f"{damping}: 500\n", "expects N*s/m, got a plain number")):   # bad unit
        best.write_text(text)
        r = chamfer("test", folder, "--set-file", best, cwd=tmp_path)
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 2 and len(lines) == 1 and why in lines[0], r.stderr
        assert "cell.yaml" in lines[0] and "Traceback" not in r.stderr
    r = chamfer("test", folder, "--set-file", tmp_path / "missing.yaml", cwd=tmp_path)
    assert r.returncode == 2 and r.stderr.strip() == f"chamfer: --set-file {tmp_path / 'missing.yaml'}: no such file"


# -- the pytest plugin ------------------------------------------------------------------

def test_plugin_collects_one_test_per_seed_from_the_ini_option(tmp_path):
    two_files(tmp_path / "tasks", QUICK.replace("seeds: [16]", "seeds: [16, 16000]"))
    (tmp_path / "pytest.ini").write_text("[pytest]\nchamfer_tasks = tasks\n")
    _, out = pytest_in(tmp_path, "--collect-only", "-q", "-p", "no:cacheprovider")
    ids = [l for l in out.splitlines() if "::" in l]
    assert ids == ["tasks/cell.yaml::drop in[seed16]", "tasks/cell.yaml::drop in[seed16000]"], out


def test_plugin_runs_a_seed_and_reports_the_unmet_expectation(tmp_path):
    folder = two_files(tmp_path / "cells", QUICK.replace("time_below: 10 s", "time_below: 0.5 s"))
    code, out = pytest_in(tmp_path, "-q", "-p", "no:cacheprovider", "--chamfer-tasks", folder, "-x")
    assert code == 1, out
    assert "scenario 'drop in' seed 16: took" in out and "expected below 0.5 s" in out


# -- statistical scenarios --------------------------------------------------------------

def test_clopper_pearson_lower_bound_against_known_values():
    # every trial a success: (1 - c)^(1/n); 50 successes cannot show 0.95 at 95 %
    assert lower_bound(50, 50, 0.95) == pytest.approx(0.05 ** (1 / 50), rel=1e-12)
    assert lower_bound(50, 50, 0.95) == pytest.approx(0.94184, abs=1e-5)
    # the exact one-sided bound, beta quantile B(alpha; k, n - k + 1), as scipy 1.17's
    # `scipy.stats.beta.ppf(1 - c, k, n - k + 1)` gives it (written here: importing
    # scipy.stats costs the suite about a second of CPU for these four numbers)
    quantiles = {(29, 30, 0.95): 0.8514039313408869, (27, 30, 0.90): 0.7907005344129758,
                 (1, 10, 0.95): 0.005116196891823705, (970, 1000, 0.99): 0.9549495708079716}
    for (k, n, c), q in quantiles.items():
        assert lower_bound(k, n, c) == pytest.approx(q, rel=1e-9)
        # and by its definition, P(X >= k | p) = 1 - c: the binomial tail term by term
        p = lower_bound(k, n, c)
        tail = sum(math.comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(k, n + 1))
        assert tail == pytest.approx(1 - c, rel=1e-9)
    # one failure in 30: the bound p solves P(X >= 29) = 30 p^29 (1 - p) + p^30 = 0.05
    p = lower_bound(29, 30, 0.95)
    assert 30 * p**29 * (1 - p) + p**30 == pytest.approx(0.05, rel=1e-9)
    assert lower_bound(10, 10, 0.95) == pytest.approx(0.74113, abs=1e-5)
    assert lower_bound(0, 30, 0.95) == 0.0
    assert min_trials(0.95, 0.95) == 59 and min_trials(0.90, 0.95) == 29


def test_rate_report_figures():
    rep = RateReport(trials=4, successes=3, first_time=2, times=[10.0, 11.0, 12.0, 13.0], at_least=0.5)
    assert rep.rate == 0.75 and rep.ftt == 0.5
    assert rep.time_mean == 11.5 and rep.time_3sigma == pytest.approx(11.5 + 3 * 1.2909944, rel=1e-6)
    assert "3/4 succeeded" in rep.summary() and "first-time-through 0.500" in rep.summary()


def test_statistical_scenario_keys_are_checked_where_written(tmp_path):
    bad = {"trials: 0": "trials must be at least 1",
           "trials: 5, seeds: [1]": "not both",
           "trials: 5, expect: {success_rate: {at_least: 1.5}}": "between 0 and 1",
           "trials: 5, expect: {success_rate: {at_least: 0.9, confidence: 1}}": "between 0 and 1",
           "trials: 5, expect: {time_mean_below: 3 mm}": "expects s, got mm",
           "seeds: [1], expect: {success_rate: {at_least: 0.9}}": "need 'trials: N'"}
    for body, message in bad.items():
        folder = two_files(tmp_path / f"t{len(body)}", "  - {name: s, " + body + "}\n")
        r = chamfer("validate", folder / "cell.yaml", cwd=tmp_path)
        assert r.returncode == 2 and message in r.stderr, (body, r.stderr)
        assert re.match(rf"{re.escape(str(folder / 'cell.yaml'))}:\d+:\d+: ", r.stderr)


def test_statistical_scenario_in_chamfer_test(tmp_path):
    folder = two_files(tmp_path / "cell", "  - {name: robust, trials: 1, seed: 16, expect: "
                       "{success_rate: {at_least: 0.05, confidence: 0.9}, time_mean_below: 60 s}}\n"
                       "  - {name: too sure, trials: 1, seed: 16, expect: {success_rate: {at_least: 0.5}}}\n")
    # in this process: the trials' results cross worker processes as every seed's do
    # (the folder test above), and are judged here
    r = chamfer("test", folder, cwd=tmp_path)
    line = next(l for l in r.stdout.splitlines() if l.startswith("cell:robust:"))
    # one success: the bound is 1 - confidence
    assert "1/1 succeeded" in line and "bound 0.100" in line and "first-time-through 1.000" in line, r.stdout
    assert "mean+3sd" in line
    fail = next(l for l in r.stdout.splitlines() if l.startswith("FAIL"))
    assert "'too sure'" in fail and "1 trials cannot show it even if all succeed (needs 5)" in fail
    assert r.returncode == 1


# -- results written where the user says --------------------------------------------------

def test_run_reads_the_calibration_dir_it_is_given(tmp_path):
    (tmp_path / "kinova_calibration.yaml").write_text("ratio: [1, 1, 1]\nfriction: [0, 0, 0, 0, 0, 0]\n")
    r = chamfer("run", "peg_in_hole", "--robot", "kinova", "--calibration", tmp_path, cwd=tmp_path)
    assert r.returncode == 2 and "kinova_calibration.yaml" in r.stderr and "'ratio' must be 6" in r.stderr
    r = chamfer("run", "peg_in_hole", "--calibration", tmp_path, cwd=tmp_path)  # no adeptone.yaml there
    assert r.returncode == 2 and "adeptone.yaml: no such file" in r.stderr and "Traceback" not in r.stderr
    r = chamfer("run", "peg_in_hole", "--calibration", tmp_path / "nope", cwd=tmp_path)
    assert r.returncode == 2 and "no such directory" in r.stderr


def test_runs_dir_takes_the_event_log(tmp_path):
    r = chamfer("run", "peg_in_hole", "--seed", "16", "--runs-dir", tmp_path / "logs", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "logs" / "peg_in_hole-seed16.events.jsonl").is_file()
    assert not (tmp_path / "runs").exists()


# -- chamfer init -------------------------------------------------------------------------

def test_init_makes_a_project_that_passes_chamfer_test_and_pytest(tmp_path):
    proj = tmp_path / "my cell"
    r = chamfer("init", proj, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    task = (proj / "tasks" / "peg_in_hole.yaml").read_text()
    modeline = task.splitlines()[0]
    assert modeline.startswith("# yaml-language-server: $schema=")
    assert (proj / "tasks" / modeline.split("$schema=")[1]).resolve() == (proj / "task.schema.json").resolve()
    assert {"runs/", "*.rrd"} <= set((proj / ".gitignore").read_text().splitlines())
    assert 'chamfer_tasks = ["tasks"]' in (proj / "pyproject.toml").read_text()
    assert len(__import__("yaml").safe_load(task)["scenarios"]) == 2
    r = chamfer("test", "tasks", "-k", "right below", cwd=proj)
    assert r.returncode == 0, r.stdout + r.stderr
    code, out = pytest_in(proj, "-p", "no:cacheprovider", "-v")   # its pyproject.toml the ini file
    assert code == 0, out
    assert "tasks/peg_in_hole.yaml::nominal[seed1] PASSED" in out
    assert "tasks/peg_in_hole.yaml::hole right below[seed16] PASSED" in out
    r = chamfer("init", proj, cwd=tmp_path)  # never over a project
    assert r.returncode == 2 and "already there; nothing written" in r.stderr


# -- watching from another machine ----------------------------------------------------------

def _free_port_pair() -> int:
    import socket

    for _ in range(50):
        with socket.socket() as a:
            a.bind(("0.0.0.0", 0))
            port = a.getsockname()[1]
        if port < 65000:
            with socket.socket() as a, socket.socket() as b:
                try:
                    a.bind(("0.0.0.0", port))
                    b.bind(("0.0.0.0", port + 1))
                    return port
                except OSError:
                    continue
    pytest.skip("no two free ports in a row")


def _entities(rrd: Path) -> set[str]:
    """The entity paths a (maybe still growing) recording holds so far."""
    import warnings

    from rerun.chunk import RrdReader

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")        # no footer yet: the client is still writing
            return {c.entity_path for c in RrdReader(rrd).stream().to_chunks()}
    except (OSError, ValueError, RuntimeError):   # not there yet, or no store in it yet
        return set()


def test_serve_hosts_the_web_viewer_and_the_recording_reaches_a_client(tmp_path, monkeypatch):
    import signal
    import time
    import urllib.request

    monkeypatch.syspath_prepend(str(Path(__file__).parent))
    from chromium import browser, screenshot

    port = _free_port_pair()
    proc = subprocess.Popen([sys.executable, "-m", "chamfer.cli", "run", "peg_in_hole", "--seed", "16",
                             "--max-time", "1", "--serve", str(port), "--serve-for", "300"],
                            cwd=tmp_path, env=PLAIN, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    client = None
    try:
        lines = iter(proc.stderr.readline, "")
        line = next(l for l in lines if l.startswith("  web viewer "))
        assert line.startswith("  web viewer http://") and f":{port}/?url=" in line, line
        url = line.split()[-1]
        page = urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=30).read().decode()
        assert "Rerun" in page
        next(l for l in lines if "serving" in l)  # the run is over; the server holds it
        # a viewer client pulls the recording from the gRPC server (what the page reads)
        got = tmp_path / "got.rrd"
        client = subprocess.Popen([sys.executable, "-m", "rerun", f"rerun+http://127.0.0.1:{port + 1}/proxy",
                                   "--save", str(got), "--port", str(_free_port_pair())],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if browser():  # the page in headless Chromium: the viewer (WASM, WebGL) starts and draws
            shot = tmp_path / "viewer.png"
            screenshot(url.replace(url.split("/")[2].split(":")[0], "127.0.0.1"), str(shot), wait=20)
            from PIL import Image

            im = Image.open(shot).convert("RGB")
            background = max(im.getcolors(maxcolors=1 << 22))[0] / (im.width * im.height)
            # the loading page is a logo on a flat background (99 % one colour); the viewer's
            # panels, plots and the shaded 3D scene leave about 70 % of it
            assert background < 0.9, background
        wanted = {"/world/fixture", "/world/peg", "/world/task_frame/attractor", "/signals/force/fz",
                  "/automaton/state"}
        # until the client has saved them (a loaded machine starts it in seconds, not one)
        deadline = time.monotonic() + 120
        while not wanted <= _entities(got) and client.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        proc.send_signal(signal.SIGINT)  # Ctrl-C ends the serving; the client's stream ends
        assert proc.wait(timeout=60) == 1  # cleanly, with the run's own exit code (a 1 s timeout)
        client.wait(timeout=60)
        assert wanted <= _entities(got), client.stderr.read()
    finally:
        proc.kill()
        if client is not None:
            client.kill()
