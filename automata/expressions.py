"""A restricted expression evaluator for guards, detector signals and ``do:`` actions.

Never Python ``eval``/``exec``: the text is parsed with ``ast.parse(mode="eval")``, every
node is checked against a short whitelist, and the tree is compiled once into nested
closures over one environment dict (signals + variables), so evaluating a guard each
1 ms tick costs well under a microsecond or two instead of re-walking the AST.

Allowed: numbers, numbers with units (``2 mm``, ``30 N`` are turned into SI numbers
before parsing), ``true``/``false``, quoted strings, list literals ``[a, b]``, names of
signals and variables, unary ``- + not``, binary ``+ - * / // % **``, comparisons (chains
too), ``in``/``not in``, ``and or``, and calls to ``abs min max clip len norm``.
Everything else (attributes, subscripts, lambdas, comprehensions, keyword arguments,
unknown names) is rejected at load time.

Types are checked at compile time. Each value has a *kind*: a quantity (length, force,
..., "number"), "bool", "str" or "list". A product, quotient or integer power of
quantities has the kind of its dimension (``units.kind_of``): a named one (``fz / z`` a
stiffness) or a derived one spelt in SI (``fz * t`` is ``N*s``). Adding or comparing
different quantities (``z > 3 N``, ``fz * 2 mm > 3 N``) is an error, a plain ``0``
compares with any quantity; strings and lists
only ``+`` with their own kind, compare with ``==``/``!=``, and ``in`` needs a list or a
string on its right. Run-time limits (``LimitError``, an ArithmeticError, so the
executor turns it into a fault): lists and strings never grow past ``MAX_ITEMS``/
``MAX_STR``, powers never take an exponent above ``MAX_POW_EXPONENT``. As there are no
loops or calls beyond those builtins, an evaluation is bounded by the tree's size.
"""

from __future__ import annotations

import ast
import math
import operator
import re
from dataclasses import dataclass, field
from typing import Callable

from .errors import ExpressionError
from .units import COMPOUND, UnitError, dimension, kind_of, lookup_unit

MAX_EXPR_LEN = 300   # characters of expression text
MAX_DEPTH = 40       # nesting of the syntax tree
MAX_POW_EXPONENT = 64
MAX_ITEMS = 1000     # items in a list value
MAX_STR = 1000       # characters in a string value

FUNCTIONS = ("abs", "min", "max", "clip", "len", "norm")
CONSTANTS = {"true": True, "false": False, "True": True, "False": False}
NON_QUANTITY = ("bool", "str", "list")

Env = dict
Fn = Callable[[Env], object]


class LimitError(ArithmeticError):
    """A value that grew past a run-time limit (a list too long, a huge power)."""


def _pow(a, b):
    if abs(b) > MAX_POW_EXPONENT:
        raise LimitError(f"exponent {b:g} above {MAX_POW_EXPONENT}")
    return operator.pow(a, b)


def _add(a, b):
    r = a + b
    if isinstance(r, tuple) and len(r) > MAX_ITEMS:
        raise LimitError(f"list longer than {MAX_ITEMS} items")
    if isinstance(r, str) and len(r) > MAX_STR:
        raise LimitError(f"string longer than {MAX_STR} characters")
    return r


# a unit of the table or a compound of its single units (units.COMPOUND: ``5 N*s``), not
# followed by a name's character, nor ending in ``min`` before a call (``2 mm*min(a, b)``)
_LITERAL_RE = re.compile(
    rf"(?<![A-Za-z0-9_.])((?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?)\s*({COMPOUND})(?![A-Za-z0-9_])(?!(?<=min)\()")
_UNKNOWN_UNIT_RE = re.compile(
    r"(?<![A-Za-z0-9_.])((?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?)(?![eE][-+]?\d|[\d.])\s*([A-Za-z][A-Za-z0-9]*(?:[*/][A-Za-z]+)*)")
_WORDS = {"and", "or", "not", "in", "is", "if", "else", "for"}
_STRING_RE = re.compile(r"""('[^'\\]*'|"[^"\\]*")""")
_PLACEHOLDER = "_q{}_"

_BINOPS = {ast.Add: _add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod,
           ast.Pow: _pow}
_CMPOPS = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt,
           ast.GtE: operator.ge, ast.Eq: operator.eq, ast.NotEq: operator.ne,
           ast.In: lambda a, b: a in b, ast.NotIn: lambda a, b: a not in b}
