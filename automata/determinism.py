"""Nondeterminism: two transitions of one state on one event whose guards can both hold,
with no ``priority:`` to order them, is an error (which one fires would depend on file
order by accident).

Guards are analysed symbolically, not sampled: each is put in disjunctive normal form
over *atoms* ``term op constant`` (``z0 - z > 6 mm``, ``layer == 7``, ``kind == 'ring'``,
a boolean variable; ``a < b`` between two terms reads as ``a - b < 0``), and two guards are exclusive when every pair of their conjunctions
contradicts on some term (disjoint intervals, different required values). Anything the
analysis cannot read (a call, ``==`` between two names) is taken as "may hold", so
the check errs on the side of asking for a priority; it never misses an overlap.
"""

from __future__ import annotations

import ast
import itertools
import math

from .schema import Task

MAX_TERMS = 64  # conjunctions kept per guard; beyond that a guard counts as "may hold"

_FLIP = {ast.Lt: ast.Gt, ast.Gt: ast.Lt, ast.LtE: ast.GtE, ast.GtE: ast.LtE,
         ast.Eq: ast.Eq, ast.NotEq: ast.NotEq}
# an interval's end where it has no bound: open, at infinity
_NO_LOWER, _NO_UPPER = (-math.inf, False), (math.inf, False)
_NEGATE = {ast.Lt: ast.GtE, ast.GtE: ast.Lt, ast.Gt: ast.LtE, ast.LtE: ast.Gt,
           ast.Eq: ast.NotEq, ast.NotEq: ast.Eq}


def _const(node):
    if isinstance(node, ast.Constant) and not isinstance(node.value, bool):
        return True, node.value
    if isinstance(node, ast.Name) and node.id in ("true", "false"):  # Python's True is a Constant
        return True, node.id == "true"
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub) and \
            isinstance(node.operand, ast.Constant) and isinstance(node.operand.value, (int, float)):
        return True, -node.operand.value
    return False, None


def _atom(term, opcls, value):
    """One condition on ``term`` as a list of alternatives (a DNF)."""
    key = ast.dump(term)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        v = float(value)
        if opcls is ast.NotEq:
            return [[(key, "num", (*_NO_LOWER, v, False))], [(key, "num", (v, False, *_NO_UPPER))]]
        lo, lc, hi, hc = {ast.Lt: (*_NO_LOWER, v, False), ast.LtE: (*_NO_LOWER, v, True),
                          ast.Gt: (v, False, *_NO_UPPER), ast.GtE: (v, True, *_NO_UPPER),
                          ast.Eq: (v, True, v, True)}[opcls]
        return [[(key, "num", (lo, lc, hi, hc))]]
    if opcls in (ast.Eq, ast.NotEq):
        return [[(key, "eq" if opcls is ast.Eq else "ne", value)]]
    return [[]]  # ordering of strings: not analysed


def dnf(node, neg: bool = False):
    """Disjunctive normal form: a list of conjunctions (lists of atoms); [[]] = may hold."""
    if isinstance(node, ast.BoolOp):
        parts = [dnf(v, neg) for v in node.values]
        conj = isinstance(node.op, ast.And) != neg
        if not conj:
            out = [c for p in parts for c in p]
        else:
            out = [[]]
            for p in parts:
                out = [a + b for a, b in itertools.product(out, p)]
                if len(out) > MAX_TERMS:
                    return [[]]
        return out if len(out) <= MAX_TERMS else [[]]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
        return dnf(node.operand, not neg)
    if isinstance(node, ast.Compare):
        terms = [node.left] + list(node.comparators)
        out = [[]]
        alts = []
        for a, b, op in zip(terms, terms[1:], node.ops):
            opcls = type(op)
            if opcls not in _FLIP:
                return [[]]
            if neg and len(node.ops) > 1:
                return [[]]  # not (a < b < c): not analysed
            if neg:
                opcls = _NEGATE[opcls]
            ka, va = _const(a)
            kb, vb = _const(b)
            if kb and not ka:
                alts.append(_atom(a, opcls, vb))
            elif ka and not kb:
                alts.append(_atom(b, _FLIP[opcls], va))
            elif not ka and not kb and opcls not in (ast.Eq, ast.NotEq):
                # a op b between two names: the atom (a - b) op 0 (layer > layers)
                alts.append(_atom(ast.BinOp(a, ast.Sub(), b), opcls, 0.0))
            else:
                alts.append([[]])
        for p in alts:
            out = [x + y for x, y in itertools.product(out, p)]
        return out
    known, value = _const(node)
    if known and isinstance(value, bool) or isinstance(node, ast.Constant) and isinstance(node.value, bool):
        value = node.value if isinstance(node, ast.Constant) else value
        return [[]] if value != neg else []  # true: may hold; false: never
    if isinstance(node, ast.Name) and not known:
        return [[(ast.dump(node), "eq", not neg)]]
    return [[]]


