
import re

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
    ("1 / 0", "^cannot divide a plain number by zero$"),
    ("0 ** -1", "^constant part does not evaluate: "),
    ("", "^empty expression$"),
    ("  ", "^empty expression$"),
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


# -- what the judges' guards lean on: every shape evaluates, every refusal says where -----

MORE = dict(NAMES, b="bool", mode="str", seen="list")
MORE_ENV = dict(ENV, b=True, mode="search", seen=(1.0, 2.0))


@pytest.mark.parametrize("text,value", [
    ("2 * layer", 4.0),                 # a constant on the left of a name
    ("30 mm - z", 0.020),
    ("1 N - fz", 4.0),
    ("norm(fz, fx)", 5.0),              # of signals, evaluated each tick
    ("min(fz, fx, 10 N)", -3.0),        # min of more than two is min, not max
    ("max(fz, fx, -10 N)", 4.0),
    ("len(seen)", 2.0),
    ("layer in seen", True),            # a number in a list
    ("3 not in seen", True),
    ("'ear' in mode", True),
    ("mode == 'search' and z < 20 mm", True),   # units after a quoted string are read
    ("mode == '5 mm'", False),                  # and inside one they are text
    ("mode == 'x' or t < 500 µs", False),       # µ as u after a string too
    ("t > 500 µs", True),
    ("b and b and layer > 1", True),            # three operands
    ("not b or not b or layer > 1", True),
    ("b == True", True),                        # Python's literal is a boolean too
    ("norm(fz)", 3.0),                          # one argument
    ("max(0, fz)", 0.0),                        # a literal 0 fits any quantity, first too
    ("layer ** 64 > 1", True),                  # the largest exponent allowed
    ("z * fz + fz * z > 1 N*m", False),         # a product of quantities has its kind
    ("len(mode)", 6.0),                         # a string's length
    ("true and b", True),                       # a boolean constant beside a name is evaluated
    ("b and False or True", True),
])
def test_more_values(text, value):
    assert compile_expr(text, MORE).fn(MORE_ENV) == pytest.approx(value)


def test_plain_values_compile_to_their_own_kind_and_value():
    t = compile_expr(True, MORE)
    assert (t.text, t.kind, t.const, t.fn({})) == ("true", "bool", True, True)
    n = compile_expr(3, MORE)
    assert (n.text, n.kind, n.const) == ("3", "number", 3.0)
    with pytest.raises(ExpressionError, match="^expected an expression, got list$"):
        compile_expr([1], MORE)
    a = compile_assignment("z0 = 0 + z", VARS, NAMES)   # 0 + z is a length
    assert a.expr.kind == "length"
    from chamfer.automata.expressions import kind_of_value

    assert [kind_of_value(v) for v in (True, "idle", [1], (1,), 2.5)] == \
        ["bool", "str", "list", "list", "number"]


@pytest.mark.parametrize("text,message", [
    ("layer > 1 and q > 1",
     "unknown name 'q' (signals and variables: b, depth, fx, fz, layer, mode, seen, t, z, z0)"),
    ("layer > 1 and foo(layer)", "function 'foo' not allowed (allowed: abs, min, max, clip, len, "
     "norm)"),
    ("layer > 1 and (layer + 1)(2)", "only abs, min, max, clip, len and norm can be called"),
    ("layer + ~layer > 1", "operator ~ not allowed in expressions"),
    ("layer > 1 and layer @ layer", "operator MatMult not allowed in expressions"),
    ("layer > 3 furlong", "unknown unit 'furlong' in '3 furlong'"),
    ("abs(b) > 1", "abs() needs quantities, got a boolean"),
    ("len(seen, seen) > 1", "len() takes 1 argument, got 2"),
    ("len(layer) > 1", "len() needs a list or a string, got a plain number"),
    ("mode == 0", "cannot compare a string with a plain number (==)"),
    ("mode < b", "cannot order a string and a boolean (<)"),
    ("layer in mode", "cannot look for a plain number in a string (in)"),
    ("layer < 1e999", "number inf is not finite"),
    ("-b", "cannot negate a boolean"),
    ("layer ** 65 > 1", "exponent above 64"),
    ("clip(z, z)", "clip() takes 3 arguments (x, lo, hi), got 2"),
    ("norm(z, z, z, z, z, z, z)", "norm() takes 1 to 6 arguments, got 7"),
    ("0 + z > 3 N", "cannot compare length with force (>)"),   # 0 + z is a length
    ("mode == 'x' or \uff5a > 1", "character '\uff5a' (U+FF5A) not allowed in expressions: names "
     "and operators are ASCII"),
])
def test_refusals_say_what(text, message):
    with pytest.raises(ExpressionError) as e:
        compile_expr(text, MORE)
    assert str(e.value) == message


