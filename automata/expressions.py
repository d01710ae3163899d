"""A restricted expression evaluator for guards, detector signals and ``do:`` actions.

Never Python ``eval``/``exec``: the text is parsed with ``ast.parse(mode="eval")``, every
node is checked against a short whitelist, and the tree is compiled once into nested
closures over one environment dict (signals + variables), so evaluating a guard each
1 ms tick costs well under a microsecond or two instead of re-walking the AST.

Allowed: numbers, numbers with units (``2 mm``, ``30 N`` are turned into SI numbers
before parsing), names of signals and variables, unary ``- + not``, binary
``+ - * / // % **``, comparisons (chains too), ``and or``, and calls to ``abs min max
clip``. Everything else (attributes, subscripts, strings, lambdas, comprehensions,
keyword arguments, unknown names) is rejected at load time.

A light dimension check runs at compile time: each name has a quantity kind (length,
force, ...), literals carry their unit's kind, and adding or comparing different kinds
(``z > 3 N``) is an error. A plain ``0`` compares with anything.
"""

from __future__ import annotations

import ast
import math
import operator
import re
from dataclasses import dataclass, field
from typing import Callable

from .errors import ExpressionError
from .units import UNITS

MAX_EXPR_LEN = 300   # characters of expression text
MAX_DEPTH = 40       # nesting of the syntax tree
MAX_POW_EXPONENT = 64

FUNCTIONS = ("abs", "min", "max", "clip")

Env = dict
Fn = Callable[[Env], float]

_UNIT_ALT = "|".join(re.escape(u) for u in sorted(UNITS, key=len, reverse=True))
_LITERAL_RE = re.compile(
    rf"(?<![A-Za-z0-9_.])((?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?)\s*({_UNIT_ALT})(?![A-Za-z0-9_])")
_PLACEHOLDER = "_q{}_"

_BINOPS = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod,
           ast.Pow: operator.pow}
_CMPOPS = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt,
           ast.GtE: operator.ge, ast.Eq: operator.eq, ast.NotEq: operator.ne}
_SYMBOL = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.FloorDiv: "//",
           ast.Mod: "%", ast.Pow: "**", ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">",
           ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}

