"""Peg-in-hole scene: randomisation, generated geometry, pre-flight, and the physics of
the hole (the peg passes when aligned, rests on the plate when not)."""

import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from chamfer.hardware import make_adeptone
from chamfer.scenes import FIXTURES, PreflightError, build_scene
from chamfer.scenes import preflight
from chamfer.scenes.geometry import holed_plate
from chamfer.scenes.peg_in_hole import DEFAULTS, PegInHole, check_hole
from contact_probe import deepest_contact

ORIGIN = (0.55, 0.25, 0.40)
PARAMS = {"peg_diameter": 0.051, "hole_diameter": 0.058, "plate_thickness": 0.011,
          "position_uncertainty": 0.015}


@pytest.fixture(scope="module")
def scene():
    return build_scene("peg_in_hole", PARAMS, 1, ORIGIN)


def test_registry_and_errors():
    assert "peg_in_hole" in FIXTURES
    with pytest.raises(KeyError):
        build_scene("no_such_fixture", {}, 0, ORIGIN)
    with pytest.raises(KeyError):
        build_scene("peg_in_hole", {"peg_diamter": 0.05}, 0, ORIGIN)  # typo is an error


def test_hole_drawn_from_seed():
    a = build_scene("peg_in_hole", PARAMS, 7, ORIGIN).truth["hole_centre"]
    b = build_scene("peg_in_hole", PARAMS, 7, ORIGIN).truth["hole_centre"]
    c = build_scene("peg_in_hole", PARAMS, 8, ORIGIN).truth["hole_centre"]
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    offsets = np.array([build_scene("peg_in_hole", PARAMS, s, ORIGIN).truth["hole_offset"]
                        for s in range(20)])
    assert np.all(np.abs(offsets) <= 0.015) and np.abs(offsets).max() > 0.01
    assert a[2] == ORIGIN[2]  # centre on the plate top surface
    # the hole is where its offset says, each axis its own draw
    t = build_scene("peg_in_hole", PARAMS, 7, ORIGIN).truth
    assert np.array_equal(t["hole_centre"][:2], np.add(ORIGIN[:2], t["hole_offset"]))
    assert not np.any(offsets[:, 0] == offsets[:, 1])


def test_the_plate_stands_on_four_legs_from_the_floor_to_its_underside(scene):
    """The legs hold the plate up from the floor and leave the space under the hole
    open: each spans floor (z = 0) to the plate's underside."""
    m = scene.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    underside = scene.truth["hole_centre"][2] - PARAMS["plate_thickness"]
    for i in range(4):
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"leg_{i}")
        z, half = d.geom_xpos[g][2], m.geom_size[g][2]
        assert z - half == pytest.approx(0.0, abs=1e-12) and z + half == pytest.approx(underside, abs=1e-12)


def test_scene_contents(scene):
    m = scene.mj_model
    assert m.opt.timestep == 0.001
    fixture = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "fixture")
    assert m.body_jntnum[fixture] == 0 and m.body_parentid[fixture] == 0  # welded to world
    peg = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "peg")
    assert m.geom_size[peg][0] == pytest.approx(0.0255)
    assert scene.truth["peg_mass"] == pytest.approx(2700 * math.pi * 0.0255 ** 2 * 0.06, rel=1e-5)
    # one contact class everywhere: peg, plate and floor have the same solver parameters
    plate = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "plate_0")
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "floor")
    for g in (plate, floor):
        assert np.array_equal(m.geom_solref[g], m.geom_solref[peg])
        assert np.array_equal(m.geom_solimp[g], m.geom_solimp[peg])
        assert m.geom_margin[g] == 0.0
    assert tuple(m.geom_solref[peg]) == (0.002, 1.0)
    # the robot-only text has the tool but no fixture
    assert 'name="peg"' in scene.robot_xml and "fixture" not in scene.robot_xml


def test_hole_clearance_check(scene):
    m = scene.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    check_hole(m, d, scene.truth)  # as built
    for wrong in (0.056, 0.060):  # the geometry is not a hole of this size
        with pytest.raises(PreflightError):
            check_hole(m, d, dict(scene.truth, hole_diameter=wrong))


