"""Scenes from the user's files (scenes/parts.py): convex pieces that keep the clearance,
the fidelity pre-flight, the decomposition cache, and one located line per bad input."""

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from chamfer.cli import main
from chamfer.scene_check import load
from chamfer.scenes import PartError, build_scene, convex

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
ORIGIN = (0.55, 0.25, 0.40)


def files(part="round_peg", fixture="bushing", **fixture_keys):
    part = {"source": "mesh", "path": str(EXAMPLES / "parts" / f"{part}.stl"), "scale": 1e-3, "mass": 0.2}
    fixture = {"source": "mesh", "path": str(EXAMPLES / "parts" / f"{fixture}.stl"), "scale": 1e-3,
               "uncertainty": {"x": 0.004, "y": 0.004}} | fixture_keys
    return {"part": part, "fixture_file": fixture}


def test_one_convex_hull_closes_the_bushing_and_the_preflight_refuses_it():
    with pytest.raises(PartError, match=r"clearance drawn 0\.500 mm, built closed \(hull, 1 pieces"):
        build_scene(None, {}, 1, ORIGIN, **files(collision="hull"))


def test_sectors_keep_the_bushing_clearance():
    scene = build_scene(None, {}, 1, ORIGIN, **files())
    t = scene.truth
    assert t["clearance_drawn"] == pytest.approx(0.0005, abs=2e-6)   # 21 mm bore, 20 mm peg
    assert 0.8 * t["clearance_drawn"] < t["clearance_built"] < t["clearance_drawn"]
    # as few wedges as keep three quarters of the 20 % allowance: 27 for a 10.5 mm bore
    assert t["pieces"] == {"part": 1, "fixture": 27}
    assert t["insertion_depth"] == pytest.approx(0.020, abs=1e-3)      # through the bushing


def test_flat_walls_keep_their_clearance_and_the_allowance_is_a_parameter():
    # a square hole's walls are flat: its wedges' hulls keep them exactly
    scene = build_scene(None, {}, 1, ORIGIN, **files("square_peg", "square_block"))
    assert scene.truth["clearance_built"] == pytest.approx(scene.truth["clearance_drawn"], rel=0.01)
    # 12 sectors cut chords 0.36 mm into the 10.5 mm bore: refused at any allowance
    # below that (here 1 %), with the fix named
    with pytest.raises(PartError, match="narrower allowed.*more sectors|narrower allowed"):
        build_scene(None, {"max_narrowing": 0.01}, 1, ORIGIN, **files(sectors=12))


def test_the_fixture_offset_comes_from_the_seed_within_the_uncertainty():
    a = build_scene(None, {}, 3, ORIGIN, **files()).truth["fixture_offset"]
    b = build_scene(None, {}, 3, ORIGIN, **files()).truth["fixture_offset"]
    c = build_scene(None, {}, 4, ORIGIN, **files()).truth["fixture_offset"]
    assert (a == b).all() and (a != c).any() and (abs(a) <= 0.004).all()


def test_a_second_build_does_not_decompose_again_nor_read_unchanged_files(tmp_path, monkeypatch):
    from chamfer.scenes import parts

    monkeypatch.setenv(convex.CACHE_ENV, str(tmp_path / "cache"))
    for name in ("round_peg", "bushing"):   # copies: the second file is touched below
        shutil.copy(EXAMPLES / "parts" / f"{name}.stl", tmp_path / f"{name}.stl")
    scene = files()
    scene["part"]["path"], scene["fixture_file"]["path"] = str(tmp_path / "round_peg.stl"), str(tmp_path / "bushing.stl")
    monkeypatch.setattr(parts, "_LOADED", {})    # this process has loaded no source yet
    first = build_scene(None, {}, 1, ORIGIN, **scene)
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 2       # the peg and the bushing

    def fail(*a):
        raise AssertionError("decomposed again")

    monkeypatch.setattr(convex, "_decompose", fail)
    monkeypatch.setattr(parts, "_LOADED", {})    # another process: the pieces from the disk cache
    build_scene(None, {}, 2, ORIGIN, **scene)
    reads, read = [], parts.load_mesh
    monkeypatch.setattr(parts, "load_mesh", lambda spec, which: reads.append(which) or read(spec, which))
    again = build_scene(None, {}, 3, ORIGIN, **scene)   # the same process: the sources it loaded
    assert reads == []
    assert again.truth["pieces"] == first.truth["pieces"]
    assert again.truth["clearance_built"] == first.truth["clearance_built"]
    assert (again.truth["fixture_offset"] != first.truth["fixture_offset"]).any()   # the seed's own draw
    st = (tmp_path / "bushing.stl").stat()
    os.utime(tmp_path / "bushing.stl", ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))   # the file edited
    build_scene(None, {}, 3, ORIGIN, **scene)
    assert reads == ["part", "fixture"]


