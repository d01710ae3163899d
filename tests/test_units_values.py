"""What ``automata/units.py`` says about a value that is not one: every refusal of
``parse_quantity`` with its message (a task file's author reads it at the located line),
the non-finite switch, and how units are normalised before the table is read."""

import math

import pytest

from chamfer.automata.units import (MAX_VALUE_LEN, UNITS, Quantity, UnitError, describe,
                                    normalize_unit, parse_quantity, parse_value)
from chamfer.automata.units import _compound


@pytest.mark.parametrize("text", [math.nan, math.inf, -math.inf, "1e400", "-1e400", "1e400 mm",
                                  "nan N", "inf s"])
def test_a_non_finite_value_is_refused_unless_asked_for(text):
    with pytest.raises(UnitError) as e:
        parse_quantity(text)
    assert str(e.value) == f"expected a finite value, got {text!r}"
    q = parse_quantity(text, finite=False)          # an injected sensor fault may be one
    assert not math.isfinite(q.value)


def test_the_refusals_say_what_was_wrong():
    cases = [
        (True, "expected a number, got True"),
        (10 ** 400, "number too large"),
        ([1, 2], "expected a value such as '30 N', got list"),
        ("abc", "expected a value such as '30 N', got 'abc'"),
        ("3 furlong", "unknown unit 'furlong' in '3 furlong'"),
    ]
    for text, msg in cases:
        with pytest.raises(UnitError) as e:
            parse_quantity(text)
        assert str(e.value) == msg


def test_a_value_may_be_as_long_as_the_cap_and_no_longer():
    at_cap = "1" + " " * (MAX_VALUE_LEN - 2) + "N"
    assert len(at_cap) == MAX_VALUE_LEN
    assert parse_quantity(at_cap) == Quantity(1.0, "force", "N")
    with pytest.raises(UnitError) as e:
        parse_quantity(at_cap + "m")
    assert str(e.value) == f"expected a value such as '30 N', got {MAX_VALUE_LEN + 1} characters"


def test_plain_numbers_are_numbers_without_a_unit():
    assert parse_quantity(3) == Quantity(3.0, "number", "")
    assert parse_quantity("  2.5 ") == Quantity(2.5, "number", "")


def test_units_are_normalised_before_the_table_is_read():
    assert normalize_unit("N · m") == "N*m"
    assert normalize_unit("N\t*\tm") == "N*m"
    assert normalize_unit("µm") == "um"
    assert parse_quantity("3\tN * m") == Quantity(3.0, "torque", "N*m")
    assert parse_quantity("5 µm").value == pytest.approx(5e-6)
    assert parse_quantity("2 N·m/rad").unit == "N*m/rad"


def test_describe_names_the_si_unit_of_each_kind():
    assert describe("length") == "m"
    assert describe(("force", "torque")) == "N or N*m"
    assert describe(["number"]) == "a plain number"
    with pytest.raises(UnitError) as e:
        parse_value("3 mm", ("force", "torque"), "press force")
    assert str(e.value) == "press force expects N or N*m, got mm"


def test_parse_value_refuses_non_finite_values_unless_asked():
    with pytest.raises(UnitError, match="expected a finite value"):
        parse_value("1e400 mm", "length")
    assert math.isnan(parse_value("nan N", "force", finite=False))
    assert parse_value("inf N", "force", finite=False) == math.inf


def test_parse_value_names_what_it_read_or_says_value():
    with pytest.raises(UnitError) as e:
        parse_value("3 mm", "force")
    assert str(e.value) == "value expects N, got mm"
    with pytest.raises(UnitError) as e:
        parse_value("3", "force", "press force")
    assert str(e.value) == "press force expects N, got a plain number"
    assert parse_value("0", "force") == 0.0              # zero fits any quantity


@pytest.mark.parametrize("text, value, kind", [
    ("5 N*s", 5.0, "N*s"), ("2 N/s", 2.0, "N/s"), ("3 m/s^2", 3.0, "m/s^2"),
    ("4 N/(m*s)", 4.0, "N/(m*s)"), ("2 1/kg", 2.0, "1/kg"), ("1 m^2", 1.0, "m^2"),
    ("2 kN*m", 2000.0, "torque"), ("6 mm/min", 1e-4, "speed"), ("1 kg*m/s^2", 1.0, "force"),
    ("1 N*m/deg", 180 / math.pi, "rot_stiffness"), ("3 g*cm^2", 3e-7, "kg*m^2"),
    ("1 N * s", 1.0, "N*s"),
])
def test_a_product_or_ratio_of_single_units_has_the_kind_of_its_dimension(text, value, kind):
    """A compound of the table's single units, in the SI spelling a derived kind's message
    prints (``N*s``, ``N/(m*s)``, ``1/kg``), is a value of its dimension's kind: named
    (``kN*m`` a torque) or derived, so a threshold on ``fz * t`` can have a hysteresis."""
    q = parse_quantity(text)
    assert (q.value, q.kind) == (pytest.approx(value), kind)
    assert parse_value(text, kind) == pytest.approx(value)


def test_every_compound_unit_of_the_table_reads_the_same_from_its_single_units():
    """The table's ``N*m/rad``, ``kg/m^3``, ``deg/s``, ...: the factor and kind their single
    units give are the table's (DIMENSIONS agrees with UNITS)."""
    compounds = [u for u in UNITS if set(u) & set("*/^")]
    assert len(compounds) == 14
    for unit in compounds:
        factor, kind = _compound(unit)
        assert (factor, kind) == (pytest.approx(UNITS[unit][0], rel=1e-15), UNITS[unit][1])


@pytest.mark.parametrize("text, msg", [
    ("1 m/mm", "unit 'm/mm' has no dimension: write a plain number"),
    ("1 N*s/(N*s)", "unit 'N*s/(N*s)' has no dimension: write a plain number"),
    ("1 N/s/s", "unknown unit 'N/s/s' in '1 N/s/s'"),       # one '/' only
    ("1 N**s", "unknown unit 'N**s' in '1 N**s'"),
    ("1 N*q", "unknown unit 'N*q' in '1 N*q'"),
    ("1 N/m*s", "unknown unit 'N/m*s' in '1 N/m*s'"),       # the denominator in parentheses
    ("1 s^0", "unknown unit 's^0' in '1 s^0'"),
    ("1 1", "unknown unit '1' in '1 1'"),
])
def test_a_compound_that_is_not_one_is_refused(text, msg):
    with pytest.raises(UnitError) as e:
        parse_quantity(text)
    assert str(e.value) == msg


def test_a_derived_kind_asked_for_is_named_by_its_spelling():
    with pytest.raises(UnitError) as e:
        parse_value("1 N", ("N*s", "time"), "hysteresis")
    assert str(e.value) == "hysteresis expects N*s or s, got N"