_SYMBOL = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.FloorDiv: "//",
           ast.Mod: "%", ast.Pow: "**", ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">",
           ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!=", ast.In: "in", ast.NotIn: "not in"}
_VERB = {ast.Add: "add", ast.Sub: "subtract", ast.Mult: "multiply", ast.Div: "divide",
         ast.FloorDiv: "divide", ast.Mod: "take the remainder of", ast.Pow: "raise"}

_REJECT = {
    ast.Attribute: "attribute access", ast.Subscript: "indexing", ast.Lambda: "lambda",
    ast.ListComp: "comprehensions", ast.SetComp: "comprehensions",
    ast.DictComp: "comprehensions", ast.GeneratorExp: "comprehensions",
    ast.Tuple: "tuples", ast.Dict: "dicts", ast.Set: "sets",
    ast.JoinedStr: "f-strings", ast.Starred: "starred arguments", ast.IfExp: "if-expressions",
    ast.NamedExpr: "assignment expressions", ast.Await: "await", ast.Yield: "yield",
    ast.YieldFrom: "yield", ast.Slice: "slices",
}


@dataclass
class Expr:
    """A compiled expression. ``fn(env)`` evaluates it; ``const`` is its value when it
    depends on no name; ``names`` are the signal/variable names it reads."""

    text: str
    fn: Fn
    names: frozenset
    kind: str | None = None  # kind of the result; None only when it reads a name of no known kind
    const: object = None
    tree: ast.AST | None = None  # the checked syntax tree (for static guard analysis)

    def __call__(self, env: Env):
        return self.fn(env)


@dataclass
class Assignment:
    """``target = expr`` (or ``+=``, ``-=``) for ``do:`` lists."""

    text: str
    target: str
    expr: Expr
    names: frozenset = field(default_factory=frozenset)

    def apply(self, env: Env) -> None:
        v = self.expr.fn(env)
        if isinstance(v, float) and not math.isfinite(v):  # never stored: a fault says why
            raise LimitError(f"{self.text.strip()!r} gives {self.target} = {v}")
        env[self.target] = v


def is_quantity(kind) -> bool:
    return kind not in NON_QUANTITY


def kind_name(kind) -> str:
    return {"number": "a plain number", "bool": "a boolean", "str": "a string",
            "list": "a list", None: "a quantity"}.get(kind, kind)


def kind_of_value(v) -> str:
    """The kind of a plain value (for variables declared with a bool, string or list)."""
    if isinstance(v, bool):
        return "bool"
    if isinstance(v, str):
        return "str"
    if isinstance(v, (list, tuple)):
        return "list"
    return "number"


def _substitute_units(text: str) -> tuple[str, dict[str, tuple[float, str]], list[int]]:
    """``abs(z0 - z) < 2 mm`` -> ``abs(z0 - z) < _q0_`` with _q0_ = (0.002, "length").
    Quoted strings are left alone ('5 mm' stays a string). The list gives, for each
    character of the result (and one past its end), its index in ``text``: a unit literal's
    placeholder maps to where the literal starts."""
    consts: dict[str, tuple[float, str]] = {}
    out: list[str] = []
    back: list[int] = []
    at = 0
    for i, p in enumerate(_STRING_RE.split(text.replace("·", "*"))):
        if i % 2:  # a quoted string, as written
            out.append(p)
            back.extend(range(at, at + len(p)))
            at += len(p)
            continue
        p = p.replace("µ", "u")  # one character for one: the indices hold
        bad = next((c for c in p if not c.isascii()), None)
        if bad is not None:  # Python would read a full-width 'ｚ' as the name 'z'
            raise ExpressionError(f"character {bad!r} (U+{ord(bad):04X}) not allowed in "
                                  "expressions: names and operators are ASCII", at + p.index(bad))
        piece, where, j = [], [], 0
        for m in _LITERAL_RE.finditer(p):
            try:
                factor, kind = lookup_unit(m.group(2))
            except UnitError as e:
                raise ExpressionError(str(e), at + m.start()) from None
            value = float(m.group(1)) * factor
            if not math.isfinite(value):
                raise ExpressionError(f"{m.group(0).strip()!r} is not a finite value", at + m.start())
            name = _PLACEHOLDER.format(len(consts))
            consts[name] = (value, kind)
            piece += [p[j:m.start()], name]
            where += [*range(at + j, at + m.start()), *[at + m.start()] * len(name)]
            j = m.end()
        piece.append(p[j:])
        where.extend(range(at + j, at + len(p)))
        piece = "".join(piece)
        for m in _UNKNOWN_UNIT_RE.finditer(piece):  # a number still followed by a word
            if m.group(2) not in _WORDS:
                raise ExpressionError(f"unknown unit {m.group(2)!r} in {m.group(0).strip()!r}",
                                      where[m.start()])
        out.append(piece)
        back.extend(where)
        at += len(p)
    back.append(at)
    return "".join(out), consts, back


