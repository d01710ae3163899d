"""The keyed maze (004 §5.6) as geometry: orders that can be assembled, slots of the
asked tolerance where the order puts them, a key that turns freely only in a C layer,
and the multi-tier pieces it is built from."""

import math
from collections import Counter

import mujoco
import numpy as np
import pytest

from chamfer.scenes import build_scene
from chamfer.scenes.geometry import holed_plate, profiled_plate
from chamfer.scenes.keyed_maze import (PARAMS, KeyedMaze, add_key, draw_order, feasible, key_fits,
                                       layer_boxes, slot_half_angle)
from chamfer.scenes.base import PART_BIT
from chamfer.scenes.fixture import merge_params
from chamfer.scenes import preflight
from contact_probe import contacts, deepest_contact

ORIGIN = (0.55, 0.25, 0.40)


def free_headings(scene, k, step_deg=1.0):
    """Headings (deg) at which a centred peg's key passes layer k."""
    m = scene.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"layer{k}")
    holes = [g for g in preflight.collidable_geoms(m, [bid]) if m.geom_conaffinity[g] == PART_BIT]
    layer = scene.truth["layers"][k - 1]
    return [h for h in np.arange(-180, 180, step_deg)
            if key_fits(m, d, holes, layer["hole_centre"], layer["top_z"], math.radians(h), scene.params)]


def test_orders_follow_the_seed_and_can_be_assembled():
    p = merge_params(PARAMS, {})
    orders = [tuple(draw_order(p, np.random.default_rng(s))) for s in range(200)]
    assert orders[:5] == [tuple(draw_order(p, np.random.default_rng(s))) for s in range(5)]
    for o in orders:
        assert o[0] == "C" and o[-1] == "C" and len(o) == 6
        assert Counter(k[:2] for k in o) == {"C": 3, "SS": 2, "DS": 1}
        assert feasible(list(o))
    assert len(set(orders)) > 15          # many different mazes
    assert any(o[o.index("DS") + 1] == "SS-" for o in orders)  # the backtracking case occurs
    # SS slots facing both ways with no C between: refused
    assert not feasible(["C", "SS+", "SS-", "C"])
    assert not feasible(["C", "SS+", "DS", "SS-", "C"])
    assert feasible(["C", "SS+", "C", "SS-", "C"]) and feasible(["C", "DS", "SS-", "C"])


def test_layer_code_fixes_the_order_and_bad_codes_are_refused():
    s = build_scene("keyed_maze", {"layer_code": 124131}, 1, ORIGIN)
    assert s.truth["order"] == ["C", "DS", "SS-", "C", "SS+", "C"]
    assert s.mj_model.opt.ccd_tolerance == KeyedMaze.ccd_tolerance
    for code, msg in ((125, "digits"), (214, "top and bottom"), (13441, "both ways")):
        with pytest.raises(ValueError, match=msg):
            build_scene("keyed_maze", {"layer_code": code}, 1, ORIGIN)
    with pytest.raises(KeyError, match="unknown scene parameters"):
        build_scene("keyed_maze", {"layer_kode": 1}, 1, ORIGIN)


def test_layers_is_derived_and_a_scene_rebuilds_from_its_own_params():
    """`layers` is the count built (the program binds it: {scene: layers}); a scene built
    again from its params (the Kinova rebuilds the fixture around its arm) is the same."""
    s = build_scene("keyed_maze", {"circle_layers": 4}, 1, ORIGIN)
    assert s.params["layers"] == 7 == len(s.truth["order"])
    again = build_scene("keyed_maze", s.params, s.seed, ORIGIN)
    assert again.truth["order"] == s.truth["order"]
    with pytest.raises(ValueError, match="layers 6: this maze .* gives 7"):
        build_scene("keyed_maze", {"circle_layers": 4, "layers": 6}, 1, ORIGIN)


def test_slots_have_the_asked_tolerance_and_direction():
    s = build_scene("keyed_maze", {"layer_code": 124131}, 1, ORIGIN)
    ds, ss_minus, c, ss_plus = (free_headings(s, k) for k in (2, 3, 4, 5))
    assert len(c) == 360                                  # C: the key turns freely
    # SS: 5° of turn (±2.5°, 1° grid) on its own side only
    assert ss_plus == [-2.0, -1.0, 0.0, 1.0, 2.0]
    assert ss_minus == [-180.0, -179.0, -178.0, 178.0, 179.0]
    # DS: two slots along x, each letting the key turn ~64° (90° less the key's width)
    near0 = [h for h in ds if abs(h) < 90]
    assert len(ds) == 2 * len(near0) and 60 <= len(near0) <= 68
    assert max(near0) == -min(near0)


