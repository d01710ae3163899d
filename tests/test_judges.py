"""Tests of the code that decides whether other code is right: the scenario checker, the
guard-overlap analysis, the skills' attractor velocities, the units table and history
depth in the executor. Fast unit tests, no physics: these are what the mutation run
(tools/mutation.py) leans on."""

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from chamfer.automata import units
from chamfer.automata.compiler import compile_task
from chamfer.automata.determinism import may_both_hold
from chamfer.automata.executor import Executor
from chamfer.automata.expressions import compile_expr
from chamfer.automata.loader import load_task
from chamfer.automata.schema import Expect
from chamfer.signal_stage import SignalStage
from chamfer.scenarios import audit_problems, is_subsequence, unmet
from chamfer.skills import REGISTRY

REPO_TASKS = Path(__file__).parent.parent / "tasks"

# -- the scenario checker -------------------------------------------------------------


def _result(outcome="accept", sim_time=2.0, peak=20.0, visited=("approach", "search", "accept"),
            events=("contact",), fault=None, seed=1):
    return SimpleNamespace(outcome=outcome, fault=fault, sim_time=sim_time, peak_force=peak,
                           visited=list(visited), events=[{"name": e} for e in events], seed=seed)


@pytest.mark.parametrize("wanted, seen, ok", [
    ([], [], True),
    ([], ["a"], True),
    (["a"], [], False),
    (["a", "b"], ["a", "b"], True),
    (["a", "b"], ["a", "x", "b"], True),
    (["b", "a"], ["a", "b"], False),              # order matters
    (["a", "a"], ["a"], False),                   # a repeated state needs two visits
    (["a", "a"], ["a", "b", "a"], True),
    (["a", "b", "a"], ["a", "a", "b"], False),
    (["a", "b", "a"], ["a", "b", "b", "a"], True),
    (["b"], ["a", "b", "c"], True),
    (["c", "c"], ["c", "a", "b"], False),
])
def test_is_subsequence(wanted, seen, ok):
    assert is_subsequence(wanted, seen) is ok


def test_is_subsequence_matches_a_name_against_a_nested_path():
    assert is_subsequence(["spiral", "insert"], ["search", "search.spiral", "insert"])
    assert not is_subsequence(["spiral"], ["search", "search.spiralling"])
    assert not is_subsequence(["search.spiral"], ["spiral"])


def test_unmet_passes_a_run_as_expected():
    ex = Expect(outcome="accept", time_below=3.0, peak_force_below=30.0,
                visited=["approach", "accept"], events=["contact"])
    assert unmet(ex, _result()) == []
    assert unmet(Expect(), _result(outcome="fault")) == []    # nothing expected


@pytest.mark.parametrize("field, value, result, words", [
    ("outcome", "accept", dict(outcome="fault", fault="contact force 250 N"), "outcome fault"),
    ("outcome", "fault", dict(outcome="accept"), "expected fault"),
    ("time_below", 2.0, dict(sim_time=2.0), "took 2.00 s"),         # the bound is strict
    ("time_below", 2.0, dict(sim_time=2.5), "expected below 2 s"),
    ("peak_force_below", 20.0, dict(peak=20.0), "peak force 20.0 N"),
    ("peak_force_below", 20.0, dict(peak=35.2), "expected below 20 N"),
    ("visited", ["search", "approach"], dict(), "in that order"),
    ("visited", ["insert"], dict(), "expected ['insert']"),
    ("events", ["found_hole"], dict(), "'found_hole' never fired"),
])
def test_unmet_reports_each_kind_of_expectation(field, value, result, words):
    ex = Expect(**{field: value})
    problems = unmet(ex, _result(**result))
    assert len(problems) == 1 and words in problems[0], problems


def test_unmet_just_inside_the_bounds_passes():
    ex = Expect(time_below=2.0, peak_force_below=20.0)
    assert unmet(ex, _result(sim_time=1.999, peak=19.99)) == []


def test_unmet_reports_every_problem_at_once():
    ex = Expect(outcome="accept", time_below=1.0, peak_force_below=1.0, visited=["insert"],
                events=["x", "y"])
    assert len(unmet(ex, _result(outcome="fault"))) == 6