def _const(v):
    return lambda env: v


class _Compiler:
    def __init__(self, names: dict[str, str | None], consts: dict[str, tuple[float, str]]):
        self.known = names
        self.consts = consts
        self.used: set[str] = set()

    # Each visit returns (fn, const, kind): const is not None when the value is known.
    # An error without a place is placed at the innermost node it was raised under.
    def visit(self, node: ast.AST, depth: int = 0):
        try:
            if depth > MAX_DEPTH:
                raise ExpressionError("expression is nested too deeply")
            for cls, what in _REJECT.items():
                if isinstance(node, cls):
                    raise ExpressionError(f"{what} not allowed in expressions")
            method = getattr(self, "v_" + type(node).__name__, None)
            if method is None:
                raise ExpressionError(f"{type(node).__name__} not allowed in expressions")
            return method(node, depth + 1)
        except ExpressionError as e:
            if e.offset is None:
                e.offset = node.col_offset
            raise

    def v_Constant(self, node, depth):
        v = node.value
        if isinstance(v, str):
            if len(v) > MAX_STR:
                raise ExpressionError(f"string longer than {MAX_STR} characters")
            return _const(v), v, "str"
        if isinstance(v, bool):
            return _const(v), v, "bool"
        if not isinstance(v, (int, float)):
            raise ExpressionError(f"{v!r} not allowed in expressions")
        v = float(v)
        if not math.isfinite(v):
            raise ExpressionError(f"number {node.value!r} is not finite")
        return _const(v), v, "number"

    def v_List(self, node, depth):
        items = [self.visit(e, depth) for e in node.elts]
        fns = [i[0] for i in items]
        g = lambda env: tuple(f(env) for f in fns)
        return self._fold(g, all(i[1] is not None for i in items), "list")

    def v_Name(self, node, depth):
        name = node.id
        if name in self.consts:
            v, kind = self.consts[name]
            return _const(v), v, kind
        if name in CONSTANTS:
            v = CONSTANTS[name]
            return _const(v), v, "bool"
        if name not in self.known:
            known = ", ".join(sorted(k for k in self.known))
            raise ExpressionError(f"unknown name {name!r} (signals and variables: {known})")
        self.used.add(name)
        return operator.itemgetter(name), None, self.known[name]  # env[name], without a Python frame

    def v_UnaryOp(self, node, depth):
        f, c, k = self.visit(node.operand, depth)
        if isinstance(node.op, ast.Not):
            g, k = (lambda env: not f(env)), "bool"
        elif not is_quantity(k):
            raise ExpressionError(f"cannot negate {kind_name(k)}")
        elif isinstance(node.op, ast.USub):
            g = lambda env: -f(env)
        elif isinstance(node.op, ast.UAdd):
            g = f
        else:
            raise ExpressionError("operator ~ not allowed in expressions")
        return self._fold(g, c is not None, k)

    def v_BinOp(self, node, depth):
        opcls = type(node.op)
        if opcls not in _BINOPS:
            raise ExpressionError(f"operator {type(node.op).__name__} not allowed in expressions")
        lf, lc, lk = self.visit(node.left, depth)
        rf, rc, rk = self.visit(node.right, depth)
        if opcls is ast.Pow and isinstance(rc, float) and abs(rc) > MAX_POW_EXPONENT:
            raise ExpressionError(f"exponent above {MAX_POW_EXPONENT}", node.right.col_offset)
        kind = _binop_kind(opcls, lk, lc, rk, rc, node.right.col_offset)
        op = _BINOPS[opcls]
        # specialise the common shapes: name op name, name op constant
        if lc is None and rc is not None:
            g = lambda env: op(lf(env), rc)
        elif lc is not None and rc is None:
            g = lambda env: op(lc, rf(env))
        else:
            g = lambda env: op(lf(env), rf(env))
        return self._fold(g, lc is not None and rc is not None, kind)

    def v_Compare(self, node, depth):
        parts = [self.visit(node.left, depth)] + [self.visit(c, depth) for c in node.comparators]
        for (_, ac, ak), (_, bc, bk), op, right in zip(parts, parts[1:], node.ops, node.comparators):
            _check_compare(type(op), ak, ac, bk, bc, right.col_offset)
        pairs = []
        for (af, ac, _), (bf, bc, _), op in zip(parts, parts[1:], node.ops):
            o = _CMPOPS[type(op)]
            if bc is not None:
                pairs.append(lambda env, af=af, bc=bc, o=o: o(af(env), bc))
            else:
                pairs.append(lambda env, af=af, bf=bf, o=o: o(af(env), bf(env)))
        if len(pairs) == 1:
            g = pairs[0]
        else:
            g = lambda env: all(p(env) for p in pairs)
        return self._fold(g, all(p[1] is not None for p in parts), "bool")

    def v_BoolOp(self, node, depth):
        parts = [self.visit(v, depth) for v in node.values]
        fns = [p[0] for p in parts]
        if isinstance(node.op, ast.And):
            if len(fns) == 2:
                a, b = fns
                g = lambda env: bool(a(env) and b(env))
            else:
                g = lambda env: all(f(env) for f in fns)
        else:
            if len(fns) == 2:
                a, b = fns
                g = lambda env: bool(a(env) or b(env))
            else:
                g = lambda env: any(f(env) for f in fns)
        return self._fold(g, all(p[1] is not None for p in parts), "bool")

    def v_Call(self, node, depth):
        if not isinstance(node.func, ast.Name):
            self.visit(node.func, depth)  # rejects lambdas, attributes, ... with their name
            raise ExpressionError("only abs, min, max, clip, len and norm can be called")
        if node.func.id not in FUNCTIONS:
            fname = node.func.id
            raise ExpressionError(f"function {fname!r} not allowed (allowed: {', '.join(FUNCTIONS)})")
        if node.keywords:
            raise ExpressionError("keyword arguments not allowed")
        name = node.func.id
        args = [self.visit(a, depth) for a in node.args]
        n = len(args)
        want = {"abs": (1, 1, "1 argument"), "len": (1, 1, "1 argument"),
                "clip": (3, 3, "3 arguments (x, lo, hi)"), "norm": (1, 6, "1 to 6 arguments")}
        lo, hi, text = want.get(name, (2, 64, "2 or more arguments"))
        if not lo <= n <= hi:
            raise ExpressionError(f"{name}() takes {text}, got {n}")
        fns = [a[0] for a in args]
        if name == "len":
            if args[0][2] not in ("list", "str"):
                raise ExpressionError(f"len() needs a list or a string, got {kind_name(args[0][2])}")
            f0 = fns[0]
            return self._fold(lambda env: float(len(f0(env))), args[0][1] is not None, "number")
        for a in args:
            if not is_quantity(a[2]):
                raise ExpressionError(f"{name}() needs quantities, got {kind_name(a[2])}")
        kind = args[0][2]
        for a in args[1:]:
            _check_same(kind, args[0][1], a[2], a[1], f"{name}() mixes {{}} and {{}}")
            if kind is None or kind == "number" and args[0][1] == 0:
                kind = a[2]
        if name == "abs":
            f0 = fns[0]
            g = lambda env: abs(f0(env))
        elif name == "norm":
            g = lambda env: math.sqrt(sum(f(env) ** 2 for f in fns))
        elif name == "clip":
            fx, flo, fhi = fns
            g = lambda env: min(max(fx(env), flo(env)), fhi(env))
        elif n == 2:
            fa, fb = fns
            fn = min if name == "min" else max
            g = lambda env: fn(fa(env), fb(env))
        else:
            fn = min if name == "min" else max
            g = lambda env: fn([f(env) for f in fns])
        return self._fold(g, all(a[1] is not None for a in args), kind)

    @staticmethod
    def _fold(g, constant: bool, kind):
        if not constant:
            return g, None, kind
        try:
            v = g({})
        except (ArithmeticError, ValueError, TypeError) as e:
            raise ExpressionError(f"constant part does not evaluate: {e}") from None
        if isinstance(v, int) and not isinstance(v, bool):
            v = float(v)
        if isinstance(v, float) and not math.isfinite(v):
            raise ExpressionError(f"constant part evaluates to {v}, not a finite value")
        return _const(v), v, kind


