"""The forward clutch (004 §4.3) as geometry and physics: rings drawn from the seed,
clearances as asked (measured with fcl, independently of the builder's own check), the
hub passing a ring only when concentric and in phase, rings that slide, stop and hold
under load."""

import math

import fcl
import mujoco
import numpy as np
import pytest
from shapely.geometry import Point

from chamfer.scenes import FIXTURES, PreflightError, build_scene
from chamfer.scenes import preflight
from chamfer.scenes.forward_clutch import DEFAULTS, ForwardClutch, _quat_z, check_rings, lug_half_width, ring_boxes
from contact_probe import deepest_contact

ORIGIN = (0.55, 0.25, 0.40)


@pytest.fixture(scope="module")
def scene():
    return build_scene("forward_clutch", {}, 3, ORIGIN)


def ring_dofs(m, k):
    return [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"ring{k}_{a}")]
            for a in ("x", "y", "z", "yaw")]


def geoms_of(m, body):
    return preflight.collidable_geoms(m, [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body)])


def test_registry_and_seeded_rings():
    assert "forward_clutch" in FIXTURES
    a = build_scene("forward_clutch", {}, 7, ORIGIN).truth["rings"]
    b = build_scene("forward_clutch", {}, 7, ORIGIN).truth["rings"]
    c = build_scene("forward_clutch", {}, 8, ORIGIN).truth["rings"]
    assert len(a) == 5
    assert all(np.array_equal(x["offset"], y["offset"]) and x["phase"] == y["phase"] for x, y in zip(a, b))
    assert not any(np.array_equal(x["offset"], y["offset"]) for x, y in zip(a, c))
    offsets = [np.hypot(*r["offset"]) for s in range(10)
               for r in build_scene("forward_clutch", {}, s, ORIGIN).truth["rings"]]
    assert max(offsets) <= 0.0016 + 1e-12 and max(offsets) > 0.0012
    worst = build_scene("forward_clutch", {"min_offset": 0.0016}, 7, ORIGIN).truth["rings"]
    assert [np.hypot(*r["offset"]) for r in worst] == pytest.approx([0.0016] * 5)
    assert [r["top_z"] for r in a] == pytest.approx([0.40 - 0.006 * k for k in range(5)])
    with pytest.raises(KeyError):
        build_scene("forward_clutch", {"ringz": 4}, 0, ORIGIN)
    with pytest.raises(ValueError, match="divide"):
        build_scene("forward_clutch", {"ring_teeth": 5}, 0, ORIGIN)


def _hub_probe(p, centre, z, phase, dx=0.0, dy=0.0, turn=0.0, radius=None):
    """fcl objects for the pilot and the hub's teeth at (centre + (dx, dy)), turned by
    phase + turn, at height z (a slab 1 mm thick), built from the parameters alone."""
    r = p["hub_radius"] if radius is None else radius
    c = np.array([centre[0] + dx, centre[1] + dy])
    objs = [fcl.CollisionObject(fcl.Cylinder(r, 0.001), fcl.Transform(np.eye(3), np.array([*c, z])))]
    inner = p["hub_radius"] - 0.001
    half = 0.5 * (p["hub_radius"] + p["tooth_height"] - inner)
    for i in range(int(p["hub_teeth"])):
        a = phase + turn + 2 * math.pi * i / p["hub_teeth"]
        R = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
        pos = np.array([c[0] + (inner + half) * math.cos(a), c[1] + (inner + half) * math.sin(a), z])
        objs.append(fcl.CollisionObject(fcl.Box(2 * half, p["hub_tooth_width"], 0.001), fcl.Transform(R, pos)))
    return objs


def _blocked(m, d, ring_geoms, probe):
    req = fcl.CollisionRequest()
    return any(fcl.collide(a, preflight.fcl_object(m, d, g), req, fcl.CollisionResult())
               for a in probe for g in ring_geoms)


