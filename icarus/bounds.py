"""Looser range look-ups for seeded plans: a test that relates an attribute of a percept
pattern to other attributes of the same pattern still bounds it.

``(> ?oy (- ?y ?w))`` with ?oy bound and ?y, ?w attributes of the pattern looked up gives
``?y < ?oy + ?w``, and ?w lies between the least and the greatest width any percept of the
type has: so ``?y < ?oy + max(w)``. The bound is found by interval arithmetic (+, -, * and
/ of numbers, bound variables and such attributes); when an attribute has a value that is
not a number, there is no bound. Ranges only prune candidates, the tests decide.
"""

from __future__ import annotations

import math

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .terms import Call, PerceptPattern, Var, expr_vars

_FLIP = {"=": "=", "equal": "=", "eq": "=", "<=": ">=", ">=": "<=", "<": ">", ">": "<"}
_ARITH = {"+", "-", "*", "/"}


def loose_ranges(p: PerceptPattern, bound: set[Var], tests) -> tuple:
    """(attribute, op, expression, its attribute variables) for each test that puts an
    unbound attribute variable ``v`` of ``p``, alone or added or subtracted on one side,
    against what is bound and other attributes of ``p``."""
    attr_of = {t: a for a, t in p.attrs if isinstance(t, Var) and t not in bound}
    found = []
    for t, vs in tests:
        if not (isinstance(t, Call) and t.fn in _FLIP and len(t.args) == 2):
            continue
        if not vs <= bound | set(attr_of) or not any(v in attr_of for v in vs):
            continue
        a, b = t.args
        fn = "=" if t.fn in ("equal", "eq") else t.fn
        for side, other, op in ((a, b, fn), (b, a, _FLIP[fn])):  # side op other
            for v, e, o in _isolate(side, other, op, attr_of):
                others = {x: attr_of[x] for x in expr_vars(e) if x in attr_of}
                if v not in others and _linear(e):
                    found.append((attr_of[v], o, e, others))
    return tuple(found)


def _isolate(side, other, op: str, attr_of):
    """(v, e, op'): ``v op' e`` follows from ``side op other``, for an attribute variable
    ``v`` standing alone in ``side`` or as a term of a sum or difference."""
    if isinstance(side, Var) and side in attr_of:
        yield side, other, op
    if not (isinstance(side, Call) and side.fn in ("+", "-") and len(side.args) >= 2):
        return
    for k, v in enumerate(side.args):
        if not (isinstance(v, Var) and v in attr_of) or side.args.count(v) != 1:
            continue
        rest = side.args[:k] + side.args[k + 1:]
        if side.fn == "+":  # v + rest op other  =>  v op other - rest
            yield v, Call("-", (other, *rest)), op
        elif k == 0:  # v - rest op other  =>  v op other + rest
            yield v, Call("+", (other, *rest)), op
        else:  # a - v - rest op other  =>  v op~ a - rest - other
            yield v, Call("-", (rest[0], *rest[1:], other)), _FLIP[op]


def _linear(e) -> bool:
    if isinstance(e, Call):
        return e.fn in _ARITH and bool(e.args) and all(_linear(a) for a in e.args)
    return isinstance(e, Var) or (isinstance(e, (int, float)) and not isinstance(e, bool))


def interval_fn(e, slots: dict[Var, int], others: dict[Var, str]):
    """``fn(env, span)``: the interval (lo, hi) of ``e`` with bound variables read from
    ``env`` and attribute variables spanning ``span(attr)``; None when unknown."""
    if isinstance(e, Var):
        if e in others:
            a = others[e]
            return lambda env, span: span(a)
        s = slots[e]
        return lambda env, span: _point(env[s])
    if not isinstance(e, Call):
        return lambda env, span: (e, e)
    parts = [interval_fn(a, slots, others) for a in e.args]
    fn = e.fn

    def f(env, span):
        xs = []
        for part in parts:
            x = part(env, span)
            if x is None:
                return None
            xs.append(x)
        return _combine(fn, xs)

    return f


def _point(v):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v):
        return None
    return v, v


def _combine(fn: str, xs: list[tuple[float, float]]):
    if fn == "+":
        return sum(x[0] for x in xs), sum(x[1] for x in xs)
    if fn == "-":
        if len(xs) == 1:
            return -xs[0][1], -xs[0][0]
        return (xs[0][0] - sum(x[1] for x in xs[1:]), xs[0][1] - sum(x[0] for x in xs[1:]))
    if len(xs) == 1:  # (* x) is x; (/ x) is 1/x
        xs = [(1, 1), xs[0]] if fn == "/" else xs
    r = xs[0]
    for lo, hi in xs[1:]:
        if fn == "/":
            if lo <= 0 <= hi:
                return None
            lo, hi = 1 / hi, 1 / lo
        ends = (r[0] * lo, r[0] * hi, r[1] * lo, r[1] * hi)
        if any(math.isnan(x) for x in ends):
            return None
        r = (min(ends), max(ends))
    return r


def spans(pi, ptype: str):
    """``span(attr)``: least and greatest value of ``attr`` over the percepts of ``ptype``
    in ``pi`` that have it; None if one of them is not a number (or is NaN), or none has it.
    Computed once per index."""
    cache = pi.__dict__.setdefault("_spans", {})

    def span(attr):
        key = (ptype, attr)
        if key not in cache:
            vals, _, other = pi.sorted_attr(ptype, attr)
            cache[key] = None if other or not vals or any(math.isnan(v) for v in vals) \
                else (min(vals), max(vals))
        return cache[key]

    return span