def test_a_number_looked_for_in_a_string_is_refused_at_the_string():
    text = "z > 1 mm and layer in mode"
    with pytest.raises(ExpressionError, match=re.escape("cannot look for a plain number in a string (in)")) as info:
        compile_expr(text, MORE)
    assert info.value.offset == text.index("mode")


def test_a_power_past_the_limit_at_run_time_names_its_exponent():
    from chamfer.automata.expressions import LimitError

    e = compile_expr("layer ** depth_n > 1", dict(MORE, depth_n="number"))
    with pytest.raises(LimitError, match="^exponent 100 above 64$"):
        e.fn(dict(MORE_ENV, depth_n=100.0))


UNTYPED = {"u": None, "fz": "force", "mode": "str"}  # u: a name of no known kind


def test_a_sum_with_a_name_of_no_known_kind_has_no_known_kind_either_way_round():
    """fz + u is not known to be a force (u may be anything a force can be added to, as
    far as the compiler knows): its kind is None whichever side u is on, so comparing it
    with a length is not refused."""
    assert compile_expr("fz + u", UNTYPED).kind is None
    assert compile_expr("u - fz", UNTYPED).kind is None
    assert compile_expr("fz + u > 2 mm", UNTYPED).kind == "bool"


def test_a_name_of_no_known_kind_is_named_a_quantity_in_refusals():
    with pytest.raises(ExpressionError) as e:
        compile_expr("u + mode", UNTYPED)
    assert str(e.value) == "cannot add a quantity and a string"


def test_boolean_constants_fold():
    """A boolean expression of constants only is a constant, as a number's is
    (``Expr.const``: its value when it depends on no name)."""
    e = compile_expr("true and not false", {})
    assert (e.const, e.kind, e.fn({})) == (True, "bool", True)
    assert compile_expr("false or true and false", {}).const is False


NEST = {  # n levels of each node kind around one name
    "unary": lambda n: "-" * n + "z",
    "list": lambda n: "[" * n + "z" + "]" * n,
    "call": lambda n: "abs(" * n + "z" + ")" * n,
    "binary": lambda n: "(" * n + "z" + "+z)" * n,
    "compare": lambda n: "(" * n + "b" + "==b)" * n,
    "boolean": lambda n: "(" * n + "b" + " or b)" * n,
}


@pytest.mark.parametrize("kind", NEST)
def test_nesting_is_counted_through_every_node_kind(kind):
    """MAX_DEPTH levels are compiled, one more is refused: the bound on an evaluation's
    recursion holds whichever node kinds nest."""
    from chamfer.automata.expressions import MAX_DEPTH

    compile_expr(NEST[kind](MAX_DEPTH), MORE)
    with pytest.raises(ExpressionError, match="^expression is nested too deeply$"):
        compile_expr(NEST[kind](MAX_DEPTH + 1), MORE)


# Where an error is: the 0-based character of the expression as written (the loader adds
# the scalar's column). Unit literals and quoted strings before it do not shift it.
@pytest.mark.parametrize("text, at", [
    ("z > 10 mm and q > 1", "q > 1"),                   # a unit literal before it
    ("z > 10 µm and q > 1", "q > 1"),
    ("'éé' == 'x' and q > 1", "q > 1"),                 # a non-ASCII string before it
    ("z > 10 mm and fz > 2 mm", "2 mm"),               # a comparison: its right side
    ("z > 1 mm and z0 + fz > 0 N", "fz > 0 N"),        # a sum of two kinds: its right side
    ("'a' + layer == 1", "layer == 1"),                # an operation: its right operand
    ("layer ** 100 > 1", "100"),                       # the exponent
    ("z > 1 mm and -'a' == 'b'", "-'a'"),              # the node the error is raised at
    ("  z > 10 mm and q > 1", "q > 1"),                # leading blanks
    ("z > 3 mm and fz > 3 mmm", "3 mmm"),              # an unknown unit
    ("'a' == 'b' and z > 3 mmm", "3 mmm"),
    ("z > 1e400 mm", "1e400 mm"),                      # a literal that is not finite
    ("z > 1 mm and fz * t > 3 m/mm", "3 m/mm"),        # a compound without a dimension
    ("'é' == 'é' and ｚ > 1", "ｚ"),                   # a non-ASCII name
    ("ｚ + ｚ > 1", "ｚ"),                              # the first of two
    ("z > 10 mm and < 1", "< 1"),                      # a syntax error
    ("z > 10 mm and fz.real > 1", "fz.real"),          # a refused node
    ("z > 1 mm and max(z) > 1 mm", "max(z)"),
])
def test_error_offset_is_where_the_error_is(text, at):
    with pytest.raises(ExpressionError) as info:
        compile_expr(text, NAMES)
    assert info.value.offset == text.index(at)