def test_the_kinova_mounts_the_same_part():
    from chamfer.hardware import ROBOTS

    scene = build_scene(None, {}, 1, ORIGIN, **files())
    robot = ROBOTS["kinova"](scene, (0.55, 0.25, 0.41, 0.0))
    assert robot.scene.robot == "kinova_gen3_lite"
    assert robot.scene.truth["fixture_pos"].tolist() == scene.truth["fixture_pos"].tolist()
    assert robot.scene.truth["part_mass"] == scene.truth["part_mass"]


@pytest.fixture()
def task_dir(tmp_path):
    shutil.copytree(EXAMPLES / "parts", tmp_path / "parts", ignore=shutil.ignore_patterns("*.py"))
    return tmp_path


def _variant(task_dir, old, new, name="t.yaml"):
    text = (EXAMPLES / "round_peg_bushing.yaml").read_text()
    assert old in text
    path = task_dir / name
    path.write_text(text.replace(old, new))
    return path


def _line_of(path, text):
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)


BAD = {
    "missing": ("parts/bushing.stl", "parts/none.stl", "no such file"),
    "unreadable": ("parts/bushing.stl", "parts/garbage.stl", "the mesh is empty|cannot read"),
    "empty": ("parts/bushing.stl", "parts/empty.stl", "the mesh is empty"),
    "open": ("parts/bushing.stl", "parts/open.stl", "not a closed manifold"),
    "scale": ("parts/bushing.stl, units: mm", "parts/bushing.stl, units: m", "larger than the robot's reach"),
    "hull": ("parts/bushing.stl, units: mm", "parts/bushing.stl, units: mm, collision: hull", "built closed"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_part_input_is_one_located_line(case, task_dir, capsys):
    (task_dir / "parts" / "empty.stl").write_text("solid x\nendsolid x\n")
    (task_dir / "parts" / "garbage.stl").write_bytes((task_dir / "parts" / "bushing.stl").read_bytes()[:300])
    import trimesh  # here, as the scenes import it: with the scipy it brings, most of a second

    mesh = trimesh.load(task_dir / "parts" / "bushing.stl")
    mesh.update_faces(list(range(len(mesh.faces) - 4)))
    mesh.export(task_dir / "parts" / "open.stl")
    old, new, message = BAD[case]
    path = _variant(task_dir, old, new)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith(f"{path}:{_line_of(path, 'fixture: {mesh')}:")
    assert any(m in err for m in message.split("|")), err


def test_a_part_starting_inside_the_fixture_is_located_at_the_start(task_dir, capsys):
    path = _variant(task_dir, "start: {x: 0 mm, y: 0 mm, z: 10 mm", "start: {x: 20 mm, y: 0 mm, z: -5 mm")
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith(f"{path}:{_line_of(path, 'start:')}:") and "starts inside the fixture" in err


def test_unknown_fixture_and_parameter_names_are_located_with_a_suggestion(tmp_path, capsys):
    text = (EXAMPLES.parent / "tasks" / "peg_in_hole.yaml").read_text()
    bad = tmp_path / "typo.yaml"
    bad.write_text(text.replace("fixture: peg_in_hole", "fixture: peg_in_hol"))
    assert main(["validate", str(bad)]) == 2
    line = _line_of(bad, "fixture: peg_in_hol")
    assert f"{bad}:{line}:12: unknown fixture 'peg_in_hol' (did you mean 'peg_in_hole'?)" in capsys.readouterr().err
    bad.write_text(text.replace("    hole_diameter: 58 mm", "    hole_diamter: 58 mm"))
    assert main(["validate", str(bad)]) == 2
    assert "unknown scene parameter 'hole_diamter' for fixture 'peg_in_hole'; did you mean 'hole_diameter'?" \
        in capsys.readouterr().err


def test_the_parts_examples_validate():
    found = [p for p in sorted(EXAMPLES.glob("*.yaml")) if load(p).scene.fixture_file is not None]
    assert {p.stem for p in found} >= {"round_peg_bushing", "square_peg_block", "key_shaft_plate"}
    for path in found:
        assert load(path).scenarios, path.name
        assert main(["validate", "--strict", str(path)]) == 0


def test_rerun_shows_the_original_meshes_and_the_pieces_on_request():
    import mujoco
    import rerun as rr

    from chamfer.rerun_scene import log_scene

    scene = build_scene(None, {}, 1, ORIGIN, **files())
    m = scene.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    rec = rr.RecordingStream("chamfer-test")
    plain = log_scene(rec, m, d)
    assert any(p.endswith("/fixture/fixture_mesh") for p in plain)
    assert any(p.endswith("/part_mesh") for p in plain)
    assert not any("/collision/" in p for p in plain)
    shown = log_scene(rec, m, d, show_collision=True)
    assert sum(n for p, n in shown.items() if "/fixture/collision/fixture_c" in p) == scene.truth["pieces"]["fixture"]


def test_a_stepped_fixture_s_wedges_are_cut_at_their_steps_not_sent_to_coacd(monkeypatch):
    """A flanged bushing's wedge is an L in section (flange over body): not convex. Cut at
    the flange's underside, each slab is convex, and its hull keeps the bore."""
    import manifold3d as mf
    import trimesh

    def cyl(d, h, z0):
        return mf.Manifold.cylinder(h, d / 2, d / 2, 96).translate((0, 0, z0))

    m = (cyl(60, 5, -5) + cyl(30, 20.01, -25)) - cyl(16.8, 27, -26)
    mesh = m.to_mesh()
    bushing = trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3] * 1e-3, np.asarray(mesh.tri_verts))

    def no_coacd(*a):
        raise AssertionError("CoACD was asked")

    monkeypatch.setattr(convex, "_coacd", no_coacd)
    pieces = convex._decompose(bushing, convex.Settings(sectors=24))
    assert len(pieces) == 48 and all(convex.convex(p) for p in pieces)
    assert sum(p.volume for p in pieces) == pytest.approx(bushing.volume, rel=0.01)