def test_exact_visited_fails_on_a_detour():
    ex = Expect(visited=["approach", "search", "accept"], exact=True)
    assert unmet(ex, _result()) == []
    detour = _result(visited=["approach", "search", "recover", "search", "accept"])
    assert unmet(Expect(visited=["approach", "search", "accept"]), detour) == []  # subsequence
    problems = unmet(ex, detour)
    assert len(problems) == 1 and "exactly" in problems[0]
    assert unmet(ex, _result(visited=["approach", "search"])) != []          # one short
    assert unmet(ex, _result(visited=["approach", "search", "accept", "x"])) != []


def test_exact_per_robot_beside_a_per_robot_visited_list_judges_each_robot_by_its_own():
    """``exact: {adeptone: true, kinova: false}`` beside ``visited: {adeptone: [...],
    kinova: [...]}`` (the loader's form, tests/test_automata_loader.py): on the AdeptOne a
    detour fails its whole path; on the Kinova the same detour passes its subsequence,
    and a run missing one of its states fails it."""
    ade, kin = ["approach", "search", "insert", "accept"], ["search", "accept"]
    ex = Expect(outcome="accept", visited=ade, exact=True,
                per_robot={"visited": {"adeptone": ade, "kinova": kin},
                           "exact": {"adeptone": True, "kinova": False}})
    detour = _result(visited=["approach", "search", "recover", "search", "insert", "accept"])
    assert unmet(ex.on("adeptone"), _result(visited=ade)) == []
    problems = unmet(ex.on("adeptone"), detour)
    assert len(problems) == 1 and "expected exactly" in problems[0]
    assert unmet(ex.on("kinova"), detour) == []
    problems = unmet(ex.on("kinova"), _result(visited=["approach", "insert", "accept"]))
    assert len(problems) == 1 and "in that order" in problems[0]


# multi_tier seed 1 on the AdeptOne (`chamfer run tasks/multi_tier.yaml --scenario nominal
# --json`): every layer's search starts afresh, no suspended search resumed
MULTI_TIER_NOMINAL_SEED_1 = [
    "approach", "search", "search.search_initialisation", "search.rectangular_search", "move",
    "search", "search.boundary_location", "search.boundary_location.to_xmax",
    "search.boundary_location.to_xmin", "search.boundary_location.to_ymax",
    "search.boundary_location.to_ymin", "search.search_initialisation",
    "search.rectangular_search", "move", "move",
    "search", "search.search_initialisation", "search.rectangular_search", "move",
    "search", "search.search_initialisation", "search.rectangular_search", "move", "move", "accept"]


def test_multi_tier_false_found_hole_expectation_fails_a_nominal_path():
    """The old subsequence list of multi_tier's `false found hole` also held on a run with
    no false found hole at all; the exact path (004 Fig. 5.11: layer -= 1, the suspended
    search resumed without its initialisation) fails it, and fails one more recovery."""
    task = load_task(REPO_TASKS / "multi_tier.yaml")
    ex = next(s for s in task.scenarios if s.name == "false found hole").expect.on("adeptone")
    nominal = _result(visited=MULTI_TIER_NOMINAL_SEED_1)
    old = Expect(visited=["search.rectangular_search", "move", "search.rectangular_search", "move", "accept"])
    assert unmet(old, nominal) == []
    assert ex.exact and any("exactly" in p for p in unmet(ex, nominal))
    resumed = MULTI_TIER_NOMINAL_SEED_1[:14] + ["search", "search.rectangular_search", "move"] \
        + MULTI_TIER_NOMINAL_SEED_1[14:]
    assert unmet(ex, _result(visited=resumed)) == []      # the path seed 1 takes with the dropout
    twice = resumed[:17] + ["search", "search.rectangular_search", "move"] + resumed[17:]
    assert unmet(ex, _result(visited=twice)) != []
    nominal_sc = next(s for s in task.scenarios if s.name == "nominal")   # its seeds' own paths
    held = nominal_sc.expect.on("adeptone")
    assert held.paths[1] == MULTI_TIER_NOMINAL_SEED_1
    assert unmet(Expect(visited=nominal_sc.expect.visited), _result(visited=resumed)) == []  # the old list
    assert any("seed 1's path" in p for p in unmet(held, _result(visited=resumed, seed=1)))

