"""Display meshes (scenes/display.py): true outlines for the eye, invisible to physics."""

import math

import mujoco
import pytest

from chamfer.scenes import build_scene, display


def test_a_plate_profile_extrudes_to_a_watertight_solid_with_its_openings():
    w, d, t, hole = 0.16, 0.17, 0.011, 0.058
    slot = display.rectangle((0.05, 0.0), 0.013, 0.009, yaw=0.3)
    mesh = display.extrude(display.plate_profile(w, d, [display.circle((0.0, 0.0), hole), slot]), t)
    assert mesh.is_watertight
    open_area = math.pi * (hole / 2) ** 2 + 0.013 * 0.009
    assert mesh.volume == pytest.approx((w * d - open_area) * t, rel=2e-3)
    assert mesh.bounds[:, 2] == pytest.approx([-t, 0.0])   # top face at z = 0


@pytest.mark.parametrize("fixture,mesh_geom,box_geom", [
    ("peg_in_hole", "plate_mesh", "plate_0"), ("multi_tier", "layer2_mesh", "layer2_hole0")])
def test_fixtures_show_meshes_and_collide_with_boxes(fixture, mesh_geom, box_geom):
    m = build_scene(fixture, None, 1, (0.55, 0.25, 0.40)).mj_model
    gid = lambda name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
    mesh, box = gid(mesh_geom), gid(box_geom)
    assert m.geom_type[mesh] == mujoco.mjtGeom.mjGEOM_MESH
    assert m.geom_contype[mesh] == m.geom_conaffinity[mesh] == 0      # physics never sees it
    assert m.geom_group[mesh] == display.DISPLAY_GROUP
    assert m.geom_group[box] == display.COLLISION_GROUP and m.geom_conaffinity[box] != 0


def test_a_world_without_its_display_meshes_is_the_same_physics():
    """display.without_meshes (the feasibility check's world): no mesh, and every other
    geom, body mass and inertia as in the world drawn."""
    import numpy as np

    with display.without_meshes():
        bare = build_scene("multi_tier", None, 1, (0.55, 0.25, 0.40)).mj_model
    full = build_scene("multi_tier", None, 1, (0.55, 0.25, 0.40)).mj_model
    shown = full.geom_type == mujoco.mjtGeom.mjGEOM_MESH
    assert bare.nmesh == 0 and full.nmesh == shown.sum() > 0
    assert np.array_equal(bare.geom_type, full.geom_type[~shown])
    for field in ("geom_size", "geom_pos", "geom_quat", "geom_contype", "geom_conaffinity", "geom_friction"):
        assert np.array_equal(getattr(bare, field), getattr(full, field)[~shown]), field
    for field in ("body_mass", "body_inertia", "body_ipos", "body_pos"):
        assert np.array_equal(getattr(bare, field), getattr(full, field)), field