def test_a_corner_inside_a_wedge_is_caught_and_the_wedges_turned_onto_it(tmp_path):
    """A 15.8 mm square hole: the chosen 31 wedges put its corners inside wedges (their
    hulls cut chords across them, 0.07 mm of 0.4 mm left); 32 put the corners on wedge
    edges and keep the flat walls exact."""
    import manifold3d as mf
    import trimesh

    def box(x, h, z0):
        return mf.Manifold.cube((x, x, h), True).translate((0, 0, z0 + h / 2))

    for name, m in (("peg", box(15, 40, 0)), ("block", box(40, 15, -15) - box(15.8, 17, -16))):
        mesh = m.to_mesh()
        trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3], np.asarray(mesh.tri_verts)).export(tmp_path / f"{name}.stl")
    part = {"source": "mesh", "path": str(tmp_path / "peg.stl"), "scale": 1e-3}
    fixture = {"source": "mesh", "path": str(tmp_path / "block.stl"), "scale": 1e-3}
    t = build_scene(None, {}, 1, ORIGIN, part=part, fixture_file=fixture).truth
    assert t["clearance_drawn"] == pytest.approx(0.0004, abs=2e-6)
    assert t["clearance_built"] == pytest.approx(t["clearance_drawn"], rel=0.01)
    assert t["pieces"]["fixture"] % 8 == 0
