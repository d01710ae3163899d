"""Files a command writes for its user replace the old one whole or not at all
(chamfer/files.py): the tuning result, a sweep's JSON, the actuator characterisation."""

import os
import stat

import pytest

from chamfer import files, sweep, tune
from chamfer.hardware.actuators import Actuator, ActuatorSet


def test_a_file_is_replaced_whole_with_its_permissions(tmp_path):
    f = tmp_path / "best.yaml"
    f.write_text("old\n")
    os.chmod(f, 0o640)
    files.write_whole(f, "new\n")
    assert f.read_text() == "new\n" and stat.S_IMODE(f.stat().st_mode) == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["best.yaml"]   # no temporary left
    files.write_whole(tmp_path / "fresh.yaml", "a\n")
    assert (tmp_path / "fresh.yaml").read_text() == "a\n"


@pytest.fixture
def interrupted(monkeypatch):
    """A Ctrl-C at the moment the new file would take the old one's place."""
    def stop(*a):
        raise KeyboardInterrupt

    monkeypatch.setattr(files.os, "replace", stop)


def test_an_interrupted_write_leaves_the_old_file(tmp_path, interrupted):
    f = tmp_path / "best.yaml"
    f.write_text("old\n")
    with pytest.raises(KeyboardInterrupt):
        files.write_whole(f, "new\n")
    assert f.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["best.yaml"]


def test_the_commands_files_go_through_it(tmp_path, interrupted):
    best, summary = tmp_path / "best.yaml", tmp_path / "sweep.json"
    for f in (best, summary):
        f.write_text("old\n")
    p = tune.Param("states.search.params.speed", "float", 5.0, 40.0, "mm/s")
    with pytest.raises(KeyboardInterrupt):
        tune.write_best(best, [p], {p.path: 22.5}, ["a comment"])
    with pytest.raises(KeyboardInterrupt):
        sweep.Writer(summary)
    assert best.read_text() == summary.read_text() == "old\n"


def test_the_characterisation_text_reads_back(tmp_path):
    a = ActuatorSet([Actuator(3.0, 1.0, 0.0, 0.0), Actuator(0.0, 1.4815, 0.3, 4.3)])
    f = tmp_path / "actuators.yaml"
    files.write_whole(f, a.dumps(["m1", "m2"], "# a header"))
    assert f.read_text().startswith("# a header\nactuators:\n")
    assert ActuatorSet.load(f, ["m1", "m2"]).actuators == a.actuators
