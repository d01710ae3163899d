"""Sun-gear scene (004 §4.4): randomisation, the generated teeth and their clearances
(python-fcl), the helix that makes straight descent impossible, and the confining ring
that couples the planets."""

import math

import mujoco
import numpy as np
import pytest

from chamfer.scenes import FIXTURES, PreflightError, build_scene
from chamfer.scenes import sun_gear as sg
from chamfer.scenes.base import PART_BIT
from chamfer.scenes.fixture import merge_params

ORIGIN = (0.55, 0.25, 0.40)


@pytest.fixture(scope="module")
def scene():
    return build_scene("sun_gear", {}, 1, ORIGIN)


def _sun_teeth(scene):
    p = scene.params
    form = sg.GearForm(p["module"], p["helix_angle"], scene.truth["tooth_thickness"])
    return p, form, sg.gear_teeth(form, int(p["sun_teeth"]), p["sun_face_width"], p["sun_face_width"],
                                  form.helix, 0.0)


def _model(scene):
    m = scene.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    return m, d


def test_registry_and_parameter_errors():
    assert "sun_gear" in FIXTURES
    with pytest.raises(KeyError):
        build_scene("sun_gear", {"helix_angel": 0.2}, 0, ORIGIN)
    with pytest.raises(ValueError, match="multiple of 3"):
        build_scene("sun_gear", {"sun_teeth": 16}, 0, ORIGIN)
    with pytest.raises(ValueError, match="no tooth"):
        build_scene("sun_gear", {"backlash": 0.01}, 0, ORIGIN)


def test_pitch_and_helix_turn_are_derived_for_the_program(scene):
    """tooth_pitch and turn_per_mm (the task binds them) follow the teeth and the helix;
    a rebuild from the scene's own params agrees, a contradicting value is refused."""
    assert scene.params["tooth_pitch"] == pytest.approx(math.radians(24))
    assert math.degrees(scene.params["turn_per_mm"]) == pytest.approx(0.819, abs=1e-3)  # tan 15° / 18.75 mm
    assert scene.params["turn_per_mm"] == pytest.approx(scene.truth["lead"] * 1e-3)
    s18 = build_scene("sun_gear", {"sun_teeth": 18, "planet_teeth": 18}, 1, ORIGIN)
    assert s18.params["tooth_pitch"] == pytest.approx(math.radians(20))
    assert build_scene("sun_gear", s18.params, 1, ORIGIN).params == s18.params
    with pytest.raises(ValueError, match="tooth_pitch .* sun_teeth gives"):
        build_scene("sun_gear", {"sun_teeth": 18, "planet_teeth": 18, "tooth_pitch": math.radians(24)}, 1, ORIGIN)


def test_phase_play_and_centre_drawn_from_the_seed():
    a = build_scene("sun_gear", {}, 7, ORIGIN).truth
    b = build_scene("sun_gear", {}, 7, ORIGIN).truth
    c = build_scene("sun_gear", {}, 8, ORIGIN).truth
    assert a["phase"] == b["phase"] and np.array_equal(a["radial"], b["radial"])
    assert a["phase"] != c["phase"]
    assert 0 <= a["phase"] < a["pitch"] and np.all(np.abs(a["radial"]) <= 0.0003)
    assert np.all(np.abs(a["centre_offset"]) <= 0.0005)
    fixed = build_scene("sun_gear", {"phase_fraction": 0.5, "radial_fraction": -1}, 7, ORIGIN).truth
    assert fixed["phase"] == pytest.approx(0.5 * fixed["pitch"])
    assert np.allclose(fixed["radial"], -0.0003)