def test_paths_hold_each_seed_to_its_own_whole_path():
    one, two = ["approach", "search", "insert", "accept"], ["approach", "accept"]
    ex = Expect(visited=["approach", "accept"], paths={1: one, 2: two})
    assert unmet(ex, _result(visited=one, seed=1)) == [] and unmet(ex, _result(visited=two, seed=2)) == []
    problems = unmet(ex, _result(visited=two, seed=1))         # another seed's path is not seed 1's
    assert len(problems) == 1 and "seed 1's path" in problems[0]
    assert unmet(ex, _result(visited=one, seed=2)) != []
    assert unmet(ex, _result(visited=one[:3] + one[1:], seed=1)) != []   # one more search
    assert unmet(ex, _result(visited=one[:-1], seed=1)) != []            # one short
    assert unmet(ex, _result(visited=["approach", "x", "accept"], seed=3)) == []  # no path given: visited only
    assert unmet(ex, _result(visited=["approach", "x"], seed=3)) != []


def test_sun_gear_nominal_paths_fail_a_false_mesh_the_old_list_passed():
    """sun_gear's nominal seeds take two paths, so one exact list cannot hold them; the
    old subsequence [approach, accept] passed a false mesh's recovery on every seed,
    each seed's own path fails it."""
    sc = next(s for s in load_task(REPO_TASKS / "sun_gear.yaml").scenarios if s.name == "nominal")
    old = Expect(visited=["approach", "accept"])
    recovery = ["approach", "hunt", "insert", "hunt", "insert", "accept"]   # the false contact's path
    for robot in ("adeptone", "kinova"):              # traced on each: the same paths
        ex = sc.expect.on(robot)
        assert sorted(ex.paths) == sc.seeds and ex.paths[2] == ["approach", "accept"]
        for seed in sc.seeds:
            assert unmet(old, _result(visited=recovery, seed=seed)) == []
            assert any("exactly" in p for p in unmet(ex, _result(visited=recovery, seed=seed)))
            assert unmet(ex, _result(visited=ex.paths[seed], seed=seed)) == []
        assert any("seed 2's path" in p for p in unmet(ex, _result(visited=ex.paths[1], seed=2)))


@pytest.mark.parametrize("name", ["floating_ring", "round_peg_bushing"])
def test_an_examples_kinova_nominal_is_exact_where_its_adeptone_seeds_have_paths(name):
    """The AdeptOne's seeds 2 (and 5) leave the insert once; the Kinova's all take the one
    path, so there the list is exact and that false found hole's path fails it."""
    sc = next(s for s in load_task(REPO_TASKS.parent / "examples" / f"{name}.yaml").scenarios
              if s.name == "nominal")
    ada, kin = sc.expect.on("adeptone"), sc.expect.on("kinova")
    detour = ada.paths[2]
    assert detour == ["approach", "search", "insert", "search", "insert", "accept"]
    assert unmet(ada, _result(visited=detour, seed=2)) == []
    assert kin.exact and not kin.paths and any("exactly" in p for p in unmet(kin, _result(visited=detour, seed=2)))
    assert unmet(kin, _result(visited=kin.visited, seed=2)) == []


def test_keyed_maze_nominal_paths_fail_a_missed_backtrack_the_old_list_passed():
    """Seed 3 backtracks once (up into the C above a DS, half a turn, down its other
    slot; 004 §5.6), seed 5 does not: the old list passed seed 3 without its backtrack,
    seed 3's own path fails it."""
    sc = next(s for s in load_task(REPO_TASKS / "keyed_maze.yaml").scenarios if s.name == "nominal")
    ex = sc.expect.on("adeptone")
    no_backtrack = ex.paths[5]
    assert any(p.startswith("backtrack") for p in ex.paths[3])
    assert not any(p.startswith("backtrack") for p in no_backtrack)
    assert unmet(Expect(visited=sc.expect.visited), _result(visited=no_backtrack, seed=3)) == []
    assert any("seed 3's path" in p for p in unmet(ex, _result(visited=no_backtrack, seed=3)))