def test_a_jammed_layer_lets_the_key_through_nowhere():
    s = build_scene("keyed_maze", {"layer_code": 124131, "jammed_layer": 5}, 1, ORIGIN)
    assert free_headings(s, 5, step_deg=2.0) == []
    assert len(free_headings(s, 3, step_deg=2.0)) > 0
    with pytest.raises(ValueError, match="not a slotted layer"):
        build_scene("keyed_maze", {"layer_code": 124131, "jammed_layer": 4}, 1, ORIGIN)


def test_preflight_refuses_a_slot_that_is_not_as_asked():
    s = build_scene("keyed_maze", {"layer_code": 131}, 1, ORIGIN)
    m = s.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    from chamfer.scenes.keyed_maze import check_slots
    check_slots(m, d, s.truth, s.params)
    wider = dict(s.params, slot_tolerance=math.radians(8))   # claim more turn than was built
    with pytest.raises(preflight.PreflightError, match="layer 2"):
        check_slots(m, d, s.truth, wider)


def test_key_is_flush_with_the_peg_bottom_and_the_stack_rests():
    s = build_scene("keyed_maze", {}, 2, ORIGIN)
    m = s.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "key")
    edges = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"key_edge_{s}") for s in ("left", "right")]
    tip = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")]
    half, rho = m.geom_size[key], 0.0005
    for e in edges:                                       # the rounded bottom edges
        assert m.geom_size[e][0] == pytest.approx(rho)
        assert d.geom_xpos[e][2] - rho == pytest.approx(tip[2], abs=1e-9)          # flush
        assert m.geom_size[e][0] + m.geom_size[e][1] == pytest.approx(half[0])     # as long
        side = abs((d.geom_xpos[e] - d.geom_xpos[key]) @ d.geom_xmat[key].reshape(3, 3)[:, 1])
        assert side + rho == pytest.approx(half[1], abs=1e-9)                      # as wide
    assert d.geom_xpos[key][2] - half[2] == pytest.approx(tip[2] + rho, abs=1e-9)  # above them
    outer = np.hypot(*(d.geom_xpos[key][:2] - tip[:2])) + half[0]
    assert outer == pytest.approx(0.0255 + 0.009, abs=1e-9)                       # juts 9 mm
    assert 2 * half[1] == pytest.approx(0.013)
    assert d.geom_xpos[key][2] + half[2] - tip[2] == pytest.approx(0.009, abs=1e-9)  # 9 mm thick
    q0 = d.qpos.copy()
    for _ in range(300):
        mujoco.mj_step(m, d)
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or "" for j in range(m.njnt)]
    layer_q = [m.jnt_qposadr[j] for j, n in enumerate(names) if n.startswith("layer") and not n.endswith("_z")]
    layer_z = [m.jnt_qposadr[j] for j, n in enumerate(names) if n.startswith("layer") and n.endswith("_z")]
    assert np.abs(d.qpos[layer_q] - q0[layer_q]).max() < 2e-5
    assert 0 <= (q0[layer_z] - d.qpos[layer_z]).max() < 1e-4  # the stack's static sag (multi_tier)


def test_profiled_plate_keeps_out_of_the_opening():
    """No box enters the opening the profile describes (sampled on its boundary)."""
    r, big, a = 0.029, 0.0395, math.radians(15.45)
    boxes = profiled_plate(0.16, 0.17, 0.011, (0.0, 0.0), [(-a, a, big), (a, 2 * math.pi - a, r)])
    def inside(b, x, y):
        c, s = math.cos(b.yaw), math.sin(b.yaw)
        dx, dy = x - b.centre[0], y - b.centre[1]
        return abs(c * dx + s * dy) < b.half[0] - 1e-9 and abs(-s * dx + c * dy) < b.half[1] - 1e-9
    for th in np.linspace(0, 2 * math.pi, 721):
        rad = big if abs(math.remainder(th, 2 * math.pi)) < a else r
        x, y = 0.999 * rad * math.cos(th), 0.999 * rad * math.sin(th)
        assert not any(inside(b, x, y) for b in boxes), math.degrees(th)
    # the round-hole builder multi_tier uses is unchanged: 4 frame boxes + 24 wedges
    assert len(holed_plate(0.16, 0.17, 0.011, (0.0, 0.0), 0.058)) == 28
    assert slot_half_angle(merge_params(PARAMS, {})) == pytest.approx(math.asin(6.5 / 29) + math.radians(2.5))


