"""The multi-tier container (004 §5.1) as physics: layers that rest, slide, stop at the
walls, and holes of the asked size where the seed put them."""

import mujoco
import numpy as np
import pytest

from chamfer.scenes import build_scene
from chamfer.scenes.geometry import holed_plate
from chamfer.scenes.multi_tier import DEFAULTS, MultiTier, check_layers
from chamfer.scenes.preflight import PreflightError
from contact_probe import deepest_contact

ORIGIN = (0.55, 0.20, 0.40)


@pytest.fixture(scope="module")
def scene():
    return build_scene("multi_tier", {}, 3, ORIGIN)


def layer_joints(m, k):
    return [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"layer{k}_{a}")]
            for a in ("x", "y", "z", "yaw")]


def settle(m, d, seconds, before_step=None):
    for _ in range(int(seconds / m.opt.timestep)):
        if before_step:
            before_step(d)
        mujoco.mj_step(m, d)


def test_layout_follows_the_seed_and_the_first_hole_is_known():
    a = build_scene("multi_tier", {}, 3, ORIGIN).truth["layers"]
    b = build_scene("multi_tier", {}, 3, ORIGIN).truth["layers"]
    c = build_scene("multi_tier", {}, 4, ORIGIN).truth["layers"]
    assert len(a) == 6
    assert all(np.allclose(x["hole_centre"], y["hole_centre"]) for x, y in zip(a, b))
    assert not all(np.allclose(x["hole_centre"], y["hole_centre"]) for x, y in zip(a[1:], c[1:]))
    assert np.allclose(a[0]["hole_centre"], ORIGIN[:2])  # S1: prior information
    assert {l["hole_diameter"] for l in a + c} <= {0.058, 0.074}
    for l in a:
        off = l["hole_centre"] - l["layer_centre"]
        assert np.hypot(*off) <= DEFAULTS["max_hole_offset"] + 1e-12
    assert [l["top_z"] for l in a] == pytest.approx([0.40 - 0.011 * k for k in range(6)])


def test_every_drawn_layout_can_be_assembled():
    """The peg, inside the holes above, can reach every lower hole (rejection sampling)."""
    from chamfer.scenes.multi_tier import draw_layout, reachable

    p = dict(DEFAULTS)
    play = (0.015, 0.015)
    for seed in range(40):
        lay = draw_layout(p, np.random.default_rng(seed))
        assert all(reachable(lay[:k], lay[k], play, p["peg_diameter"]) for k in range(1, 6))
    # and the check itself refuses a hole out of reach of layer 1's (centred, 3.5 mm)
    far = {"layer_xy": (0.0, 0.0), "hole_in_layer": (0.025, 0.0), "hole_diameter": 0.058}
    assert not reachable([lay[0]], far, play, p["peg_diameter"])


def test_stack_rests_still(scene):
    """The soft contacts take the stack's weight at once (each foot sinks about 4 µm per
    layer it carries: a static sag, under 0.1 mm for the top layer), then nothing moves."""
    m = scene.mj_model
    d = mujoco.MjData(m)
    q0 = d.qpos.copy()
    settle(m, d, 0.1)
    q1 = d.qpos.copy()
    settle(m, d, 0.5)
    for k in range(1, 7):
        j = layer_joints(m, k)
        sag = q0[j] - q1[j]
        assert 0 <= sag[2] < 1e-4 and np.abs(sag[[0, 1, 3]]).max() < 2e-5, f"layer {k} moved {sag}"
        drift = np.abs(d.qpos[j] - q1[j])
        assert drift.max() < 2e-6, f"layer {k} crept {drift}"


def test_a_pushed_layer_slides_to_the_wall_and_stops(scene):
    m = scene.mj_model
    d = mujoco.MjData(m)
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "layer2")
    jx = layer_joints(m, 2)[0]
    x0 = d.qpos[jx]

    def push(d):
        d.xfrc_applied[body, 0] = 8.0  # N along +x, above its friction (~4 N under layer 1)

    settle(m, d, 1.0, push)
    play = 0.5 * (DEFAULTS["container_width"] - DEFAULTS["layer_width"])
    wall_at = play - (scene.truth["layers"][1]["layer_centre"][0] - ORIGIN[0])
    assert d.qpos[jx] - x0 == pytest.approx(wall_at, abs=3e-4)  # stopped by the wall
    assert abs(d.qvel[jx]) < 1e-3


