"""Cheap tests for the held-out one-line bugs the suite let through (docs/testing.md,
"Held-out bugs"): each fails on its bug and passes on the code. Unit tests, no physics
(milliseconds each)."""

from types import SimpleNamespace

import numpy as np
import pytest

from chamfer.automata.determinism import may_both_hold
from chamfer.automata.expressions import MAX_ITEMS, MAX_POW_EXPONENT, LimitError, _add, _pow, compile_expr
from chamfer.scenarios import is_path, is_subsequence

from test_automata_detectors import feed, make


# -- the scenario checker: a name matches a path's last part, not any suffix ----------
def test_a_visited_name_is_not_matched_by_a_state_whose_name_ends_with_it():
    assert not is_subsequence(["spiral"], ["approach", "twist_spiral"])
    assert not is_path(["approach", "spiral"], ["approach", "twist_spiral"])
    assert is_subsequence(["spiral"], ["approach", "search.spiral"])


# -- guard overlap: a negated comparison keeps its endpoint on the other side ---------
NAMES = {"z0": "length"}


@pytest.mark.parametrize("a, b", [
    ("not (z0 < 7 mm)", "z0 <= 7 mm"),   # z0 >= 7 mm: both hold at 7 mm
    ("not (z0 > 7 mm)", "z0 >= 7 mm"),   # z0 <= 7 mm
])
def test_a_negated_strict_comparison_includes_its_endpoint(a, b):
    ga, gb = compile_expr(a, NAMES), compile_expr(b, NAMES)
    assert may_both_hold(ga, gb) and may_both_hold(gb, ga)


# -- detectors: an edge fires once per crossing of falls_from -------------------------
def test_an_edge_fires_again_only_after_the_signal_has_risen_past_falls_from_again():
    d = make("{edge: fz, falls_from: 8 N, to: 2 N}")
    # above 8, drop (fires), back to 3 N (not above 8: not re-armed), drop again: no event
    assert feed(d, "fz", [10, 1, 3, 1]) == [False, True, False, False]
    # past 8 N again: armed, and the next drop fires
    assert feed(d, "fz", [10, 1, 9, 5, 1]) == [False, True, False, False, True]


@pytest.mark.parametrize("hold, fired", [("", [False, True, False, True]),
                                         (", hold: 2 ms", [False, False, False, True, False, False, False, True])])
def test_an_edge_re_armed_fires_on_the_very_next_ticks_fall(hold, fired):
    """Re-armed (back above falls_from) and below ``to`` on the next tick: a new edge, whose
    hold starts on that tick, as the first one's did."""
    d = make("{edge: fz, falls_from: 8 N, to: 2 N%s}" % hold)
    fz = [10, 1, 9, 1] if not hold else [10, 1, 1, 1, 9, 1, 1, 1]
    assert feed(d, "fz", fz) == fired


# -- the restricted evaluator's run-time limits ---------------------------------------
def test_an_exponent_beyond_the_limit_is_refused_either_sign():
    assert _pow(2.0, -MAX_POW_EXPONENT) == 2.0 ** -MAX_POW_EXPONENT
    for b in (MAX_POW_EXPONENT + 1, -MAX_POW_EXPONENT - 1):
        with pytest.raises(LimitError, match="exponent"):
            _pow(0.5, b)


def test_a_list_sum_may_reach_max_items_and_no_more():
    assert len(_add((0.0,) * (MAX_ITEMS - 1), (1.0,))) == MAX_ITEMS
    with pytest.raises(LimitError, match=f"list longer than {MAX_ITEMS} items"):
        _add((0.0,) * MAX_ITEMS, (1.0,))


# -- the audit's truths: the fixtures' "assembled" --------------------------------------
def test_a_peg_beside_the_hole_within_the_two_radii_is_not_in_it():
    from chamfer.scenes.peg_in_hole import INSERTED, SLACK, in_hole

    hole, peg, top = 0.0200, 0.0193, 0.05
    clearance = 0.5 * (hole - peg)
    inside = (clearance + 0.5 * SLACK, 0.0, top - 2 * INSERTED)
    beside = (clearance + 2 * SLACK, 0.0, top - 2 * INSERTED)   # well within (hole + peg) / 2
    resting = (0.0, 0.0, top - 0.5 * INSERTED)                 # on the rim's height, centred
    assert in_hole(inside, (0.0, 0.0), top, hole, peg, "the plate")[0]
    assert not in_hole(beside, (0.0, 0.0), top, hole, peg, "the plate")[0]
    assert not in_hole(resting, (0.0, 0.0), top, hole, peg, "the plate")[0]


def test_a_sun_gear_above_the_planets_is_not_meshed(monkeypatch):
    import chamfer.scenes.sun_gear as sg

    face, top = 0.010, 0.05
    sun = SimpleNamespace(p={"sun_face_width": face, "radial_play": 2e-4})
    truth = {"top_z": top, "gear_centre": (0.0, 0.0, top)}
    for z, meshed in ((top - 0.9 * face, True), (top - 0.5 * face, False), (top + 0.9 * face, False)):
        monkeypatch.setattr(sg, "tool_point", lambda m, d, z=z: np.array([0.0, 0.0, z]))
        ok, why = sg.SunGear.assembled(sun, None, None, truth)
        assert bool(ok) is meshed, (z, why)