@pytest.mark.parametrize("text", ["", "   ", "z" * 301, float("nan")])
def test_error_of_the_whole_expression_has_no_offset(text):
    with pytest.raises(ExpressionError) as info:
        compile_expr(text, NAMES)
    assert info.value.offset is None


@pytest.mark.parametrize("text, at", [
    ("z0 = fz", "fz"),                       # a kind the variable does not hold
    ("layer += 'a'", "'a'"),                 # the right side of a compound assignment
    ("layer += 1 and q", "q"),
    ("z0 = z0 - 11 mm + q", "q"),
    ("z = 1 mm", "z = 1 mm"),                # not a variable: its name
    ("z0 = (", "("),
])
def test_assignment_error_offset(text, at):
    with pytest.raises(ExpressionError) as info:
        compile_assignment(text, VARS, NAMES)
    assert info.value.offset == text.index(at)


@pytest.mark.parametrize("text, kind", [
    ("z / z0", "number"),               # a ratio of one quantity
    ("z / fz", "m/N"),                  # of two no kind names: its SI spelling
    ("fz / z", "stiffness"),            # of two a kind names: that kind
    ("fz * z", "torque"),
    ("z / t", "speed"),
    ("fz * t", "N*s"),
    ("fz * z * z", "N*m^2"),
    ("z // 1 mm", "number"),
    ("z % 2 mm", "length"),
    ("z % 2", "length"),
    ("layer ** 2", "number"),
    ("layer ** 0.5", "number"),
    ("z ** 2", "m^2"),
    ("z ** -1", "1/m"),
    ("(fz / z) ** 0", "number"),
    ("abs(fz / z)", "stiffness"),
    ("norm(fz * t, fx * t)", "N*s"),
    ("z - 0", "length"),                # a plain 0 fits any quantity
    ("0 + z", "length"),
    ("max(0, z)", "length"),
    ("clip(fz, fx - 1 N, 10 N)", "force"),
])
def test_kinds(text, kind):
    assert compile_expr(text, NAMES).kind == kind


def test_a_name_of_unknown_kind_stays_unknown_through_products():
    names = dict(NAMES, k=None)
    assert compile_expr("k * z", names).kind is None
    assert compile_expr("z ** k", names).kind is None
    assert compile_expr("k * z > 3 N", names).kind == "bool"  # None fits any quantity


def test_a_derived_kind_compares_with_itself_and_no_other():
    assert compile_expr("fz * t > fx * 2 s", NAMES).kind == "bool"
    assert compile_expr("z * z * fz == 0", NAMES).kind == "bool"  # a plain 0 fits it too
    with pytest.raises(ExpressionError, match=re.escape("cannot compare N*s with force (>)")):
        compile_expr("fz * t > 3 N", NAMES)
    with pytest.raises(ExpressionError, match=re.escape("cannot add m^2 and length")):
        compile_expr("z * z + z", NAMES)


@pytest.mark.parametrize("text, message, at", [
    ("fz * 2 mm > 3 N", "cannot compare torque with force (>)", "3 N"),
    ("max(z, z * fz)", "max() mixes length and torque", "max"),
    ("z ** 0.5", "a power of length needs a constant integer exponent", "0.5"),
    ("z ** layer", "a power of length needs a constant integer exponent", "layer"),
    ("2 ** z", "an exponent is a plain number, got length", "z"),
    ("z % 1 s", "cannot take the remainder of length by time", "1 s"),
    # a constant zero divisor, of any kind, is refused when the task is read, not met as
    # a fault on the first tick that evaluates it
    ("z / 0 > 1 m", "cannot divide length by zero", "0 > 1 m"),
    ("layer // (1 - 1)", "cannot divide a plain number by zero", "1 - 1"),
    ("z % 0 mm", "cannot take the remainder of length by zero", "0 mm"),
    ("z % 0", "cannot take the remainder of length by zero", "0"),
])
def test_a_product_of_the_wrong_dimension_is_refused_where_written(text, message, at):
    with pytest.raises(ExpressionError, match=re.escape(message)) as info:
        compile_expr(text, NAMES)
    assert info.value.offset == text.index(at)


def _spiral(tmp_path, params):
    from pathlib import Path

    from chamfer.automata.loader import load_task
    peg = (Path(__file__).parent / "data" / "peg_in_hole.yaml").read_text()
    path = tmp_path / "task.yaml"
    path.write_text(peg.replace("speed: 15 mm/s", params))
    return load_task(path).states["search"].behaviour.params


def test_a_length_over_a_time_is_a_speed_not_an_angular_speed(tmp_path):
    from chamfer.automata.errors import TaskError
    assert _spiral(tmp_path, 'speed: "depth / 1 s"')["speed"].kind == "speed"
    with pytest.raises(TaskError, match=re.escape("spiral angular_rate expects angular_speed, got speed")):
        _spiral(tmp_path, 'speed: 15 mm/s, angular_rate: "depth / 1 s"')
    with pytest.raises(TaskError, match=re.escape("spiral speed expects speed, got m*s")):
        _spiral(tmp_path, 'speed: "depth * 1 s"')