_REJECT = {
    ast.Attribute: "attribute access", ast.Subscript: "indexing", ast.Lambda: "lambda",
    ast.ListComp: "comprehensions", ast.SetComp: "comprehensions",
    ast.DictComp: "comprehensions", ast.GeneratorExp: "comprehensions",
    ast.List: "lists", ast.Tuple: "tuples", ast.Dict: "dicts", ast.Set: "sets",
    ast.JoinedStr: "strings", ast.Starred: "starred arguments", ast.IfExp: "if-expressions",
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
    kind: str | None = None  # quantity kind of the result, None when unknown
    const: float | None = None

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
        env[self.target] = self.expr.fn(env)


def _substitute_units(text: str) -> tuple[str, dict[str, tuple[float, str]]]:
    """``abs(z0 - z) < 2 mm`` -> ``abs(z0 - z) < _q0_`` with _q0_ = (0.002, "length")."""
    consts: dict[str, tuple[float, str]] = {}

    def repl(m: re.Match) -> str:
        factor, kind = UNITS[m.group(2)]
        name = _PLACEHOLDER.format(len(consts))
        consts[name] = (float(m.group(1)) * factor, kind)
        return name

    return _LITERAL_RE.sub(repl, text.replace("·", "*")), consts


class _Compiler:
    def __init__(self, names: dict[str, str | None], consts: dict[str, tuple[float, str]]):
        self.known = names
        self.consts = consts
        self.used: set[str] = set()

    # Each visit returns (fn, const, kind): const is not None when the value is known.
    def visit(self, node: ast.AST, depth: int = 0):
        if depth > MAX_DEPTH:
            raise ExpressionError("expression is nested too deeply")
        for cls, what in _REJECT.items():
            if isinstance(node, cls):
                raise ExpressionError(f"{what} not allowed in expressions", _col(node))
        method = getattr(self, "v_" + type(node).__name__, None)
        if method is None:
            raise ExpressionError(f"{type(node).__name__} not allowed in expressions", _col(node))
        return method(node, depth + 1)

    def v_Constant(self, node, depth):
        v = node.value
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            what = "strings" if isinstance(v, str) else repr(v)
            raise ExpressionError(f"{what} not allowed in expressions", _col(node))
        v = float(v)
        return (lambda env: v), v, "number"

    def v_Name(self, node, depth):
        name = node.id
        if name in self.consts:
            v, kind = self.consts[name]
            return (lambda env: v), v, kind
        if name not in self.known:
            known = ", ".join(sorted(k for k in self.known))
            raise ExpressionError(f"unknown name {name!r} (signals and variables: {known})",
                                  _col(node))
        self.used.add(name)
        return (lambda env: env[name]), None, self.known[name]

    def v_UnaryOp(self, node, depth):
        f, c, k = self.visit(node.operand, depth)
        if isinstance(node.op, ast.USub):
            g = lambda env: -f(env)
        elif isinstance(node.op, ast.UAdd):
            g = f
        elif isinstance(node.op, ast.Not):
            g, k = (lambda env: not f(env)), "bool"
        else:
            raise ExpressionError("operator not allowed", _col(node))
        return self._fold(g, c is not None, k)

    def v_BinOp(self, node, depth):
        opcls = type(node.op)
        if opcls not in _BINOPS:
            raise ExpressionError("operator not allowed in expressions", _col(node))
        lf, lc, lk = self.visit(node.left, depth)
        rf, rc, rk = self.visit(node.right, depth)
        if opcls is ast.Pow and rc is not None and abs(rc) > MAX_POW_EXPONENT:
            raise ExpressionError(f"exponent above {MAX_POW_EXPONENT}", _col(node))
        kind = _binop_kind(opcls, lk, lc, rk, rc)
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
        for (_, ac, ak), (_, bc, bk), op in zip(parts, parts[1:], node.ops):
            _check_same(ak, ac, bk, bc, f"cannot compare {{}} with {{}} ({_SYMBOL[type(op)]})")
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
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            fname = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(node.func)
            raise ExpressionError(f"function {fname!r} not allowed (allowed: {', '.join(FUNCTIONS)})",
                                  _col(node))
        if node.keywords:
            raise ExpressionError("keyword arguments not allowed", _col(node))
        name = node.func.id
        args = [self.visit(a, depth) for a in node.args]
        n = len(args)
        if name == "abs" and n != 1 or name == "clip" and n != 3 or name in ("min", "max") and n < 2:
            want = {"abs": "1 argument", "clip": "3 arguments (x, lo, hi)"}.get(name, "2 or more arguments")
            raise ExpressionError(f"{name}() takes {want}, got {n}", _col(node))
        kind = args[0][2]
        for a in args[1:]:
            _check_same(kind, args[0][1], a[2], a[1], f"{name}() mixes {{}} and {{}}")
            if kind is None or kind == "number" and args[0][1] == 0:
                kind = a[2]
        fns = [a[0] for a in args]
        if name == "abs":
            f0 = fns[0]
            g = lambda env: abs(f0(env))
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
        except (ArithmeticError, ValueError) as e:
            raise ExpressionError(f"constant part does not evaluate: {e}")
        if isinstance(v, bool):
            return (lambda env: v), v, kind
        v = float(v)
        return (lambda env: v), v, kind


def _col(node) -> int:
    return getattr(node, "col_offset", 0)


def _is_zero(c) -> bool:
    return c is not None and c == 0


def _check_same(ak, ac, bk, bc, message: str) -> None:
    """Raise when both kinds are known and differ (a literal 0 fits any kind)."""
    if ak is None or bk is None or ak == bk or _is_zero(ac) or _is_zero(bc):
        return
    names = [k if k != "number" else "a plain number" for k in (ak, bk)]
    raise ExpressionError(message.format(*names))


def _binop_kind(opcls, lk, lc, rk, rc):
    if opcls in (ast.Add, ast.Sub):
        _check_same(lk, lc, rk, rc, f"cannot {'add' if opcls is ast.Add else 'subtract'} {{}} and {{}}")
        if lk is None or rk is None:
            return None
        return rk if _is_zero(lc) and lk == "number" else lk
    if opcls is ast.Mult:
        if lk == "number":
            return rk
        if rk == "number":
            return lk
        return None
    if opcls in (ast.Div, ast.FloorDiv):
        if rk == "number":
            return lk
        if lk is not None and lk == rk:
            return "number"
        return None
    if opcls is ast.Mod:
        return lk
    if opcls is ast.Pow:
        return "number" if lk == rk == "number" else None
    return None


def compile_expr(text, names: dict[str, str | None]) -> Expr:
    """Compile ``text`` over the known ``names`` (name -> quantity kind or None).

    Raises ExpressionError for anything outside the language. A bare number or
    quantity (``8 N``, ``3``) is allowed and gives a constant expression."""
    if isinstance(text, bool):
        raise ExpressionError("expected an expression, got a boolean")
    if isinstance(text, (int, float)):
        v = float(text)
        return Expr(str(text), lambda env: v, frozenset(), "number", v)
    if not isinstance(text, str):
        raise ExpressionError(f"expected an expression, got {type(text).__name__}")
    if len(text) > MAX_EXPR_LEN:
        raise ExpressionError(f"expression longer than {MAX_EXPR_LEN} characters")
    if not text.strip():
        raise ExpressionError("empty expression")
    src, consts = _substitute_units(text)
    try:
        tree = ast.parse(src.strip(), mode="eval")
    except SyntaxError as e:
        raise ExpressionError(f"syntax error in expression {text!r}: {e.msg}",
                              max((e.offset or 1) - 1, 0)) from None
    c = _Compiler(names, consts)
    fn, const, kind = c.visit(tree.body)
    return Expr(text, fn, frozenset(c.used), kind, const)


_ASSIGN_RE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(\+=|-=|=)(?!=)\s*(.*)$", re.S)


def compile_assignment(text, variables: dict[str, str | None], names: dict[str, str | None]) -> Assignment:
    """Compile ``z0 = z``, ``z0 = z0 - 11 mm``, ``layer += 1``. The target must be one
    of ``variables``; the right side may read any of ``names``."""
    if not isinstance(text, str):
        raise ExpressionError(f"expected an assignment such as 'z0 = z', got {text!r}")
    m = _ASSIGN_RE.match(text)
    if not m:
        raise ExpressionError(f"expected an assignment such as 'z0 = z', got {text!r}")
    target, op, rhs = m.groups()
    if target not in variables:
        what = "a signal, not a variable" if target in names else "not a declared variable"
        raise ExpressionError(f"cannot assign to {target!r}: {what} (variables: "
                              f"{', '.join(sorted(variables)) or 'none'})")
    if op != "=":
        rhs = f"{target} {op[0]} ({rhs})"
    expr = compile_expr(rhs, names)
    _check_same(variables[target], None, expr.kind, expr.const,
                f"cannot assign {{1}} to {target!r}, which holds {{0}}")
    return Assignment(text, target, expr, expr.names)


__all__ = ["Expr", "Assignment", "compile_expr", "compile_assignment", "FUNCTIONS", "MAX_EXPR_LEN"]
