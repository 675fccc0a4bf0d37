"""Conjunctive matching of percept patterns, relations and tests, with planned joins.

Never enumerates permutations: conditions are ordered so each one is joined on variables
already bound (hash lookups on beliefs, name lookups on percepts) and numeric tests that
pin a percept attribute to a bound value are turned into range lookups (bisect on a
sorted attribute index); the plans are compiled in :mod:`icarus.plans`, the indexes
are :mod:`icarus.indexes`. Two percept patterns of one clause never match the same
percept; a negated literal holds when no belief matches it.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from collections.abc import Iterator, Mapping, Sequence

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .bounds import spans
from .budget import SOLUTION_COST, Budget, OverBudget
from .errors import EvalError
from .indexes import BeliefIndex, PerceptIndex
from .interp import DEFAULT_TOLERANCE, UNBOUND
from .plans import _BIND, _CONST, _SAME, INF, Plan, _located, located, plan
from .terms import Literal, Var

__all__ = ["BeliefIndex", "Bindings", "PerceptIndex", "Plan", "located", "plan", "run", "solve",
           "substitute"]

Bindings = dict[Var, object]
UNB = UNBOUND

# -- execution -------------------------------------------------------------------------
#
# A depth-first search over the plan's steps: one handler per kind of step, each calling
# the next step's handler on what it bound. The search's state is one _Search.


class _Stop(Exception):
    pass


class _Over(Exception):
    pass


class _Search:
    __slots__ = ("steps", "handlers", "n", "env", "out", "emit", "limit", "cap", "spent",
                 "used", "pi", "bi", "seed")

    def __init__(self, pl: Plan, pi: PerceptIndex, bi: BeliefIndex, env: list, emit, limit, cap,
                 seed):
        self.steps, self.n = pl.steps, len(pl.steps)
        if pl.handlers is None:
            pl.handlers = tuple(_HANDLERS[st[0]] for st in pl.steps) + (_solution,)
        self.handlers = pl.handlers
        self.env, self.emit, self.limit, self.cap = env, emit, limit, cap
        self.out: list = []
        self.spent = 0
        self.used: set[int] = set()
        self.pi, self.bi, self.seed = pi, bi, seed


def run(
    pl: Plan,
    pi: PerceptIndex,
    bi: BeliefIndex,
    bindings: Mapping[Var, object] | None = None,
    emit=None,
    limit: int | None = None,
    budget: Budget | None = None,
    seed: Sequence | None = None,
) -> list:
    """Every solution of the plan, in a stable order: ``emit(env)`` of each (default: a
    dict Var -> value of the bound variables), at most ``limit`` of them. Rows tried and
    solutions are charged to ``budget``: :class:`OverBudget` when it runs out. ``seed``:
    the candidates of the first step instead of its look-up (percept indexes of the type
    and name it wants, or beliefs of the arity and constants it wants; a seeded plan,
    :func:`icarus.plans.plan` with ``first``)."""
    env = [UNB] * len(pl.slots)
    for v, x in (bindings or {}).items():
        if v in pl.slots:
            env[pl.slots[v]] = x
    if emit is None:
        names = pl.names

        def emit(e):
            return {names[i]: x for i, x in enumerate(e) if x is not UNB}
    cap = INF if budget is None else budget.limit - budget.spent
    s = _Search(pl, pi, bi, env, emit, limit, cap, seed)
    try:
        s.handlers[0](s, 0)
    except _Stop:
        pass
    except _Over:
        raise OverBudget(f"join budget of {budget.limit} rows per cycle exhausted") from None
    finally:
        if budget is not None:
            budget.spent += s.spent
    return s.out


def _solution(s: _Search, k: int) -> None:
    s.spent += SOLUTION_COST
    if s.spent > s.cap:
        raise _Over
    s.out.append(s.emit(s.env))
    if s.limit is not None and len(s.out) >= s.limit:
        raise _Stop


def _test(s: _Search, k: int) -> None:
    env = s.env
    for fn, expr in s.steps[k][1]:
        try:
            x = fn(env)
        except EvalError as exc:
            raise _located(exc, expr, "test") from None
        if x is None or x is False or x == "nil":
            return
    s.handlers[k + 1](s, k + 1)


def _neg(s: _Search, k: int) -> None:
    st = s.steps[k]
    env = s.env
    key = tuple(env[x] if isvar else x for isvar, x in st[3])
    if not s.bi.lookup(st[1], st[2], key):
        s.handlers[k + 1](s, k + 1)


def _lit(s: _Search, k: int) -> None:
    _, pred, mask, keyspec, specs, arity = s.steps[k]
    env = s.env
    if k == 0 and s.seed is not None:
        facts = s.seed
    else:
        facts = s.bi.lookup(pred, mask, tuple(env[x] if isvar else x for isvar, x in keyspec))
    s.spent += len(facts)
    if s.spent > s.cap:
        raise _Over
    nxt = s.handlers[k + 1]
    for fact in facts:
        if len(fact) != arity:
            continue
        bound = []
        ok = True
        for (mode, x), v in zip(specs, fact, strict=True):
            if mode == _BIND:
                env[x] = v
                bound.append(x)
            elif mode == _SAME:
                if env[x] != v:
                    ok = False
                    break
            # _CONST and _BOUND positions matched through the index key (or the seed)
        if ok:
            nxt(s, k + 1)
        for x in bound:
            env[x] = UNB


def _percept(s: _Search, k: int) -> None:
    _, ptype, (nmode, ns), attrs, ranges = s.steps[k]
    env, pi = s.env, s.pi
    if k == 0 and s.seed is not None:
        cands = s.seed
        s.spent += len(cands)
    elif nmode != _BIND:
        i = pi.by_name.get((ptype, ns if nmode == _CONST else env[ns]))
        cands = () if i is None else (i,)  # at most one row per row before: not charged
    else:
        cands = _range_candidates(pi, ptype, ranges, env) if ranges else pi.by_type.get(ptype, ())
        s.spent += len(cands)
    if s.spent > s.cap:
        raise _Over
    used, attrs_of, percepts, nxt = s.used, pi.attrs, pi.percepts, s.handlers[k + 1]
    for i in cands:
        if i in used:
            continue
        a = attrs_of[i]
        bound = []
        ok = True
        if nmode == _BIND:
            env[ns] = percepts[i].name
            bound.append(ns)
        for attr, mode, x in attrs:
            if attr not in a:
                ok = False
                break
            v = a[attr]
            if mode == _BIND:
                env[x] = v
                bound.append(x)
            elif mode == _CONST:
                if v != x:
                    ok = False
                    break
            elif env[x] != v:
                ok = False
                break
        if ok:
            used.add(i)
            nxt(s, k + 1)
            used.discard(i)
        for x in bound:
            env[x] = UNB


_HANDLERS = {"test": _test, "neg": _neg, "lit": _lit, "percept": _percept}


def _range_candidates(pi: PerceptIndex, ptype: str, ranges, env):
    """Percepts whose attributes lie in the ranges the tests allow: bisect on the first
    attribute, then filter on the others. Ranges are widened by a hair: they only prune,
    the tests decide. A range with an interval function (``icarus.bounds``) is bounded by
    the span of the expression over the percepts' other attributes."""
    bounds: dict[str, list[float]] = {}
    span = None
    for attr, op, fn, tol, ivfn in ranges:
        if ivfn is None:
            v = fn(env)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                continue
            lo = hi = v
        else:
            span = span or spans(pi, ptype)
            iv = ivfn(env, span)
            if iv is None:
                continue
            lo, hi = iv
        b = bounds.setdefault(attr, [-INF, INF])
        if op == "=":
            b[0], b[1] = max(b[0], lo - tol), min(b[1], hi + tol)
        elif op in (">=", ">"):
            b[0] = max(b[0], lo - tol)
        else:
            b[1] = min(b[1], hi + tol)
    if not bounds:
        return pi.by_type.get(ptype, ())
    items = list(bounds.items())
    attr, (lo, hi) = items[0]
    vals, idx, other = pi.sorted_attr(ptype, attr)
    cands = idx[bisect_left(vals, lo - 1e-12) : bisect_right(vals, hi + 1e-12)] + other
    if len(items) > 1:
        attrs = pi.attrs
        for a, (lo, hi) in items[1:]:
            lo, hi = lo - 1e-12, hi + 1e-12
            cands = [i for i in cands if _in(attrs[i].get(a), lo, hi)]  # (a) present: a pattern attr
    return sorted(cands)


def _in(v, lo: float, hi: float) -> bool:
    """In range, or not a number (then the test itself decides, or raises)."""
    return not isinstance(v, (int, float)) or isinstance(v, bool) or lo <= v <= hi


def solve(
    pl: Plan,
    percepts: PerceptIndex,
    beliefs: BeliefIndex,
    bindings: Mapping[Var, object] | None = None,
    tol: float = DEFAULT_TOLERANCE,
    limit: int | None = None,
    budget: Budget | None = None,
) -> Iterator[Bindings]:
    """Every binding set satisfying the planned conditions, in a stable order."""
    return iter(run(pl, percepts, beliefs, bindings, None, limit, budget))


def substitute(lit: Literal, b: Mapping[Var, object]) -> Literal:
    return Literal(
        lit.pred, tuple(b.get(a, a) if isinstance(a, Var) else a for a in lit.args), lit.negated
    )