def test_a_ring_admits_the_hub_only_concentric_within_the_tolerance_and_in_phase(scene):
    m, p = scene.mj_model, scene.params
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    ring = scene.truth["rings"][1]
    teeth = geoms_of(m, "ring2")
    z = ring["top_z"] - 0.5 * p["ring_thickness"]
    probe = lambda **kw: _hub_probe(p, ring["centre"], z, ring["phase"], **kw)
    assert not _blocked(m, d, teeth, probe())                         # aligned: passes
    assert not _blocked(m, d, teeth, probe(dx=0.00018))               # within 0.23 mm
    for off in ({"dx": 0.00028}, {"dy": -0.00028}, {"dx": 0.0002, "dy": 0.0002}):
        assert _blocked(m, d, teeth, probe(**off)), off               # beyond: blocked
    assert _blocked(m, d, teeth, probe(turn=math.radians(1.0)))       # out of phase
    # the phase repeats every hub pitch (a lug fits any gap)
    assert not _blocked(m, d, teeth, probe(turn=2 * math.pi / p["hub_teeth"]))
    # the bore: a cylinder 0.23 mm wider than the pilot just fits, a wider one does not
    r = p["hub_radius"] + p["radial_clearance"]
    assert not _blocked(m, d, teeth, _hub_probe(p, ring["centre"], z, ring["phase"], radius=r - 2e-6)[:1])
    assert _blocked(m, d, teeth, _hub_probe(p, ring["centre"], z, ring["phase"], radius=r + 2e-5)[:1])


def test_clearance_claims_are_checked(scene):
    m, p = scene.mj_model, scene.params
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    check_rings(m, d, scene.truth, p)
    wrong = dict(p, radial_clearance=p["radial_clearance"] + 5e-5)  # claim a wider bore
    with pytest.raises(PreflightError, match="ring 1: bore"):
        check_rings(m, d, scene.truth, wrong)
    wrong = dict(p, tooth_clearance=p["tooth_clearance"] + 5e-5)
    with pytest.raises(PreflightError, match="lugs clear"):
        check_rings(m, d, scene.truth, wrong)
    # a jammed ring is built so, and checked so
    jam = build_scene("forward_clutch", {"jam_ring": 2}, 3, ORIGIN)
    assert [r["jammed"] for r in jam.truth["rings"]] == [False, True, False, False, False]
    truth = dict(jam.truth, rings=[dict(r, jammed=False) for r in jam.truth["rings"]])
    dj = mujoco.MjData(jam.mj_model)
    mujoco.mj_kinematics(jam.mj_model, dj)
    with pytest.raises(PreflightError, match="ring 2"):
        check_rings(jam.mj_model, dj, truth, jam.params)
    assert lug_half_width(p, -p["jam_interference"]) > lug_half_width(p, p["tooth_clearance"])


def test_only_relevant_pairs_are_tested(scene):
    """Ring teeth meet only the hub (PART_BIT); beds meet only shelves: nothing of the
    fixture is tested against the floor plane or another ring."""
    m = scene.mj_model
    hub = set(geoms_of(m, "hub"))
    for g in range(m.ngeom):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if "_lug" in name or "_root" in name:
            assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 8
        if name.endswith("_bed") or name.startswith("shelf"):
            assert m.geom_contype[g] == 2 and m.geom_conaffinity[g] == 2
    assert all(m.geom_contype[g] & 8 for g in hub)


def settle(m, d, seconds, before_step=None):
    for _ in range(int(seconds / m.opt.timestep)):
        if before_step:
            before_step(d)
        mujoco.mj_step(m, d)


def test_rings_rest_slide_to_their_limit_and_hold_under_load(scene):
    m = scene.mj_model
    d = mujoco.MjData(m)
    q0 = d.qpos.copy()
    settle(m, d, 0.3)
    for k in range(1, 6):
        drift = np.abs(d.qpos[ring_dofs(m, k)] - q0[ring_dofs(m, k)])
        assert drift.max() < 2e-5, f"ring {k} drifted {drift}"
    body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "ring2")
    jx = ring_dofs(m, 2)[0]
    moved = []
    for press in (0.0, 20.0):
        d = mujoco.MjData(m)

        def act(d):
            d.xfrc_applied[body, 0] = 4.0   # above an unloaded ring's friction (0.4 N)
            d.xfrc_applied[body, 2] = -press  # the hub's search press

        settle(m, d, 0.3, act)
        moved.append(d.qpos[jx] - q0[jx])
    limit = DEFAULTS["eccentricity"] - scene.truth["rings"][1]["offset"][0]
    assert moved[0] == pytest.approx(limit, abs=5e-5)    # slid to the housing's play, stopped
    assert abs(moved[1]) < 5e-5                          # pressed: friction holds it
    # and it turns freely when pushed about z, unloaded
    d = mujoco.MjData(m)
    settle(m, d, 0.2, lambda d: d.xfrc_applied.__setitem__((body, 5), 0.05))
    assert abs(d.qpos[ring_dofs(m, 2)[3]] - q0[ring_dofs(m, 2)[3]]) > 0.05