@pytest.mark.parametrize("name", ["multi_tier", "keyed_maze"])
def test_the_kinovas_nominal_paths_fail_a_detour_the_old_list_passed(name):
    """Traced on the Kinova, each seed's whole path is its own (none is the AdeptOne's):
    one more move before the accept (a layer dropped through again) and another seed's
    path pass the old subsequence and fail the seed's path."""
    sc = next(s for s in load_task(REPO_TASKS / f"{name}.yaml").scenarios if s.name == "nominal")
    kin, ada = sc.expect.on("kinova"), sc.expect.on("adeptone")
    old = Expect(visited=sc.expect.visited)
    assert sorted(kin.paths) == sc.seeds and all(kin.paths[s] != ada.paths[s] for s in sc.seeds)
    for i, seed in enumerate(sc.seeds):
        own, other = kin.paths[seed], kin.paths[sc.seeds[i - 1]]
        assert unmet(kin, _result(visited=own, seed=seed)) == []
        for detour in (own[:-1] + ["move"] + own[-1:], other):
            assert unmet(old, _result(visited=detour, seed=seed)) == []
            assert any(f"seed {seed}'s path" in p for p in unmet(kin, _result(visited=detour, seed=seed)))


def test_audit_problems_read_the_truth_never_the_program():
    ok, bad = (True, "peg tip 5.0 mm deep"), (False, "peg tip 12.0 mm above the plate top")
    assert audit_problems("accept", ok) == []
    assert audit_problems("fault", bad) == []
    assert audit_problems("accept", None) == []                 # fixture declares none
    assert "false accept" in audit_problems("accept", bad)[0]
    assert "hidden success" in audit_problems("fault", ok)[0]
    assert audit_problems("timeout", ok) == []                  # only accept and fault judged


# -- guard overlap (nondeterminism) ---------------------------------------------------

NAMES = {"z0": "length", "z": "length", "layer": "number", "kind": "str", "found": "bool"}


def _overlap(a, b):
    return may_both_hold(compile_expr(a, NAMES), compile_expr(b, NAMES))


@pytest.mark.parametrize("a, b, overlap", [
    ("z0 == 7 mm", "z0 == 7 mm", True),           # the same point twice
    ("z0 <= 7 mm", "z0 >= 7 mm", True),           # closed ends meet at 7 mm
    ("z0 < 7 mm", "z0 >= 7 mm", False),
    ("z0 <= 7 mm", "z0 > 7 mm", False),
    ("z0 < 7 mm", "z0 > 7 mm", False),
    ("z0 == 7 mm", "z0 < 7 mm", False),
    ("z0 == 7 mm", "z0 <= 7 mm", True),
    ("z0 == 7 mm", "z0 >= 7 mm", True),
    ("z0 == 7 mm", "z0 > 7 mm", False),
    ("z0 == 7 mm", "z0 != 7 mm", False),
    ("z0 == 7 mm", "z0 == 8 mm", False),
    ("z0 < 7 mm", "z0 < 3 mm", True),
    ("z0 > 7 mm", "z0 < 8 mm", True),
    ("z0 > 8 mm", "z0 < 7 mm", False),
    ("7 mm <= z0", "z0 <= 7 mm", True),           # constant on the left, flipped
    ("7 mm < z0", "z0 <= 7 mm", False),
    ("z0 - z > 6 mm", "z0 - z < 6 mm", False),
    ("z0 - z >= 6 mm", "z0 - z <= 6 mm", True),
    ("z0 > z", "z0 < z", False),                  # two names: (z0 - z) against 0
    ("z0 >= z", "z0 <= z", True),
    ("not (z0 < 7 mm)", "z0 < 7 mm", False),
    ("not (z0 <= 7 mm)", "z0 >= 7 mm", True),
    ("z0 < 7 mm or layer == 2", "z0 >= 7 mm", True),
    ("z0 < 7 mm and layer == 2", "z0 >= 7 mm or layer == 3", False),
    ("kind == 'ring'", "kind == 'gear'", False),
    ("kind == 'ring'", "kind != 'ring'", False),
    ("kind == 'ring'", "kind != 'gear'", True),
    ("found", "not found", False),
    ("found", "found and layer > 1", True),
    ("layer != 2", "layer == 2", False),
    ("layer != 2", "layer == 3", True),
    ("layer != 2", "layer == 1", True),           # both sides of the excluded point
    ("z0 > -7 mm", "z0 < -8 mm", False),          # negative constants
    ("z0 >= -7 mm", "z0 <= -7 mm", True),
    ("-7 mm < z0", "z0 < -7 mm", False),
    ("found == true", "found == false", False),   # the language's boolean names
    ("found == true", "found", True),
    ("3 < layer < 5", "layer >= 5", False),
    ("3 < layer <= 5", "layer >= 5", True),
])
def test_guard_overlap_at_interval_ends_and_equalities(a, b, overlap):
    assert _overlap(a, b) is overlap
    assert _overlap(b, a) is overlap              # symmetric


