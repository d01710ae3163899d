"""check_determinism over many transitions: the interval sweep that keeps it n log n
(``_candidate_pairs``, used from eight transitions on one event) must still find every
pair whose guards can both hold, and the check must honour priorities. Guards compiled
from text, transitions as plain records: no loader, no physics."""

import itertools
import random
from types import SimpleNamespace

import pytest

from chamfer.automata.determinism import _candidate_pairs, _dnf_of, _overlap, check_determinism
from chamfer.automata.errors import TaskError
from chamfer.automata.expressions import compile_expr
from chamfer.automata.schema import Loc

NAMES = {"z": "length", "z0": "length", "layer": "number", "kind": None, "found": None}


def _tr(guard, line, on="contact", priority=None):
    g = compile_expr(guard, NAMES) if guard is not None else None
    return SimpleNamespace(on=on, guard=g, priority=priority, loc=Loc("t.yaml", line, 7))


def _task(*trs, name="search"):
    st = SimpleNamespace(name=name, transitions=list(trs))
    return SimpleNamespace(all_states=lambda: {name: st})


def _overlapping(trs):
    dnfs = [_dnf_of(t.guard) for t in trs]
    return dnfs, {(i, j) for i, j in itertools.combinations(range(len(trs)), 2)
                  if _overlap(dnfs[i], dnfs[j])}


def _guard(rng):
    lo = rng.randint(-20, 20)
    hi = lo + rng.randint(0, 6)
    kind = rng.choice(["range", "eq", "below", "above", "ne", "or"])
    if kind == "range":
        return f"layer {rng.choice(['>', '>='])} {lo} and layer {rng.choice(['<', '<='])} {hi}"
    if kind == "eq":
        return f"layer == {lo}"
    if kind == "below":
        return f"layer {rng.choice(['<', '<='])} {lo}"
    if kind == "above":
        return f"layer {rng.choice(['>', '>='])} {lo}"
    if kind == "ne":
        return f"layer != {lo}"
    return f"layer == {lo} or layer == {hi}"


@pytest.mark.parametrize("seed", range(40))
def test_the_sweep_finds_every_overlapping_pair(seed):
    rng = random.Random(seed)
    trs = [_tr(_guard(rng), k + 1) for k in range(rng.randint(8, 24))]
    dnfs, truth = _overlapping(trs)
    found = {p for p in _candidate_pairs(trs, dnfs) if _overlap(dnfs[p[0]], dnfs[p[1]])}
    assert found == truth
    assert all(i < j for i, j in _candidate_pairs(trs, dnfs))


def test_the_sweep_compares_only_neighbours_on_a_ladder_of_layers():
    trs = [_tr(f"layer == {k}", k + 1) for k in range(40)]
    pairs = list(_candidate_pairs(trs, [_dnf_of(t.guard) for t in trs]))
    assert len(pairs) < 40                    # not the 780 of every pair
    check_determinism(_task(*trs))             # and none of them overlaps


def test_touching_intervals_in_a_long_ladder_are_found():
    trs = [_tr(f"layer >= {k} and layer <= {k + 2}", k + 1) for k in range(0, 20, 2)]
    trs.append(_tr("layer >= 30 and layer <= 31", 30))
    dnfs, truth = _overlapping(trs)
    assert truth == {(i, i + 1) for i in range(9)}
    with pytest.raises(TaskError) as e:
        check_determinism(_task(*trs))
    assert e.value.line == 3          # the second of the first pair (lines 1 and 3)


def test_one_unreadable_guard_among_many_is_compared_with_all():
    trs = [_tr(f"layer == {k}", k + 1) for k in range(10)] + [_tr("found", 11)]
    dnfs = [_dnf_of(t.guard) for t in trs]
    pairs = set(_candidate_pairs(trs, dnfs))
    assert {(k, 10) for k in range(10)} <= pairs
    with pytest.raises(TaskError):
        check_determinism(_task(*trs))