def test_display_meshes_stand_in_for_the_boxes(scene):
    """The hub and each ring show as their true outline (trimesh extrusions, visual
    only); the collision boxes they stand for are hidden (group 3), physics unchanged."""
    from chamfer.scenes.forward_clutch import hub_profile, ring_profile

    m, p = scene.mj_model, scene.params
    names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_MESH, i) for i in range(m.nmesh)]
    assert names == ["hub_teeth_mesh", "hub_pilot_mesh"] + [f"ring{k}_mesh" for k in range(1, 6)]
    for g in range(m.ngeom):
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0 and m.geom_group[g] == 1
        elif m.geom_contype[g] & 8 or m.geom_conaffinity[g] == 8:
            assert m.geom_group[g] == 3
    # the outlines: a ring is its disc less the bore between the lugs; a lug reaches the bore
    ring = ring_profile(p, lug_half_width(p, p["tooth_clearance"]))
    r_tip = p["hub_radius"] + p["radial_clearance"]
    assert ring.bounds[2] == pytest.approx(p["ring_outer_radius"], rel=1e-3)
    assert ring.distance(Point(0, 0)) == pytest.approx(r_tip, abs=2e-6)
    # each lug box stands where the outline shows a lug; between two lugs the bore is open
    lug_boxes = ring_boxes(p, lug_half_width(p, p["tooth_clearance"]))[::2]
    for (_, (x, y, _), a), (_, _, b) in zip(lug_boxes, lug_boxes[1:] + lug_boxes[:1]):
        assert ring.contains(Point(x, y))
        gap = 0.5 * (a + b) if b > a else 0.5 * (a + b + 2 * math.pi)
        assert not ring.contains(Point(math.hypot(x, y) * math.cos(gap), math.hypot(x, y) * math.sin(gap)))
    hub = hub_profile(p)
    assert hub.bounds[2] == pytest.approx(p["hub_radius"] + p["tooth_height"], abs=1e-6)
    assert hub.area == pytest.approx(math.pi * p["hub_radius"] ** 2
                                     + p["hub_teeth"] * p["hub_tooth_width"] * p["tooth_height"], rel=0.02)


def test_the_audit_measures_each_ring_from_the_hub_axis_where_it_passes(scene):
    """A hub tilted 1.5° (a light arm's give) down through the stack, every ring on its
    axis, is assembled though its tip lies 0.76 mm to the side of ring 1, 29 mm above;
    ring 1 moved 0.8 mm off that axis is not."""
    m, p, rings = scene.mj_model, scene.params, scene.truth["rings"]
    tilt = math.radians(1.5)
    axis = np.array([math.sin(tilt), 0.0, math.cos(tilt)])
    tip = np.array([*rings[-1]["centre"], rings[-1]["top_z"] - p["ring_thickness"] - 0.002])
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")

    def state(shift):
        d = mujoco.MjData(m)
        for k, ring in enumerate(rings, start=1):
            on_axis = tip + axis * (ring["top_z"] - tip[2]) / axis[2]
            qx, qy, _, _ = ring_dofs(m, k)
            d.qpos[qx], d.qpos[qy] = on_axis[:2] - ring["centre"] + (np.array([shift, 0.0]) if k == 1 else 0.0)
        mujoco.mj_kinematics(m, d)
        d.site_xpos[site] = tip   # the hub as the arm holds it
        d.site_xmat[site] = np.array([[math.cos(tilt), 0, math.sin(tilt)], [0, 1, 0],
                                      [-math.sin(tilt), 0, math.cos(tilt)]]).ravel()
        return d

    ok, why = scene.assembled(m, state(0.0))
    assert ok, why
    assert np.hypot(*(tip[:2] - (tip + axis * (rings[0]["top_z"] - tip[2]) / axis[2])[:2])) > 0.00073
    ok, why = scene.assembled(m, state(0.0008))
    assert not ok and "ring 1 0.80 mm off the hub's axis" in why, why