def test_no_guard_overlaps_everything():
    g = compile_expr("z0 < 7 mm", NAMES)
    assert may_both_hold(None, g) and may_both_hold(g, None) and may_both_hold(None, None)


# -- skills: the attractor's velocity is its position's derivative ------------------

_VALUES = {"length": 0.01, "angle": 0.4, "force": 10.0, "axis_force": 10.0, "speed": 0.01, "angular_speed": 0.5,
           "number": 2.0, "time": 1.0, "direction": "+x", "axis": "z"}


def _skill(cls):
    required = {k: _VALUES[p.quantity] for k, p in cls.params.items() if p.default is None}
    return cls(**required)


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_attractor_velocity_is_the_derivative_of_its_pose(name):
    """Over 3 s of every skill (its required parameters at plain values): where the pose
    moves smoothly, the velocity it reports is the central difference of its pose (a
    sign or a factor wrong in a feed-forward velocity fails this)."""
    skill = _skill(REGISTRY[name])
    dt = 1e-3
    skill.start(np.array([0.002, -0.001, 0.03, 0.2]), 0.0)
    poses, vels = [], []
    for k in range(1, 3001):
        p, v = skill.update(k * dt)
        poses.append(np.array(p, float))
        vels.append(np.array(v, float))
        if skill.done:
            break
    P, V = np.array(poses), np.array(vels)
    fd = (P[2:] - P[:-2]) / (2 * dt)
    v = V[1:-1]
    # smooth stretches only: where the reported velocity does not jump between the two
    # neighbours (reversals, corners, arrivals and the ends of legs do)
    jump = np.abs(V[2:] - V[:-2])
    smooth = np.all(jump <= 0.05 * np.abs(v) + 1e-9, axis=1)
    assert smooth.mean() > 0.8, f"{name}: too few smooth samples"
    err = np.abs(fd - v)[smooth]
    scale = np.abs(v)[smooth] + np.abs(fd)[smooth]
    assert np.all(err <= 0.02 * scale + 1e-6), (name, float(err.max()))


def test_spiral_velocity_points_along_its_path_outward():
    s = REGISTRY["spiral"](clearance=0.003, max_radius=0.02)
    s.start(np.zeros(4), 0.0)
    for k in range(1, 1500):
        p, v = s.update(k * 1e-3)
    assert p[:2] @ v[:2] > 0          # moving away from the centre
    assert np.hypot(*v[:2]) == pytest.approx(0.01, rel=1e-6)


# -- units ----------------------------------------------------------------------------

# every unit of automata/units.py: its SI factor and kind, written down independently
SI = {"m": (1, "length"), "cm": (0.01, "length"), "mm": (0.001, "length"), "um": (1e-6, "length"),
      "rad": (1, "angle"), "deg": (math.pi / 180, "angle"),
      "s": (1, "time"), "ms": (1e-3, "time"), "us": (1e-6, "time"), "min": (60, "time"),
      "N": (1, "force"), "kN": (1000, "force"), "N*m": (1, "torque"), "N*mm": (1e-3, "torque"),
      "m/s": (1, "speed"), "mm/s": (1e-3, "speed"), "cm/s": (1e-2, "speed"),
      "rad/s": (1, "angular_speed"), "deg/s": (math.pi / 180, "angular_speed"),
      "N/m": (1, "stiffness"), "N/mm": (1000, "stiffness"), "N*m/rad": (1, "rot_stiffness"),
      "N*s/m": (1, "damping"), "N*m*s/rad": (1, "rot_damping"),
      "kg": (1, "mass"), "g": (1e-3, "mass"), "Hz": (1, "frequency"), "kHz": (1000, "frequency"),
      "kg/m^3": (1, "density"), "g/cm^3": (1000, "density")}


