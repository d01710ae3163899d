"""Parts and fixtures that are MJCF models (scenes/mjcf.py): attached with MjSpec, welded
or free as the file says, the pre-flight on the geoms MuJoCo collides, one located line
per bad file; and a fixture from files placed in a yawed task frame."""

import math

import mujoco
import numpy as np
import pytest

from chamfer.cli import main
from chamfer.run import task_world
from chamfer.scene_check import load
from parts_cases import BAD, EXAMPLES, FIXTURE_REF, PART_REF, line_of, write_task

RING = EXAMPLES / "floating_ring.yaml"


def _scene(path, seed=1):
    return task_world(load(path), seed)[1]


def _body(m, name):
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)


def test_the_example_keeps_the_file_s_names_frames_and_masses():
    scene = _scene(RING)
    m, t = scene.mj_model, scene.truth
    # the peg's file is the part: its top on the mount, its own body welded to the held part
    assert t["part_length"] == pytest.approx(0.050, abs=1e-6)
    assert t["part_mass"] == pytest.approx(2700 * math.pi * 0.01 ** 2 * 0.05, rel=1e-3)   # its cylinder
    assert m.body_weldid[_body(m, "part/peg")] == _body(m, "part")
    # the pre-flight measured the file's collision boxes: the ring's bore keeps its 0.5 mm
    assert t["clearance_drawn"] == pytest.approx(0.0005, abs=2e-6)
    assert t["clearance_built"] >= t["clearance_drawn"] - 1e-6
    assert t["loose"] == ["fixture/ring"]
    # meshes named by the MJCF were found beside it (the looks)
    names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_MESH, k) for k in range(m.nmesh)}
    assert {"fixture/housing_look", "fixture/ring_look", "part/peg_look"} <= names


def _push(scene, body, force=(0.2, 0.0, 0.0), steps=200):
    """Hold everything but ``body``'s own dofs against gravity, push ``body`` sideways;
    how far it went (m)."""
    m = scene.mj_model
    d = mujoco.MjData(m)
    b = _body(m, body)
    own = set(range(m.body_dofadr[b], m.body_dofadr[b] + m.body_dofnum[b]))
    held = [k for k in range(m.nv) if k not in own]
    mujoco.mj_forward(m, d)
    start = d.xpos[b].copy()
    for _ in range(steps):
        d.qfrc_applied[held] = d.qfrc_bias[held]
        d.xfrc_applied[b, :3] = force
        mujoco.mj_step(m, d)
    return float(np.linalg.norm(d.xpos[b] - start))


def test_a_body_with_a_freejoint_is_free_and_one_without_is_welded(tmp_path):
    scene = _scene(RING)
    m = scene.mj_model
    ring, housing = _body(m, "fixture/ring"), _body(m, "fixture/housing")
    assert m.body_dofnum[ring] == 6 and m.body_weldid[ring] == ring
    assert m.body_dofnum[housing] == 0 and m.body_weldid[housing] == 0
    assert 3e-4 < _push(scene, "fixture/ring") < 1.5e-3      # slides, then the pocket's wall stops it
    assert _push(scene, "fixture/housing") == 0.0
    # the same file without the ring's freejoint: the ring is welded to the fixture
    parts = tmp_path / "parts"
    write_task(tmp_path, "missing")                            # copies the parts
    xml = (parts / "ring_housing.xml").read_text()
    assert '<freejoint name="ring"/>' in xml
    (parts / "ring_housing.xml").write_text(xml.replace('<freejoint name="ring"/>', ""))
    task = tmp_path / "welded.yaml"
    task.write_text(RING.read_text())
    welded = _scene(task)
    assert welded.mj_model.body_weldid[_body(welded.mj_model, "fixture/ring")] == 0
    assert welded.truth["loose"] == []
    assert _push(welded, "fixture/ring") == 0.0


def test_names_like_the_scene_s_do_not_clash(tmp_path):
    # an MJCF may name its bodies and geoms as the scene does: its names are prefixed
    write_task(tmp_path, "missing")
    (tmp_path / "parts" / "same.xml").write_text(
        '<mujoco><worldbody><body name="fixture"><geom name="floor" type="box" size="0.03 0.03 0.005" '
        'pos="0 0 -0.005"/><site name="tool"/></body></worldbody></mujoco>')
    task = tmp_path / "same.yaml"
    task.write_text(RING.read_text().replace(FIXTURE_REF, "{mjcf: parts/same.xml").replace("depth: 7 mm", "depth: 3 mm"))
    assert main(["validate", str(task)]) == 0


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_mjcf_is_one_line_at_its_mapping(case, tmp_path, capsys):
    path = write_task(tmp_path, case)
    which, _, message = BAD[case]
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    ref = "fixture: {mjcf" if which == "fixture" else "part:    {mjcf"
    assert lines[0].startswith(f"{path}:{line_of(path, ref)}:"), lines[0]
    assert message in lines[0], lines[0]


def test_a_fixture_from_files_is_placed_in_a_yawed_task_frame(tmp_path):
    """The task frame turned 30 deg, the plate 5 mm along its x: the keyway is turned with
    it, where the program looks for it, and the keyed shaft goes in."""
    from chamfer.run import Run

    write_task(tmp_path, "missing")
    text = (EXAMPLES / "key_shaft_plate.yaml").read_text()
    text = text.replace("  origin: [0.55 m, 0.25 m, 0.40 m]\n", "  origin: [0.55 m, 0.25 m, 0.40 m]\n  yaw: 30 deg\n")
    text = text.replace("at: [0 mm, 0 mm, 0 mm]", "at: [5 mm, 0 mm, 0 mm]")      # in the task frame's axes
    text = text.replace("start: {x: 0 mm,", "start: {x: 5 mm,")                 # the program knows at:
    path = tmp_path / "yawed.yaml"
    path.write_text(text)
    task = load(path)
    run = Run(task, seed=2)
    t = run.scene.truth
    yaw = math.radians(30)
    assert t["fixture_pos"][:2] == pytest.approx([0.55 + 0.005 * math.cos(yaw), 0.25 + 0.005 * math.sin(yaw)])
    m = run.scene.mj_model
    q = m.body_quat[_body(m, "fixture")]
    assert 2 * math.atan2(q[3], q[0]) == pytest.approx(yaw + t["fixture_yaw"])
    result = run.execute()
    assert result.outcome == "accept", result.fault


def test_rerun_shows_the_file_s_looks_and_moves_its_free_bodies():
    import rerun as rr

    from chamfer.rerun_scene import log_scene, moving_bodies

    m = _scene(RING).mj_model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    rec = rr.RecordingStream("chamfer-test")
    plain = log_scene(rec, m, d)
    assert any(p.endswith("fixture_ring/fixture_ring_look") for p in plain), plain[-5:]
    assert any(p.endswith("fixture_housing/fixture_housing_look") for p in plain)
    assert not any("/collision/" in p for p in plain)
    assert _body(m, "fixture/ring") in moving_bodies(m)
    assert _body(m, "fixture/housing") not in moving_bodies(m)
    shown = log_scene(rec, m, d, show_collision=True)
    assert sum(n for p, n in shown.items() if "fixture_ring/collision/" in p) == 16 * 3 + 3   # boxes and feet
