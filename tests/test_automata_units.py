import math

import pytest

from chamfer.automata.units import (DIMENSIONS, UNITS, UnitError, axis_kind, dimension, kind_of,
                                    parse_quantity, parse_value)


@pytest.mark.parametrize("text,value,kind", [
    ("30 N", 30.0, "force"), ("11 mm", 0.011, "length"), ("5 deg", math.radians(5), "angle"),
    ("20 ms", 0.020, "time"), ("15 mm/s", 0.015, "speed"), ("2000 N/m", 2000.0, "stiffness"),
    ("300 N*s/m", 300.0, "damping"), ("20 N*m/rad", 20.0, "rot_stiffness"),
    ("2 N*m*s/rad", 2.0, "rot_damping"), ("60 s", 60.0, "time"), ("-15 N", -15.0, "force"),
    ("0.55 m", 0.55, "length"), ("1e-3 m", 1e-3, "length"), ("3", 3.0, "number"),
    (7, 7.0, "number"), (2.5, 2.5, "number"), ("1.5N*m", 1.5, "torque"),
])
def test_parse_quantity(text, value, kind):
    q = parse_quantity(text)
    assert q.value == pytest.approx(value)
    assert q.kind == kind


def test_wrong_unit_message():
    with pytest.raises(UnitError, match="x stiffness expects N/m, got mm"):
        parse_value("2000 mm", "stiffness", "x stiffness")
    with pytest.raises(UnitError, match="expects m, got a plain number"):
        parse_value("5", "length", "clearance")
    assert parse_value("0", "length") == 0.0  # zero needs no unit


@pytest.mark.parametrize("bad", ["3 furlongs", "N", "", "abc", True, None, "3 mm mm"])
def test_bad_values(bad):
    with pytest.raises(UnitError):
        parse_quantity(bad)


def test_axis_kind():
    assert axis_kind("stiffness", "x") == "stiffness"
    assert axis_kind("stiffness", "rz") == "rot_stiffness"
    assert axis_kind("force", "rz") == "torque"
    assert axis_kind("length", "rz") == "angle"


def test_every_unit_kind_has_one_dimension_of_its_own():
    kinds = {k for _, k in UNITS.values()} | {"number"}
    assert kinds == set(DIMENSIONS)
    assert len(set(DIMENSIONS.values())) == len(DIMENSIONS)
    assert all(kind_of(d) == k for k, d in DIMENSIONS.items())


@pytest.mark.parametrize("dim, kind", [
    ((3, 1, -2, 0), "N*m^2"), ((0, -1, 2, 0), "m/N"), ((1, 1, -1, 0), "N*s"),
    ((2, 0, 0, 0), "m^2"), ((-1, 0, 0, 0), "1/m"), ((0, -1, 0, 0), "1/kg"),
    ((0, 1, -3, 0), "N/(m*s)"), ((0, 1, 1, 0), "kg*s"), ((1, 1, -2, 1), "N*rad"),
    ((0, 1, 0, 1), "kg*rad"), ((0, 0, 0, 2), "rad^2"),
    ((-3, 2, -3, 0), "N^2*s/m^5"),       # as long as kg^2/(m^3*s^3): N's spelling
])
def test_a_dimension_no_kind_names_is_spelt_in_si(dim, kind):
    """In N, m, s, rad, or in kg, m, s, rad when that is shorter; and the spelling, as a
    message prints it, is a unit that reads back as the same kind."""
    assert kind_of(dim) == kind and dimension(kind) == dim
    assert parse_quantity(f"2 {kind}").kind == kind