def test_scene_contents(scene):
    m = scene.mj_model
    name = lambda kind, i: mujoco.mj_id2name(m, kind, i) or ""
    geoms = [name(mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(m.ngeom)]
    assert sum(g.startswith("sun_tooth") for g in geoms) == 15
    assert sum(g.startswith("planet") and "_tooth" in g for g in geoms) == 45
    for g, n in enumerate(geoms):  # only the sun tests the planets
        if n.startswith("planet"):
            assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == PART_BIT
        if n.startswith("sun_"):
            assert m.geom_contype[g] & PART_BIT
    assert m.neq == 2 and all(m.eq_type == mujoco.mjtEq.mjEQ_JOINT)  # the ring
    assert build_scene("sun_gear", {"confining_ring": 0}, 1, ORIGIN).mj_model.neq == 0
    assert 'name="sun"' in scene.robot_xml and "planet" not in scene.robot_xml


def test_tooth_thickness_gives_the_backlash_asked_along_the_helical_path(scene):
    p, form, teeth = _sun_teeth(scene)
    m, d = _model(scene)
    sg.check_mesh(m, d, scene.truth, teeth, p, form)  # as built
    for wrong in (0.0004, 0.0016):
        with pytest.raises(PreflightError):
            sg.check_mesh(m, d, scene.truth, teeth, merge_params(sg.SunGear.params, dict(p, backlash=wrong)), form)


def test_the_helix_needs_rotation_coordinated_with_descent(scene):
    p, form, teeth = _sun_teeth(scene)
    m, d = _model(scene)
    c, phase = scene.truth["gear_centre"], scene.truth["phase"]
    entry = sg.mesh_angle(p, form, phase, 0.001)
    deep = sg.mesh_angle(p, form, phase, 0.008)
    assert deep - entry == pytest.approx(0.007 * scene.truth["lead"])   # +rz going in
    assert sg.sun_clearance(m, d, teeth, c, c[2] - 0.008, deep) > 0      # turning: passes
    assert sg.sun_clearance(m, d, teeth, c, c[2] - 0.008, entry) < 0     # straight: blocked
    off = entry + 0.5 * scene.truth["pitch"]
    assert sg.sun_clearance(m, d, teeth, c, c[2] - 0.002, off) < 0       # tip on tip: blocked


def test_a_burr_is_a_part_that_cannot_mesh():
    s = build_scene("sun_gear", {"burr": 0.004}, 1, ORIGIN)
    p, form, teeth = _sun_teeth(s)
    m, d = _model(s)
    c = s.truth["gear_centre"]
    assert sg.sun_clearance(m, d, teeth, c, c[2] - 0.005, sg.mesh_angle(p, form, s.truth["phase"], 0.005)) < 0


def _spin(m, torque, steps=500):
    d = mujoco.MjData(m)
    jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"planet{k}_spin") for k in range(3)]
    for _ in range(steps):
        d.qfrc_applied[m.jnt_dofadr[jid[0]]] = torque
        mujoco.mj_step(m, d)
    return np.array([d.qpos[m.jnt_qposadr[j]] for j in jid])


def test_the_confining_ring_turns_the_planets_together_against_its_drag():
    ring = build_scene("sun_gear", {}, 1, ORIGIN).mj_model
    free = build_scene("sun_gear", {"confining_ring": 0}, 1, ORIGIN).mj_model
    turned = _spin(ring, 0.3)                          # above the 0.1 N·m drag
    assert turned[0] > 0.5 and np.allclose(turned, turned[0], rtol=0.02)
    held = _spin(ring, 0.05)                           # below it: a slow creep at most
    assert np.all(np.abs(held) < 0.01)
    alone = _spin(free, 0.3)
    assert alone[0] > 0.5 and np.all(np.abs(alone[1:]) < 1e-3)


def test_each_planet_floats_in_its_play_and_its_spring_centres_it_on_its_line_of_centres(scene):
    """004 §4.4's radial play: a planet starts at its drawn float r (truth's ``radial``)
    from the pitch-radius sum a, may move within a ± play, and its spring pulls it back to
    a, where it meshes with a centred sun."""
    m, p = scene.mj_model, scene.params
    a = 0.5 * p["module"] * (p["sun_teeth"] + p["planet_teeth"])
    play = p["radial_play"]
    for k, r in enumerate(scene.truth["radial"]):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"planet{k}_radial")
        start = np.hypot(*m.body_pos[m.jnt_bodyid[j]][:2])        # in the carrier's frame
        assert start == pytest.approx(a + r, abs=1e-12)
        assert start + m.jnt_range[j] == pytest.approx([a - play, a + play], abs=1e-12)
        assert start + m.qpos_spring[m.jnt_qposadr[j]] == pytest.approx(a, abs=1e-12)


def test_the_carrier_plate_lies_under_the_whole_set_3_mm_below_the_planets(scene):
    """A sun pushed through the set comes to rest on the carrier 3 mm below the planets'
    lower faces; the plate reaches past the planets' tips."""
    m, d = _model(scene)
    p = scene.params
    plate = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "carrier_plate")
    carrier = m.geom_bodyid[plate]
    top = d.geom_xpos[plate][2] + m.geom_size[plate][1]
    assert top == pytest.approx(d.xpos[carrier][2] - p["planet_face_width"] - 0.003, abs=1e-12)
    planets = [g for g in range(m.ngeom)
               if (mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith("planet")]
    reach = max(np.hypot(*(d.geom_xpos[g][:2] - d.geom_xpos[plate][:2])) + np.linalg.norm(m.geom_size[g])
                for g in planets)
    assert m.geom_size[plate][0] > reach



def test_the_sun_is_a_shaft_and_a_hub_of_cylinders_under_its_teeth(scene):
    """It collides as the cylinders it is drawn as (a geom without a type is a sphere)."""
    m = scene.mj_model
    for name in ("sun_shaft", "sun_hub"):
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
        assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CYLINDER, name