def test_the_peg_over_the_top_layers_rim_meets_it_where_it_is():
    """004 §5.5.1's slide to the known hole: the peg's flat end (0.4 µm above the plate)
    over the seam of two wedges of the top layer, 33.9 mm from the hole's centre, as the
    Gen3 Lite held it at 1.629 s of seed 9. At MuJoCo's default ccd tolerance the
    cylinder-box test reports an 8.9 mm sideways penetration there (the throw of the
    layer and the wrist); at the fixture's, contact at the plate's face."""
    p = merge_params(PARAMS, {})
    deepest = deepest_contact(
        holed_plate(p["layer_width"], p["layer_depth"], p["layer_thickness"], (0.0, 0.0),
                    p["large_hole"], int(p["segments"])),
        0.5 * p["peg_diameter"], 0.06,
        [0.03389191746736847, 0.00031195292915504717, 0.060000382928003304,
         0.999866128263981, 1.2623317698270926e-05, 3.1951742807888725e-05, -0.016362284991239557])
    assert deepest(deepest.default) < -0.008           # MuJoCo's default: the false contact
    assert deepest(KeyedMaze.ccd_tolerance) > -1e-5  # the fixture's: at the plate's face


def test_the_key_slides_over_the_seams_of_a_slotted_layer_without_catching():
    """The key turning on an SS layer's top (004 §5.6's rotational search), as the Gen3
    Lite held it at 25.608 s of seed 135: tilted 0.95°, its leading bottom edge over the
    seam of two wedges, one wedge's vertical edge buried in the other. A flat-bottomed box
    key meets that edge sideways, on a face the layer does not have (it held the key 14°
    behind its attractor, then let go and threw the wrist past its speed limit); the
    fixture's key, its bottom edges rounded, meets the layer only from the top."""
    p = merge_params(PARAMS, {})
    boxes, _ = layer_boxes("SS-", p, (0.00037892981436937756, 0.00086606080649132))
    peg = [0.00048515771692848105, -0.0028575966892199775, 0.11973704523107812,   # in the
           0.787395079274961, -0.002184809359292025, -0.007956514885718554, 0.6163934698003501]  # layer

    def box_key(spec, body):
        reach, half = p["key_reach"] + 0.001, 0.5 * p["key_thickness"]
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.5 * reach, 0.5 * p["key_width"], half],
                      pos=[0.5 * p["peg_diameter"] + p["key_reach"] - 0.5 * reach, 0,
                           -p["peg_length"] + half])

    def fixture_key(spec, body):
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.001, 0, 0], contype=0, conaffinity=0)
        add_key(spec, p)

    flat = contacts(boxes, box_key, peg)
    assert any(nz < 0.5 and buried for nz, buried in flat)       # sideways, inside a wedge
    rounded = contacts(boxes, fixture_key, peg)
    assert rounded and all(nz > 0.9 for nz, _ in rounded)        # the layer's top face


def test_a_slot_narrower_than_asked_on_one_side_only_is_refused(monkeypatch):
    """The pre-flight probes a slot's edges on both sides: one side narrower than asked
    is refused whatever the other. The key's fit is a stand-in here, a window of the
    asked tolerance about each slot, narrowed on one side."""
    import chamfer.scenes.keyed_maze as km

    s = build_scene("keyed_maze", {"layer_code": 131}, 1, ORIGIN)
    m, p = s.mj_model, s.params
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    tol, margin = 0.5 * p["slot_tolerance"], math.radians(0.3)
    kinds = {layer["top_z"]: layer["type"] for layer in s.truth["layers"]}

    def window(narrowed):
        def fits(m, d, geoms, centre, top_z, heading, p, shrink=2e-5):
            if kinds[top_z] == "C":
                return True
            off = math.remainder(heading - (0.0 if kinds[top_z] == "SS+" else math.pi), 2 * math.pi)
            return -tol <= off <= tol - narrowed
        return fits
    monkeypatch.setattr(km, "key_fits", window(0.0))
    km.check_slots(m, d, s.truth, p)                   # the stand-in is the slot as asked
    monkeypatch.setattr(km, "key_fits", window(2 * margin))
    with pytest.raises(preflight.PreflightError, match=r"layer 2 \(SS\+\): slot narrower than asked"):
        km.check_slots(m, d, s.truth, p)
