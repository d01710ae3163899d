
import pytest

from chamfer.automata.errors import ExpressionError
from chamfer.automata.expressions import compile_assignment, compile_expr

NAMES = {"z": "length", "z0": "length", "fz": "force", "fx": "force", "t": "time",
         "layer": "number", "depth": "length"}
VARS = {"z0": "length", "layer": "number", "depth": "length"}
ENV = {"z": 0.010, "z0": 0.025, "fz": -3.0, "fx": 4.0, "t": 2.0, "layer": 2.0, "depth": 0.009}


@pytest.mark.parametrize("text,value", [
    ("abs(z0 - z) < 2 mm", False),
    ("z0 - z > 11 mm", True),
    ("z0 - z", 0.015),
    ("abs(fz)", 3.0),
    ("min(fz, fx)", -3.0),
    ("max(fz, fx, 10 N)", 10.0),
    ("clip(fx, -2 N, 2 N)", 2.0),
    ("-fz + 1 N", 4.0),
    ("layer * 2 + 1", 5.0),
    ("layer ** 2", 4.0),
    ("layer % 2", 0.0),
    ("layer // 2", 1.0),
    ("1 mm < z < 20 mm", True),
    ("z > 1 mm and not fz > 0 N", True),
    ("z > 1 m or layer == 2", True),
    ("t > 1500 ms", True),
    ("fz * 2 / 4", -1.5),
    (3, 3.0),
    ("2 mm", 0.002),
])
def test_values(text, value):
    e = compile_expr(text, NAMES)
    assert e.fn(ENV) == pytest.approx(value)


def test_names_and_kind():
    e = compile_expr("abs(z0 - z) < 2 mm", NAMES)
    assert e.names == {"z0", "z"}
    assert e.kind == "bool"
    assert compile_expr("z0 - z", NAMES).kind == "length"
    c = compile_expr("2 mm + 3 mm", NAMES)
    assert c.const == pytest.approx(0.005) and c.names == frozenset()


@pytest.mark.parametrize("text,match", [
    ("__import__('os')", "not allowed"),
    ("().__class__", "not allowed"),
    ("z.real", "attribute"),
    ("fz.__class__.__bases__", "attribute"),
    ("ENV['z']", "indexing"),
    ("(lambda: 1)()", "not allowed"),
    ("[x for x in z]", "comprehension"),
    ("f'{z}'", "f-strings"),
    ("open('/etc/passwd')", "not allowed"),
    ("eval('1')", "not allowed"),
    ("abs(x=1)", "keyword"),
    ("q > 1", "unknown name 'q'"),
    ("z > 3 N", "cannot compare length with force"),
    ("z + 1", "cannot add length and a plain number"),
    ("min(z, fz)", "mixes"),
    ("abs(z, z0)", "takes 1 argument"),
    ("z >", "syntax error"),
    ("z" + " + z" * 200, "longer than"),
    ("2 ** 1000", "exponent"),
    ("1 / 0", "does not evaluate"),
    ("z if z else z0", "not allowed"),
    ("(z := 1)", "not allowed"),
])
def test_rejected(text, match):
    with pytest.raises(ExpressionError, match=match):
        compile_expr(text, NAMES)


def test_zero_compares_with_anything():
    assert compile_expr("z0 - z > 0", NAMES).fn(ENV) is True


def test_assignments():
    env = dict(ENV)
    compile_assignment("z0 = z", VARS, NAMES).apply(env)
    assert env["z0"] == 0.010
    compile_assignment("z0 = z0 - 11 mm", VARS, NAMES).apply(env)
    assert env["z0"] == pytest.approx(-0.001)
    compile_assignment("layer = layer + 1", VARS, NAMES).apply(env)
    assert env["layer"] == 3.0
    compile_assignment("layer += 1", VARS, NAMES).apply(env)
    assert env["layer"] == 4.0


@pytest.mark.parametrize("text,match", [
    ("z = z0", "a signal, not a variable"),
    ("q = 1", "not a declared variable"),
    ("z0 == z", "expected an assignment"),
    ("z0 = fz", "cannot assign force to 'z0'"),
    ("z0 = __import__('os')", "not allowed"),
])
def test_bad_assignments(text, match):
    with pytest.raises(ExpressionError, match=match):
        compile_assignment(text, VARS, NAMES)


def test_guard_is_a_function_of_the_signals_with_its_units_folded():
    """A guard is compiled once into a function over the signal dict, its units folded
    into SI constants at load time (its cost per call is the bench's, not a test's)."""
    e = compile_expr("abs(z0 - z) < 2 mm", NAMES)
    assert e.const is None and e.names == {"z", "z0"} and e.kind == "bool"
    assert e.fn(dict(ENV, z0=0.0, z=-0.0019)) is True
    assert e.fn(dict(ENV, z0=0.0, z=-0.0021)) is False