def _is_zero(c) -> bool:
    return isinstance(c, float) and c == 0


def _check_same(ak, ac, bk, bc, message: str, at: int | None = None) -> None:
    """Raise when both kinds are known and differ (a literal 0 fits any quantity); ``at``
    is the column of the right operand, where the error is placed."""
    if ak == bk:
        return
    if is_quantity(ak) and is_quantity(bk):
        if ak is None or bk is None or _is_zero(ac) or _is_zero(bc):
            return
    raise ExpressionError(message.format(kind_name(ak), kind_name(bk)), at)


def _check_compare(opcls, ak, ac, bk, bc, at: int) -> None:
    sym = _SYMBOL[opcls]
    if opcls in (ast.In, ast.NotIn):
        if bk == "str" and ak != "str":
            raise ExpressionError(f"cannot look for {kind_name(ak)} in a string ({sym})", at)
        if bk not in ("list", "str"):
            raise ExpressionError(f"'{sym}' needs a list or a string on its right, got {kind_name(bk)}", at)
        return
    if opcls not in (ast.Eq, ast.NotEq) and not (is_quantity(ak) and is_quantity(bk)):
        if not (ak == bk == "str"):
            raise ExpressionError(f"cannot order {kind_name(ak)} and {kind_name(bk)} ({sym})", at)
    _check_same(ak, ac, bk, bc, f"cannot compare {{}} with {{}} ({sym})", at)