def test_friction_grows_with_the_load_on_a_layer(scene):
    """A push that slides an unloaded layer barely moves one pressed down as the peg
    presses it in a search (soft contacts creep a little)."""
    m = scene.mj_model
    moved = []
    for press in (0.0, 20.0):
        d = mujoco.MjData(m)
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "layer1")
        jx = layer_joints(m, 1)[0]

        def act(d):
            d.xfrc_applied[body, 0] = 6.0  # what a peg sliding at 20 N drags it with
            d.xfrc_applied[body, 2] = -press

        settle(m, d, 0.3, act)
        moved.append(abs(d.qpos[jx]))
    assert moved[0] > 0.01 and moved[1] < 1e-4


def test_holes_are_checked(scene):
    m = scene.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    truth = dict(scene.truth)
    truth["layers"] = [dict(l) for l in truth["layers"]]
    truth["layers"][2]["hole_diameter"] += 0.001  # claim a wider hole than was built
    with pytest.raises(PreflightError, match="layer 3"):
        check_layers(m, d, truth)


def test_holed_plate_refuses_a_hole_that_does_not_fit():
    assert len(holed_plate(0.16, 0.17, 0.011, (0.0, 0.0), 0.058)) == 4 + 24
    with pytest.raises(ValueError, match="does not fit"):
        holed_plate(0.16, 0.17, 0.011, (0.05, 0.0), 0.074)


def test_worst_case_layouts_keep_their_holes_off_centre_and_stay_assemblable():
    from chamfer.scenes.multi_tier import draw_layout, eccentricity, layer_truth, reachable

    p = dict(DEFAULTS, min_eccentricity=0.012)
    play = (0.015, 0.015)
    layout = draw_layout(p, np.random.default_rng(4))
    assert all(eccentricity(lay) >= 0.012 for lay in layout[1:])
    # the eccentricity is the built hole's distance from the container's centre
    for lay, built in zip(layout, layer_truth(ORIGIN, layout, DEFAULTS["layer_thickness"])):
        assert eccentricity(lay) == pytest.approx(np.hypot(*(built["hole_centre"] - ORIGIN[:2])), abs=1e-12)
    assert all(reachable(layout[:k], layout[k], play, p["peg_diameter"]) for k in range(1, len(layout)))
    with pytest.raises(ValueError, match="min_eccentricity"):
        draw_layout(dict(DEFAULTS, min_eccentricity=0.030), np.random.default_rng(4), tries=200)


def test_a_flat_peg_over_a_layers_wedges_meets_no_false_contact(scene):
    """004 §5.5's rectangular search: the peg flat (0.02° of tilt, 3 µm above the layer),
    its axis 25.8 mm from the hole's centre so its rim lies over the wedges around the
    hole, as the Gen3 Lite held it on layer 2 at 15.621 s of seed 702. At MuJoCo's default
    ccd tolerance the cylinder-box test reports a 7.7 mm penetration of a wedge (the throw
    of joint 6 to 13.6 rad/s); at the fixture's, contact at the layer's face. (The hook of
    seeds 130 and 602, a leaning peg's edge on a hole's wall, is 0.016 mm deep at both.)"""
    p = DEFAULTS
    boxes = holed_plate(p["layer_width"], p["layer_depth"], p["layer_thickness"],
                        (0.003465873736160474, 0.002592674003603579), p["small_hole"], int(p["segments"]))
    deepest = deepest_contact(boxes, 0.5 * p["peg_diameter"], 0.5 * p["peg_length"],
                              [-0.02104985071571211, -0.006195447441856429, 0.06000287617059224,
                               0.9993743705206856, 0.0001666876879124999, -0.00013068562041641127,
                               -0.03536697163834467])
    assert deepest(deepest.default) < -0.004            # MuJoCo's default: the false contact
    assert deepest(MultiTier.ccd_tolerance) > -1e-5   # the fixture's: at the layer's face
    assert scene.mj_model.opt.ccd_tolerance == MultiTier.ccd_tolerance