def test_preflight_catches_interpenetration(scene):
    robot = make_adeptone(scene, (*scene.truth["hole_centre"][:2], 0.43, 0.0))
    m, d = robot.mj_model, robot.mj_data
    c = scene.truth["hole_centre"]
    # peg tip 3 mm into the plate, 15 mm off the hole axis
    d.qpos[:4] = robot.kinematics.inverse((c[0] + 0.015, c[1], 0.397, 0.0))
    mujoco.mj_kinematics(m, d)
    with pytest.raises(PreflightError, match="interpenetration"):
        preflight.check_no_interpenetration(m, d, "tool_mount", "fixture")
    with pytest.raises(PreflightError):
        make_adeptone(scene, (c[0] + 0.015, c[1], 0.397, 0.0))
    # in the hole, below the plate top, on the axis: clear (3.5 mm radial clearance)
    make_adeptone(scene, (c[0], c[1], 0.39, 0.0))


def _drive_down(scene, start, push=20.0, seconds=2.5):
    """J3 driven down with a constant force beyond gravity, damped; PD on j1, j2, j4."""
    robot = make_adeptone(scene, start)
    model, data = robot.model, robot.model.createData()
    q_ref = robot.read().q.copy()
    kp, kd = np.array([3000.0, 3000.0, 0.0, 20.0]), np.array([300.0, 150.0, 300.0, 1.0])
    for _ in range(int(seconds / robot.dt)):
        s = robot.read()
        tau = pin.computeGeneralizedGravity(model, data, s.q) + kp * (q_ref - s.q) - kd * s.dq
        tau[2] -= push
        robot.write(tau)
    s = robot.read()
    tip = robot.mj_data.site_xpos[robot._tool_site].copy()
    return tip, s.wrench


def test_peg_falls_through_aligned_hole(scene):
    c = scene.truth["hole_centre"]
    tip, _ = _drive_down(scene, (c[0], c[1], c[2] + 0.025, 0.0))
    assert tip[2] < c[2] - 0.030  # passed at least 30 mm below the plate top
    assert np.hypot(*(tip[:2] - c[:2])) < 0.0035


def test_peg_rests_on_plate_when_offset(scene):
    c = scene.truth["hole_centre"]
    tip, wrench = _drive_down(scene, (c[0] + 0.010, c[1], c[2] + 0.025, 0.0), push=20.0)
    assert tip[2] == pytest.approx(c[2], abs=2e-4)  # on the top surface (stiff contact)
    assert wrench[2] == pytest.approx(20.0, abs=0.5)


def test_the_flat_peg_over_the_holes_wedges_meets_the_plate_where_it_is(scene):
    """004 §5.3's search: the peg flat (0.017° of tilt, 1.6 µm above the plate), its axis
    26.9 mm from the hole's centre so its rim lies over the wedges around the hole, as the
    Gen3 Lite held it at 6.722 s of seed 800. At MuJoCo's default ccd tolerance the
    cylinder-box test reports a 5.0 mm sideways penetration of a wedge (the throw of
    joint 6 to 16 rad/s in one step); at the fixture's, contact at the plate's face."""
    p = DEFAULTS  # the fixture's own plate and peg, as the scene builds them
    boxes = holed_plate(p["plate_size"], p["plate_size"], p["plate_thickness"], (0.0, 0.0),
                        p["hole_diameter"], int(p["segments"]))
    m = scene.mj_model
    assert [m.geom(f"plate_{k}").size.tolist() for k in range(len(boxes))] == [list(b.half) for b in boxes]
    deepest = deepest_contact(
        boxes, 0.5 * p["peg_diameter"], 0.5 * p["peg_length"],
        [0.0035760628910512793, 0.026647563128916973, 0.030001565338470704,
         0.9999218852018136, 0.00014861990655327928, -8.049133849149622e-06, -0.012498053519896746])
    assert deepest(deepest.default) < -0.004            # MuJoCo's default: the false contact
    assert deepest(PegInHole.ccd_tolerance) > -1e-5   # the fixture's: at the plate's face
    assert scene.mj_model.opt.ccd_tolerance == PegInHole.ccd_tolerance