def test_the_units_table_is_the_one_written_here():
    assert set(units.UNITS) == set(SI)


@pytest.mark.parametrize("unit", sorted(SI))
def test_every_unit_converts_to_si(unit):
    factor, kind = SI[unit]
    q = units.parse_quantity(f"2.5 {unit}")
    assert q.value == pytest.approx(2.5 * factor, rel=1e-12)
    assert q.kind == kind and q.unit == unit
    assert units.parse_value(f"-4 {unit}", kind) == pytest.approx(-4 * factor, rel=1e-12)


def test_unit_spellings_and_errors():
    assert units.parse_quantity("30 N·m").value == 30.0
    assert units.parse_quantity("5 µm").value == pytest.approx(5e-6)
    assert units.parse_quantity("1e3 mm").value == pytest.approx(1.0)
    assert units.parse_quantity(".5 s").value == 0.5
    assert units.parse_quantity(7) == units.Quantity(7.0, "number", "")
    assert units.parse_value(0, "force") == 0.0                  # a bare zero fits anything
    for bad in ("", "N", "3 parsecs", "3 N m", True, None, [3]):
        with pytest.raises(units.UnitError):
            units.parse_quantity(bad)
    with pytest.raises(units.UnitError, match="x stiffness expects N/m, got mm"):
        units.parse_value("3 mm", "stiffness", "x stiffness")
    with pytest.raises(units.UnitError, match="a plain number"):
        units.parse_value(3, "force")


@pytest.mark.parametrize("kind, axis, expect", [
    ("length", "rz", "angle"), ("force", "rx", "torque"), ("speed", "ry", "angular_speed"),
    ("stiffness", "rz", "rot_stiffness"), ("damping", "rz", "rot_damping"),
    ("length", "z", "length"), ("number", "rz", "number"), ("force", "r", "force"),
])
def test_axis_kind(kind, axis, expect):
    assert units.axis_kind(kind, axis) == expect


# -- history depth ------------------------------------------------------------------

HISTORY = """
robot: adeptone
controller:
  type: nac
  stiffness: {x: 2000 N/m, y: 2000 N/m, z: 2000 N/m, rz: 20 N*m/rad}
  damping: {x: 300 N*s/m, y: 300 N*s/m, z: 600 N*s/m, rz: 2 N*m*s/rad}
detectors:
  tick:  {after: 10 ms}
  away:  {signal: fz, above: 8 N}
  back:  {signal: fz, below: -8 N}
initial: work
states:
  work:
    initial: a
    states:
      a:
        initial: a1
        states:
          a1:
            transitions:
              - {on: tick, to: a2}
          a2: {}
      b: {}
    transitions:
      - {on: away, to: pause}
  pause:
    transitions:
      - {on: back, to: work, HOW}
  accept: {final: true}
  fault: {final: true}
"""


@pytest.mark.parametrize("how, expect", [
    ("history: deep", "work.a.a2"),       # the leaf it left
    ("resume: true", "work.a.a2"),        # resume is deep history
    ("history: shallow", "work.a.a1"),    # the child it left (a), entered afresh
    ("", "work.a.a1"),                    # no history: from the start
])
def test_history_depth(tmp_path, how, expect):
    path = tmp_path / "history.yaml"
    path.write_text(HISTORY.replace(", HOW", f", {how}" if how else ""))
    ex = Executor(compile_task(load_task(path)), ("x", "y", "z", "rz"))
    sb = SignalStage(("x", "y", "z", "rz"))
    pose = np.zeros(4)
    t = 0.0

    def run(seconds, fz):
        nonlocal t
        for _ in range(int(round(seconds / 1e-3))):
            t = round(t + 1e-3, 9)
            ex.tick(sb.update(t, pose, np.zeros(4), [0, 0, fz, 0, 0, 0]), pose)

    ex.start(sb.update(0.0, pose, np.zeros(4), np.zeros(6)), pose)
    run(0.05, 0.0)
    assert ex.state == "work.a.a2"
    run(0.02, 10.0)
    assert ex.state == "pause"
    run(0.005, -10.0)
    assert ex.state == expect