def _binop_kind(opcls, lk, lc, rk, rc, at: int):
    if not (is_quantity(lk) and is_quantity(rk)):
        if opcls is ast.Add and lk == rk and lk in ("str", "list"):
            return lk
        raise ExpressionError(f"cannot {_VERB[opcls]} {kind_name(lk)} and {kind_name(rk)}", at)
    if opcls in (ast.Div, ast.FloorDiv, ast.Mod) and _is_zero(rc):  # at load, not a fault at run time
        raise ExpressionError(f"cannot {_VERB[opcls]} {kind_name(lk)} by zero", at)
    if opcls in (ast.Add, ast.Sub):
        _check_same(lk, lc, rk, rc, f"cannot {_VERB[opcls]} {{}} and {{}}", at)
        if lk is None or rk is None:
            return None
        return rk if _is_zero(lc) and lk == "number" else lk
    if lk is None or rk is None:  # a name of no known kind: the result is not known either
        return None
    if opcls in (ast.Mult, ast.Div, ast.FloorDiv):
        sign = 1 if opcls is ast.Mult else -1
        return kind_of(a + sign * b for a, b in zip(dimension(lk), dimension(rk)))
    if opcls is ast.Mod:  # a - b*floor(a/b): b is of a's kind, or a plain number
        if rk != lk and rk != "number":
            raise ExpressionError(f"cannot take the remainder of {kind_name(lk)} by {kind_name(rk)}", at)
        return lk
    if opcls is ast.Pow:
        if rk != "number":
            raise ExpressionError(f"an exponent is a plain number, got {kind_name(rk)}", at)
        if lk == "number":
            return "number"
        if not (isinstance(rc, float) and rc.is_integer()):
            raise ExpressionError(f"a power of {kind_name(lk)} needs a constant integer exponent", at)
        return kind_of(int(rc) * a for a in dimension(lk))
    return None


