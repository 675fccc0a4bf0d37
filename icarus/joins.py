"""A plan's steps compiled into closures, one per step, each calling the next on what it bound.

:func:`icarus.match.run` executes a plan as a depth-first search; each step of
:mod:`icarus.plans` becomes a function of the search's state with what it reads of its step
(type, slots, constants, the next step) fixed when it is built, so a join step does no
dispatch and no unpacking of its instruction: look-ups by a bound name check existence only,
a percept pattern whose type no other pattern of the clause has skips the check that two
patterns match different percepts (and a clause with more patterns of a type than there
are percepts of it is not searched), and keys are built by :func:`operator.itemgetter` (:func:`tuple_of`). The
search visits candidates in the same order, and charges the same rows, as the instructions
say (:mod:`icarus.budget`).
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from operator import itemgetter

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .bounds import spans
from .budget import SOLUTION_COST
from .errors import EvalError
from .interp import UNBOUND
from .plans import _BIND, _CONST, _SAME, INF, _located

UNB = UNBOUND
_MISS = object()  # an attribute the percept does not have


class Stop(Exception):
    """The search found as many solutions as it was asked for."""


class Over(Exception):
    """The search ran out of its budget."""


def chain(steps) -> tuple:
    """``(first, first_seeded)``: the compiled steps' entry, and the entry whose first step
    takes its candidates from the search's ``seed``. A relation's step followed by a
    look-up of a percept by a name is one function (one call per belief, not two)."""
    types = [st[1] for st in steps if st[0] == "percept"]
    flags, n = [], 0  # per step: (an earlier pattern has its type, a later one has)
    for st in steps:
        if st[0] == "percept":
            flags.append((st[1] in types[:n], st[1] in types[n + 1:]))
            n += 1
        else:
            flags.append(None)
    fns: list = [None] * len(steps) + [_solution]
    seeded = None
    for k in range(len(steps) - 1, -1, -1):
        st = steps[k]
        if st[0] == "percept":
            fns[k] = _percept(st, fns[k + 1], *flags[k], False)
            if k == 0:
                seeded = _percept(st, fns[k + 1], *flags[k], True)
        elif st[0] == "lit":
            nxt = steps[k + 1] if k + 1 < len(steps) else None
            if nxt is not None and nxt[0] == "percept" and nxt[2][0] != _BIND:
                fns[k] = _lit_then(st, nxt, fns[k + 2], *flags[k + 1], False)
                if k == 0:
                    seeded = _lit_then(st, nxt, fns[k + 2], *flags[k + 1], True)
            else:
                fns[k] = _lit(st, fns[k + 1], False)
                if k == 0:
                    seeded = _lit(st, fns[k + 1], True)
        elif st[0] == "neg":
            fns[k] = _neg(st, fns[k + 1])
        else:
            fns[k] = _test(st, fns[k + 1])
    first = fns[0]
    return _guarded(first, types), _guarded(seeded or first, types)


def needs(types) -> tuple:
    """(type, n) of each type that ``types`` (a clause's percept patterns') has more than
    once: there is no solution without n percepts of it."""
    return tuple((t, types.count(t)) for t in sorted(set(types)) if types.count(t) > 1)


def _guarded(entry, types: list[str]):
    """``entry``, first checking that there are as many percepts of each type as patterns
    of it (they match different percepts: with fewer, there is no solution)."""
    need = needs(types)
    if not need:
        return entry

    def step(s) -> None:
        by_type = s.pi.by_type
        for t, n in need:
            if len(by_type.get(t, ())) < n:
                return
        entry(s)

    return step


def _solution(s) -> None:
    s.spent += SOLUTION_COST
    if s.spent > s.cap:
        raise Over
    s.out.append(s.emit(s.env))
    if s.limit is not None and len(s.out) >= s.limit:
        raise Stop


def tuple_of(spec):
    """seq -> the tuple ``spec`` ((is-slot, slot-or-constant) pairs) takes of ``seq``
    (a search's slots, or a solution kept by :mod:`icarus.incremental`)."""
    if all(isvar for isvar, _ in spec):
        slots = [x for _, x in spec]
        if len(slots) > 1:
            return itemgetter(*slots)
        if slots:
            x = slots[0]
            return lambda env: (env[x],)
        return lambda env: ()
    spec = tuple(spec)
    return lambda env: tuple([env[x] if isvar else x for isvar, x in spec])


def _test(st, nxt):
    tests = st[1]

    def step(s) -> None:
        env = s.env
        for fn, expr in tests:
            try:
                x = fn(env)
            except EvalError as exc:
                raise _located(exc, expr, "test") from None
            if x is None or x is False or x == "nil":
                return
        nxt(s)

    return step


def _neg(st, nxt):
    _, pred, mask, keyspec = st
    key = tuple_of(keyspec)

    def step(s) -> None:
        if not s.bi.lookup(pred, mask, key(s.env)):
            nxt(s)

    return step


def _relation(st) -> tuple:
    """A relation step's predicate, mask, index-key function, the positions it binds and the
    positions it compares with bound variables, and its arity (once, at compile time)."""
    _, pred, mask, keyspec, specs, arity = st
    binds = tuple((i, x) for i, (mode, x) in enumerate(specs) if mode == _BIND)
    sames = tuple((i, x) for i, (mode, x) in enumerate(specs) if mode == _SAME)
    return pred, mask, tuple_of(keyspec), binds, sames, arity


def _lit(st, nxt, seeded: bool):
    pred, mask, key, binds, sames, arity = _relation(st)
    # _CONST and _BOUND positions are matched through the index key (or the seed)

    def step(s) -> None:
        env = s.env
        facts = s.seed if seeded else s.bi.lookup(pred, mask, key(env))
        s.spent += len(facts)
        if s.spent > s.cap:
            raise Over
        for fact in facts:
            if len(fact) != arity:
                continue
            for i, x in binds:
                env[x] = fact[i]
            for i, x in sames:
                if env[x] != fact[i]:
                    break
            else:
                nxt(s)
        for _, x in binds:
            env[x] = UNB

    return step


def _lit_then(st, pst, nxt, check: bool, mark: bool, seeded: bool):
    """A relation's step and the percept pattern after it, whose name is a constant or
    bound (its look-up is not charged: :func:`_by_name`)."""
    pred, mask, key, binds, sames, arity = _relation(st)
    _, ptype, (nmode, ns), attrs, _ = pst
    match, pslots = _attr_matcher(attrs)
    const_key = (ptype, ns) if nmode == _CONST else None

    def step(s) -> None:
        env = s.env
        facts = s.seed if seeded else s.bi.lookup(pred, mask, key(env))
        s.spent += len(facts)
        if s.spent > s.cap:
            raise Over
        pi, used = s.pi, s.used
        by_name = pi.by_name
        for fact in facts:
            if len(fact) != arity:
                continue
            for j, x in binds:
                env[x] = fact[j]
            for j, x in sames:
                if env[x] != fact[j]:
                    break
            else:
                i = by_name.get(const_key or (ptype, env[ns]))
                if i is None or (check and i in used):
                    continue
                if match is not None and not match(pi.attrs[i], env):
                    continue
                if mark:
                    used.add(i)
                    nxt(s)
                    used.discard(i)
                else:
                    nxt(s)
        for _, x in binds:
            env[x] = UNB
        for x in pslots:
            env[x] = UNB

    return step


def _attr_matcher(attrs) -> tuple:
    """(:func:`_matcher` of a pattern's ``attrs``, the slots it binds)."""
    consts = tuple((a, x) for a, mode, x in attrs if mode == _CONST)
    binds = tuple((a, x) for a, mode, x in attrs if mode == _BIND)
    bounds = tuple((a, x) for a, mode, x in attrs if mode not in (_BIND, _CONST))
    return _matcher(consts, binds, bounds), tuple(x for _, x in binds)


def _percept(st, nxt, check: bool, mark: bool, seeded: bool):
    """A percept pattern's step. ``check``: an earlier pattern of the clause has its type
    (skip percepts it matched); ``mark``: a later one has (mark this one's percept)."""
    _, ptype, (nmode, ns), attrs, ranges = st
    match, slots = _attr_matcher(attrs)
    slots += (ns,) if nmode == _BIND else ()
    if nmode != _BIND and not seeded:
        return _by_name(ptype, nmode, ns, match, nxt, check, mark)

    def step(s) -> None:
        env, pi = s.env, s.pi
        if seeded:
            cands = s.seed
        else:
            cands = _range_candidates(pi, ptype, ranges, env) if ranges \
                else pi.by_type.get(ptype, ())
        s.spent += len(cands)
        if s.spent > s.cap:
            raise Over
        used, attrs_of, percepts = s.used, pi.attrs, pi.percepts
        for i in cands:
            if check and i in used:
                continue
            if nmode == _BIND:
                env[ns] = percepts[i].name
            if match is not None and not match(attrs_of[i], env):
                continue
            if mark:
                used.add(i)
                nxt(s)
                used.discard(i)
            else:
                nxt(s)
        for x in slots:
            env[x] = UNB

    return step


def _by_name(ptype, nmode, ns, match, nxt, check, mark):
    """The step of a pattern whose name is a constant or bound: at most one percept, not
    charged (:mod:`icarus.budget`)."""
    const_key = (ptype, ns)

    def step(s) -> None:
        if s.spent > s.cap:  # as a look-up that is charged (a spent budget stops here)
            raise Over
        env, pi = s.env, s.pi
        i = pi.by_name.get(const_key if nmode == _CONST else (ptype, env[ns]))
        if i is None or (check and i in s.used):
            return
        if match is not None and not match(pi.attrs[i], env):
            return
        if mark:
            used = s.used
            used.add(i)
            nxt(s)
            used.discard(i)
        else:
            nxt(s)

    return step


def _matcher(consts, binds, bounds):
    """(attributes, env) -> whether the percept matches, binding ``binds`` in env (the
    slots of those it bound are the caller's to clear); None when there is nothing to match."""
    if not (consts or binds or bounds):
        return None
    if not consts and not bounds and len(binds) == 1:
        ((a0, x0),) = binds

        def one(a, env) -> bool:
            v = a.get(a0, _MISS)
            if v is _MISS:
                return False
            env[x0] = v
            return True

        return one

    def match(a, env) -> bool:
        for attr, x in consts:
            if a.get(attr, _MISS) != x:
                return False
        for attr, x in binds:
            v = a.get(attr, _MISS)
            if v is _MISS:
                return False
            env[x] = v
        for attr, x in bounds:  # bound before the step, or earlier in it (_SAME)
            v = a.get(attr, _MISS)
            if v is _MISS or env[x] != v:
                return False
        return True

    return match


def _range_candidates(pi, ptype: str, ranges, env):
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
    cands.sort()
    return cands


def _in(v, lo: float, hi: float) -> bool:
    """In range, or not a number (then the test itself decides, or raises)."""
    if v.__class__ is float or v.__class__ is int:
        return lo <= v <= hi
    return not isinstance(v, (int, float)) or isinstance(v, bool) or lo <= v <= hi