def test_the_pilot_flat_over_a_rings_lugs_meets_them_where_they_are(scene):
    """004 §4.3's search: the hub's pilot 0.1° off flat on the top ring, its bottom centre
    42 µm above the ring's top so its low rim is 6 µm into a lug, its axis 3.5 mm off the
    bore's centre (in the ring's frame; a pose from a systematic probe of seed 3's rings).
    At MuJoCo's default ccd tolerance the cylinder-box test reports a 1.33 mm penetration
    of the lug with a sideways normal; at the fixture's, the 6 µm."""
    p = DEFAULTS
    pilot_half = 0.5 * (p["pilot_length"] + 0.001)   # as add_hub makes it
    lugs = [type("Box", (), dict(half=h, centre=c, quat=_quat_z(yaw)))
            for h, c, yaw in ring_boxes(p, lug_half_width(p, p["tooth_clearance"]))]
    deepest = deepest_contact(
        lugs, p["hub_radius"], pilot_half,
        [0.0023317360659145542, -0.0026651875178243445, 0.0015423575663468525,
         0.687802428667868, -0.0004172387655469248, 0.0007664562405483281, -0.7258974153248007])
    assert deepest(deepest.default) < -0.001                  # MuJoCo's default: the false contact
    assert -1e-5 < deepest(ForwardClutch.ccd_tolerance) < 0   # the fixture's: microns into the lug
    assert scene.mj_model.opt.ccd_tolerance == ForwardClutch.ccd_tolerance


def test_the_hub_teeth_lead_in_chamfers_reach_the_tooth_bottom_and_sides(scene):
    """Each hub tooth's 45° lead-ins (004 §4.3: chamfered teeth find the ring's gaps):
    the square turned about the radial axis at each lower side edge reaches the tooth's
    bottom and its side, neither below nor outside, at the tooth's radius."""
    m = scene.mj_model
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)

    def corners(name):
        g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name)
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
        return d.geom_xpos[g] + (signs * m.geom_size[g]) @ d.geom_xmat[g].reshape(3, 3).T

    for i in range(int(scene.params["hub_teeth"])):
        body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"hub_tooth{i}_body")
        axes = d.geom_xmat[body].reshape(3, 3)            # radial, tangential, z of the tooth
        tooth = (corners(f"hub_tooth{i}_body") - d.geom_xpos[body]) @ axes
        tip = (corners(f"hub_tooth{i}_tip") - d.geom_xpos[body]) @ axes
        for side, name in ((-1, "a"), (1, "b")):
            ch = (corners(f"hub_tooth{i}_chamfer{name}") - d.geom_xpos[body]) @ axes
            assert ch[:, 2].min() == pytest.approx(tip[:, 2].min(), abs=1e-9)     # to the bottom
            outer = (side * ch[:, 1]).max()
            assert outer == pytest.approx(tooth[:, 1].max(), abs=1e-9)            # to the side
            assert np.mean(ch[:, 0]) == pytest.approx(0.0, abs=1e-9)               # the tooth's radius



def test_the_hub_is_long_enough_for_the_stack_with_20_mm_above_ring_1(scene):
    """hub_length 0 (the default): the hub reaches the housing floor below the last ring
    and stands 20 mm above the top one; its tool point is that far below the mount."""
    p = scene.params
    assert p["hub_length"] == pytest.approx(p["rings"] * p["ring_pitch"] + 0.020, abs=1e-12)
    m = scene.mj_model
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")
    assert m.site_pos[site][2] == pytest.approx(-p["hub_length"], abs=1e-12)