def _satisfiable(conj) -> bool:
    intervals: dict[str, tuple] = {}
    eq: dict[str, object] = {}
    ne: dict[str, set] = {}
    for key, what, v in conj:
        if what == "num":
            lo, lc, hi, hc = intervals.get(key, (*_NO_LOWER, *_NO_UPPER))
            nlo, nlc, nhi, nhc = v
            if nlo > lo or nlo == lo and not nlc:
                lo, lc = nlo, nlc
            if nhi < hi or nhi == hi and not nhc:
                hi, hc = nhi, nhc
            if lo > hi or lo == hi and not (lc and hc):
                return False
            intervals[key] = (lo, lc, hi, hc)
        elif what == "eq":
            if key in eq and eq[key] != v or v in ne.get(key, ()):
                return False
            eq[key] = v
        else:
            if key in eq and eq[key] == v:
                return False
            ne.setdefault(key, set()).add(v)
    return True


def may_both_hold(g1, g2) -> bool:
    """Whether guards (Expr or None for "always") can hold at the same time."""
    return _overlap(_dnf_of(g1), _dnf_of(g2))


def _dnf_of(guard):
    """The guard's DNF, or None for a guard that may always hold (none, or unreadable)."""
    if guard is None or guard.tree is None:
        return None
    return dnf(guard.tree)


def _overlap(d1, d2) -> bool:
    if d1 is None or d2 is None:
        return True
    return any(_satisfiable(c1 + c2) for c1 in d1 for c2 in d2)


def _hull(conjs, key):
    """The interval of ``key`` that every conjunction keeps it in, joined over them
    (closed, so touching counts as overlapping); None when some conjunction leaves it free."""
    lo, hi = math.inf, -math.inf
    for c in conjs:
        ivs = [v for k, what, v in c if k == key and what == "num"]
        if not ivs:
            return None
        lo = min(lo, max(v[0] for v in ivs))
        hi = max(hi, min(v[2] for v in ivs))
    return lo, hi


def _candidate_pairs(trs, dnfs):
    """Pairs of transitions that may overlap. Guards that all bound one term
    (``layer == 1``, ``layer == 2``, ...) are swept in the order of their intervals,
    so only neighbours whose intervals meet are compared: n log n, not n²."""
    n = len(trs)
    keys = None
    for d in dnfs:
        if d is None or not d:
            keys = None
            break
        ks = {k for c in d for k, what, _ in c if what == "num"}
        keys = ks if keys is None else keys & ks
        if not keys:
            break
    hulls = None
    for key in sorted(keys or ()):
        hulls = [_hull(d, key) for d in dnfs]
        if all(h is not None for h in hulls):
            break
        hulls = None
    if hulls is None or n < 8:
        yield from itertools.combinations(range(n), 2)
        return
    order = sorted(range(n), key=lambda i: hulls[i][0])
    active: list[int] = []
    for i in order:
        lo = hulls[i][0]
        active = [j for j in active if hulls[j][1] >= lo]
        for j in active:
            yield (j, i) if j < i else (i, j)
        active.append(i)


def check_determinism(task: Task) -> None:
    for st in task.all_states().values():
        by_event: dict[str, list] = {}
        for tr in st.transitions:
            by_event.setdefault(tr.on, []).append(tr)
        for ev, trs in by_event.items():
            dnfs = [_dnf_of(tr.guard) for tr in trs]
            for ia, ib in sorted(_candidate_pairs(trs, dnfs)):
                a, b = trs[ia], trs[ib]
                if a.priority is not None and b.priority is not None and a.priority != b.priority:
                    continue
                if _overlap(dnfs[ia], dnfs[ib]):
                    how = "neither has a guard" if a.guard is None and b.guard is None else \
                        "their guards can both hold"
                    raise b.loc.error(
                        f"state {st.name!r}: two transitions on {ev!r} (lines {a.loc.line} and "
                        f"{b.loc.line}) can fire together: {how}; make the guards exclusive or "
                        f"give them different 'priority:'")