def test_a_guard_on_another_term_is_compared_with_all():
    trs = [_tr(f"layer == {k}", k + 1) for k in range(9)] + [_tr("z0 > 3 mm", 10)]
    with pytest.raises(TaskError) as e:
        check_determinism(_task(*trs))
    assert e.value.line == 10


def test_the_error_names_the_state_the_event_both_lines_and_why():
    with pytest.raises(TaskError) as e:
        check_determinism(_task(_tr("z0 < 7 mm", 4), _tr("z0 <= 7 mm and z0 > 1 mm", 9)))
    assert (e.value.line, e.value.col) == (9, 7)
    msg = str(e.value)
    assert "state 'search': two transitions on 'contact' (lines 4 and 9) can fire together: " \
           "their guards can both hold; make the guards exclusive or give them different " \
           "'priority:'" in msg
    with pytest.raises(TaskError) as e:
        check_determinism(_task(_tr(None, 4), _tr(None, 5)))
    assert "neither has a guard" in str(e.value)
    for pair in ((None, "z0 < 7 mm"), ("z0 < 7 mm", None)):   # one has a guard: it can hold
        with pytest.raises(TaskError, match="their guards can both hold"):
            check_determinism(_task(_tr(pair[0], 4), _tr(pair[1], 5)))


def test_priorities_order_overlapping_transitions_only_when_they_differ():
    a, b = "z0 < 7 mm", "z0 < 9 mm"
    check_determinism(_task(_tr(a, 1, priority=1), _tr(b, 2, priority=2)))
    for pa, pb in [(1, 1), (None, 2), (1, None), (None, None)]:
        with pytest.raises(TaskError):
            check_determinism(_task(_tr(a, 1, priority=pa), _tr(b, 2, priority=pb)))


def test_transitions_on_different_events_never_conflict():
    check_determinism(_task(_tr(None, 1, on="contact"), _tr(None, 2, on="done")))
    check_determinism(_task(_tr("layer == 1", 1), _tr("layer == 2", 2), _tr(None, 3, on="done")))


def test_guards_on_different_terms_can_both_hold():
    """Intervals exclude each other only on the same term: z0 < 7 mm and layer > 9 can
    hold together, however disjoint the numbers look."""
    with pytest.raises(TaskError):
        check_determinism(_task(_tr("z0 < 7 mm", 1), _tr("layer > 9", 2)))
    check_determinism(_task(_tr("layer < 7", 1), _tr("layer > 9", 2)))


def test_a_prioritised_pair_does_not_hide_the_next_overlap():
    """Two transitions ordered by priority, a third overlapping them without one: still
    an error (the check goes on past the ordered pair)."""
    with pytest.raises(TaskError) as e:
        check_determinism(_task(_tr("z0 < 7 mm", 1, priority=1), _tr("z0 < 9 mm", 2, priority=2),
                                _tr("z0 < 8 mm", 3)))
    assert e.value.line == 3


def _dnf(text):
    return _dnf_of(compile_expr(text, dict(NAMES, other="number")))


def test_a_negation_reaches_through_and_and_or():
    # not (2 < layer < 5) is layer <= 2 or layer >= 5 (De Morgan): it never meets layer == 3
    for outside in ("not (layer > 2 and layer < 5)", "not (layer > 2) or not (layer < 5)"):
        assert not _overlap(_dnf(outside), _dnf("layer == 3")), outside
        assert _overlap(_dnf(outside), _dnf("layer == 7")), outside
    assert not _overlap(_dnf("not (layer < 2 or layer > 5)"), _dnf("layer == 7"))
    assert _overlap(_dnf("not (layer < 2 or layer > 5)"), _dnf("layer == 3"))


def test_an_equality_between_two_names_may_hold():
    # layer == other is not an interval of either: the analysis must say "may hold", not fail
    assert _dnf("layer == other") == [[]]
    assert _overlap(_dnf("layer == other and layer > 3"), _dnf("layer < 1")) is False
    assert _overlap(_dnf("layer == other"), _dnf("layer == 1"))