def compile_expr(text, names: dict[str, str | None]) -> Expr:
    """Compile ``text`` over the known ``names`` (name -> kind or None).

    Raises ExpressionError for anything outside the language. A bare number or
    quantity (``8 N``, ``3``) is allowed and gives a constant expression."""
    if isinstance(text, bool):
        return Expr(str(text).lower(), _const(text), frozenset(), "bool", text)
    if isinstance(text, (int, float)):
        v = float(text)
        if not math.isfinite(v):
            raise ExpressionError(f"expected a finite number, got {text!r}")
        return Expr(str(text), _const(v), frozenset(), "number", v)
    if not isinstance(text, str):
        raise ExpressionError(f"expected an expression, got {type(text).__name__}")
    if len(text) > MAX_EXPR_LEN:
        raise ExpressionError(f"expression longer than {MAX_EXPR_LEN} characters")
    if not text.strip():
        raise ExpressionError("empty expression")
    src, consts, back = _substitute_units(text)
    body = src.strip()
    lead = len(src) - len(src.lstrip())
    try:
        tree = ast.parse(body, mode="eval")
    except (SyntaxError, ValueError) as e:
        msg = getattr(e, "msg", None) or str(e)
        at = getattr(e, "offset", None)  # 1-based, in characters; 0 or None: not known
        raise ExpressionError(f"syntax error in expression {text!r}: {msg}",
                              back[min(lead + at - 1, len(back) - 1)] if at else None) from None
    except RecursionError:
        raise ExpressionError("expression is nested too deeply", back[lead]) from None
    c = _Compiler(names, consts)
    try:
        fn, const, kind = c.visit(tree.body)
    except ExpressionError as e:  # the tree's columns are UTF-8 bytes of ``body``
        chars = len(body.encode()[:e.offset].decode("utf-8", "ignore"))
        e.offset = back[lead + chars]
        raise
    return Expr(text, fn, frozenset(c.used), kind, const, _Unsubstituted(consts).visit(tree.body))


def conjuncts(e: Expr, names: dict[str, str | None]) -> list[Expr]:
    """The operands of ``e``'s top-level ``and`` (nested ones flattened), each compiled on
    its own over ``names``, or ``[e]`` when it is none: a guard judged part by part (the
    feasibility check knows some of the names a guard reads, not all)."""
    if not isinstance(e.text, str):
        return [e]
    src, consts, _ = _substitute_units(e.text)
    todo, out = [ast.parse(src.strip(), mode="eval").body], []
    while todo:
        node = todo.pop(0)
        if isinstance(node, ast.BoolOp) and isinstance(node.op, ast.And):
            todo[:0] = node.values
            continue
        c = _Compiler(names, consts)
        fn, const, kind = c.visit(node)
        out.append(Expr(ast.unparse(_Unsubstituted(consts).visit(node)), fn, frozenset(c.used), kind, const))
    return out


class _Unsubstituted(ast.NodeTransformer):
    """Put the unit constants back as numbers, for analyses that read the tree."""

    def __init__(self, consts):
        self.consts = consts

    def visit_Name(self, node):
        if node.id in self.consts:
            return ast.copy_location(ast.Constant(self.consts[node.id][0]), node)
        return node


_ASSIGN_RE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(\+=|-=|=)(?!=)\s*(.*)$", re.S)


def compile_assignment(text, variables: dict[str, str | None], names: dict[str, str | None]) -> Assignment:
    """Compile ``z0 = z``, ``z0 = z0 - 11 mm``, ``layer += 1``, ``seen = seen + [layer]``.
    The target must be one of ``variables``; the right side may read any of ``names``."""
    if not isinstance(text, str):
        raise ExpressionError(f"expected an assignment such as 'z0 = z', got {text!r}")
    m = _ASSIGN_RE.match(text)
    if not m:
        raise ExpressionError(f"expected an assignment such as 'z0 = z', got {text!r}")
    target, op, rhs = m.groups()
    if target not in variables:
        what = "a signal, not a variable" if target in names else "not a declared variable"
        raise ExpressionError(f"cannot assign to {target!r}: {what} (variables: "
                              f"{', '.join(sorted(variables)) or 'none'})", m.start(1))
    # ``layer += 1`` is compiled as ``layer + (1)``: the right side starts ``shift`` later
    shift = len(target) + 4 if op != "=" else 0
    try:
        expr = compile_expr(f"{target} {op[0]} ({rhs})" if shift else rhs, names)
        _check_same(variables[target], None, expr.kind, expr.const,
                    f"cannot assign {{1}} to {target!r}, which holds {{0}}")
    except ExpressionError as e:
        e.offset = m.start(3) + max(e.offset - shift, 0) if e.offset is not None else m.start(3)
        raise
    return Assignment(text, target, expr, expr.names)


__all__ = ["Expr", "Assignment", "compile_expr", "compile_assignment", "conjuncts", "FUNCTIONS",
           "MAX_EXPR_LEN", "LimitError", "kind_of_value", "kind_name"]