def test_clip_reads_signal_bounds():
    assert compile_expr("clip(fz, fx - 1 N, 10 N)", NAMES).fn(ENV) == 3.0
    assert compile_expr("clip(fx, -10 N, fz)", NAMES).fn(ENV) == -3.0


@pytest.mark.parametrize("text, message", [
    ("z * 'a' > 0", "cannot multiply length and a string"),
    ("z * fz + 'a' == 1", "cannot add torque and a string"),
    ("min(" + ", ".join(["z"] * 65) + ")", "min() takes 2 or more arguments, got 65"),
])
def test_refusals_name_the_kinds(text, message):
    with pytest.raises(ExpressionError, match=re.escape(message)):
        compile_expr(text, NAMES)


def test_sixty_four_arguments_are_allowed():
    assert compile_expr("max(" + ", ".join(["z"] * 64) + ")", NAMES).kind == "length"


def test_a_plain_zero_may_be_assigned_to_a_quantity():
    env = dict(ENV)
    compile_assignment("z0 = 0", VARS, NAMES).apply(env)
    assert env["z0"] == 0.0


def test_a_compound_unit_in_an_expression_is_one_literal_of_its_dimension():
    """``5 N*s`` is one literal (the derived kind ``fz * t`` has), ``1 kN*m`` a torque,
    ``2 N/s`` a force rate; a unit ending in ``min`` before a parenthesis is not one:
    ``2 mm*min(z, z0)`` is 2 mm times the minimum, not 2 mm*min."""
    env = {"fz": 4.0, "t": 2.0, "z": 0.003, "z0": 0.005}
    assert compile_expr("fz * t > 5 N*s", NAMES)(env) is True
    assert compile_expr("fz * t < 9 N*s", NAMES)(env) is True
    e = compile_expr("fz * z + 1 kN*m", NAMES)
    assert e.kind == "torque" and e(env) == pytest.approx(1000.012)
    e = compile_expr("2 mm*min(z, z0)", NAMES)
    assert e.kind == "m^2" and e(env) == pytest.approx(6e-6)
    assert compile_expr("fz / 2 N/s", NAMES).kind == "time"
    with pytest.raises(ExpressionError, match=re.escape("cannot compare N*s with force")):
        compile_expr("fz * t > 5 N", NAMES)


def test_min_and_max_keep_a_quantity_past_a_later_plain_zero():
    """0 fits any quantity: ``min(z, 0)`` is a length, as ``min(0, z)`` is."""
    for text in ("min(z, 0)", "max(z, 0)", "min(0, z)", "max(0, 0, z)"):
        assert compile_expr(text, NAMES).kind == "length", text
    compile_expr("min(z, 0) < 2 mm", NAMES)


def test_refusals_of_a_plain_value_and_an_assignment_without_variables_say_what():
    with pytest.raises(ExpressionError, match=r"^expected a finite number, got nan$"):
        compile_expr(float("nan"), NAMES)
    with pytest.raises(ExpressionError, match=re.escape(
            "cannot assign to 'x': not a declared variable (variables: none)")):
        compile_assignment("x = 1", {}, NAMES)


def test_a_string_sum_may_reach_max_str_characters_and_no_more():
    from chamfer.automata.expressions import MAX_STR, LimitError, _add

    assert len(_add("a" * (MAX_STR - 1), "b")) == MAX_STR
    with pytest.raises(LimitError, match=f"string longer than {MAX_STR} characters"):
        _add("a" * MAX_STR, "b")


def test_a_guards_conjuncts_are_its_top_level_and_operands_each_compiled():
    """``conjuncts`` (the feasibility check judges a guard part by part): the operands of
    a top-level ``and``, nested ones flattened, each reading only its own names and
    evaluating as it would inside the whole; an ``or``, a ``not`` or one comparison is
    one part."""
    from chamfer.automata.expressions import conjuncts

    names = {"above": "str", "flipped": "bool", "z0": "length", "z": "length"}
    e = compile_expr("above == 'DS' and (not flipped and z0 - z > 2 mm)", names)
    parts = conjuncts(e, names)
    assert [sorted(p.names) for p in parts] == [["above"], ["flipped"], ["z", "z0"]]
    env = {"above": "DS", "flipped": True, "z0": 0.01, "z": 0.0075}
    assert [p.fn(env) for p in parts] == [True, False, True] and e.fn(env) is False
    for text in ("z0 < 1 mm or flipped", "not (flipped and z0 < 1 mm)", "z0 < 1 mm"):
        (whole,) = conjuncts(compile_expr(text, names), names)
        assert whole.names == compile_expr(text, names).names
    assert conjuncts(compile_expr(True, names), names)[0].const is True