def test_an_unguarded_transition_among_many_is_paired_with_every_other():
    # from eight transitions on one event the sweep is used; one without a guard (None)
    # may always hold, so every pair must still be a candidate
    trs = [_tr(f"layer == {k}", k + 1) for k in range(8)] + [_tr(None, 9)]
    dnfs = [_dnf_of(t.guard) for t in trs]
    assert set(_candidate_pairs(trs, dnfs)) == set(itertools.combinations(range(9), 2))


MORE = {**NAMES, "layers": "number", "other": "number", "label": "str", "flag": "bool"}


def _refused(*guards):
    trs = [SimpleNamespace(on="contact", guard=compile_expr(g, MORE), priority=None, loc=Loc("t.yaml", k + 1, 7))
           for k, g in enumerate(guards)]
    try:
        check_determinism(_task(*trs))
    except TaskError:
        return True
    return False


def test_a_comparison_of_two_names_is_read_as_their_difference_against_zero():
    """``a op b`` is the atom ``(a - b) op 0``: the same term as a guard written on
    ``a - b``, and another term than ``a - c``."""
    assert _refused("layer > layers", "layer - layers < 0.5")      # (0, 0.5) holds both
    assert not _refused("layer > layers", "layer - layers <= 0")
    assert _refused("layer > layers", "layer < other")             # two terms: may both hold
    assert not _refused("layer > layers", "layer < layers")


def test_constant_guards_true_may_hold_false_never():
    from chamfer.automata.determinism import dnf

    def d(text):
        return dnf(compile_expr(text, MORE).tree)

    for true, false in (("true", "false"), ("True", "False")):  # names, Python's constants
        assert d(true) == [[]] and d(f"not {false}") == [[]]
        assert d(false) == [] and d(f"not {true}") == []
    assert not _refused("false", "layer > 1") and _refused("true", "layer > 1")


def test_a_guard_of_exactly_max_terms_conjunctions_is_analysed_one_more_is_not():
    """Six two-way choices make 2**6 = 64 = MAX_TERMS conjunctions: kept, and so shown
    exclusive of ``layer == 3``; a seventh makes 128, and the guard "may hold"."""
    from chamfer.automata.determinism import MAX_TERMS

    six = " and ".join(f"(layer == {2 * k + 10} or flag)" for k in range(6))
    assert 2 ** 6 == MAX_TERMS
    assert not _refused(f"layer == 1 and {six}", "layer == 3")
    assert _refused(f"layer == 1 and {six} and (flag or label == 'x')", "layer == 3")


def test_many_guards_without_a_numeric_term_are_compared_pairwise():
    """Eight or more transitions whose guards bound no number (string equalities) have no
    interval to sweep: every pair is compared, exclusive ones pass and a repeat is found."""
    labels = [f"label == 'k{k}'" for k in range(9)]
    assert not _refused(*labels)
    assert _refused(*labels, "label == 'k4'")


def test_a_negated_chain_may_hold():
    """``not (1 < layer < 5)`` is ``layer <= 1 or layer >= 5``, not read (no atom of a
    chain's negation): it may hold, and does with ``layer == 0``."""
    assert _refused("not (1 < layer < 5)", "layer == 0")
    assert _refused("not (1 < layer)", "layer == 0")
    assert not _refused("not (1 < layer)", "layer == 3")


def test_the_sweep_reads_each_guard_on_its_own_term_among_others():
    """Nine guards on ``layer`` ranges that touch their neighbours', each also bounding
    ``other``: the sweep's interval of ``layer`` is read from the layer atoms only, so the
    touching pairs are compared and found."""
    ladder = [f"layer >= {k} and layer <= {k + 1} and other > 100" for k in range(9)]
    assert not _refused(*(g.replace(" and layer <=", " and layer <") for g in ladder))
    assert _refused(*ladder)
