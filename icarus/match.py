"""Conjunctive matching of percept patterns, relations and tests, with planned joins.

Never enumerates permutations: conditions are ordered so each one is joined on variables
already bound (hash lookups on beliefs, name lookups on percepts) and numeric tests that
pin a percept attribute to a bound value are turned into range lookups (bisect on a
sorted attribute index); the plans are compiled in :mod:`icarus.plans`. Two percept
patterns of one clause never match the same percept; a negated literal holds when no
belief matches it.
"""

from __future__ import annotations

if __name__ == "__main__":  # a library module, not a script
    raise SystemExit(f"error: {__file__} is a library module, not a script; "
                     "the commands: icarus, icarus-run, icarus-replay, icarus-compare")

from bisect import bisect_left, bisect_right, insort
from collections.abc import Iterator, Mapping, Sequence

from .budget import SOLUTION_COST, Budget, OverBudget
from .env import Percept
from .errors import EvalError
from .interp import DEFAULT_TOLERANCE, UNBOUND
from .plans import _BIND, _CONST, _SAME, INF, Plan, _located, located, plan
from .terms import Literal, Var, lisp_value

__all__ = ["BeliefIndex", "Bindings", "PerceptIndex", "Plan", "located", "plan", "run", "solve",
           "substitute"]

Bindings = dict[Var, object]
UNB = UNBOUND

class PerceptIndex:
    """The perceptual buffer of one cycle, indexed by type, name and sorted attributes."""

    def __init__(self, percepts: Sequence[Percept]):
        self.percepts = tuple(percepts)
        # values as the language sees them: None/False -> nil, True -> t (never 1 or 0)
        self.attrs = [{k: lisp_value(v) for k, v in p.attrs} for p in self.percepts]
        self.by_type: dict[str, list[int]] = {}
        self.by_name: dict[tuple[str, str], int] = {}
        for i, p in enumerate(self.percepts):
            self.by_type.setdefault(p.type, []).append(i)
            self.by_name.setdefault((p.type, p.name), i)
        self._sorted: dict[tuple[str, str], tuple[list[float], list[int]]] = {}

    def sorted_attr(self, ptype: str, attr: str) -> tuple[list[float], list[int], list[int]]:
        """Numeric values of ``attr`` sorted, with their percepts; and the percepts whose
        ``attr`` is not a number (range look-ups keep those: their tests decide)."""
        key = (ptype, attr)
        if key not in self._sorted:
            pairs, other = [], []
            for i in self.by_type.get(ptype, ()):
                if attr not in self.attrs[i]:
                    continue
                v = self.attrs[i][attr]
                if isinstance(v, (int, float)) and not isinstance(v, bool):
                    pairs.append((v, i))
                else:
                    other.append(i)
            pairs.sort()
            self._sorted[key] = ([v for v, _ in pairs], [i for _, i in pairs], other)
        return self._sorted[key]


class BeliefIndex:
    """Beliefs by predicate, with hash indexes built on demand per bound-argument mask.

    Indexes of a predicate are dropped when a belief of it is added (during inference);
    afterwards the index is read-only for the rest of the cycle."""

    def __init__(self, beliefs: Mapping[str, set[tuple]] | None = None):
        self.facts: dict[str, set[tuple]] = {k: set(v) for k, v in (beliefs or {}).items()}
        self._idx: dict[str, dict[tuple[int, ...], dict[tuple, list[tuple]]]] = {}

    def add(self, pred: str, args: tuple) -> bool:
        s = self.facts.get(pred)
        if s is None:
            s = self.facts[pred] = set()
        elif args in s:
            return False
        s.add(args)
        if pred in self._idx:
            del self._idx[pred]
        return True

    def fork(self) -> BeliefIndex:
        """A copy sharing this index's belief sets and hash indexes; :meth:`apply` on the
        copy replaces what it changes, so this index never changes."""
        new = BeliefIndex.__new__(BeliefIndex)
        new.facts = dict(self.facts)
        new._idx = {p: dict(m) for p, m in self._idx.items()}
        return new

    def apply(self, pred: str, added: set[tuple], removed: set[tuple]) -> None:
        """Beliefs of ``pred`` added (none held) and removed (all held): its set and hash
        indexes are replaced by updated copies (a :meth:`fork` shares the old ones)."""
        facts = (self.facts.get(pred, set()) - removed) | added
        if not facts:  # as a fresh index: no entry for a predicate without beliefs
            self.facts.pop(pred, None)
            self._idx.pop(pred, None)
            return
        self.facts[pred] = facts
        by_mask = self._idx.get(pred)
        if by_mask:
            self._idx[pred] = {m: _updated(idx, m, added, removed) for m, idx in by_mask.items()}

    def holds(self, pred: str, args: tuple) -> bool:
        return args in self.facts.get(pred, ())

    def lookup(self, pred: str, mask: tuple[int, ...], key: tuple) -> Sequence[tuple]:
        facts = self.facts.get(pred)
        if not facts:
            return ()
        by_mask = self._idx.get(pred)
        if by_mask is None:
            by_mask = self._idx[pred] = {}
        idx = by_mask.get(mask)
        if idx is None:
            idx = {}
            for f in sorted(facts, key=_sort_key):
                idx.setdefault(tuple(f[i] for i in mask), []).append(f)
            by_mask[mask] = idx
        return idx.get(key, ())

    def sorted_items(self) -> list[tuple[str, tuple]]:
        return sorted(((p, a) for p, s in self.facts.items() for a in s), key=_sort_key)


def _sort_key(x):
    return repr(x)


def _updated(idx: dict[tuple, list[tuple]], mask: tuple[int, ...], added, removed) -> dict:
    """A copy of the hash index ``idx`` with ``removed`` taken out and ``added`` put in,
    each key's beliefs still in :func:`_sort_key` order (lists of ``idx`` are not touched)."""
    new = dict(idx)
    own: set[tuple] = set()  # keys whose list is this copy's
    for f in removed:
        k = tuple(f[i] for i in mask)
        lst = new[k] if k in own else list(new[k])
        lst.remove(f)
        if lst:
            new[k] = lst
            own.add(k)
        else:
            del new[k]
            own.discard(k)
    for f in added:
        k = tuple(f[i] for i in mask)
        lst = new.get(k)
        if lst is None:
            new[k] = [f]
        else:
            if k not in own:
                lst = new[k] = list(lst)
            insort(lst, f, key=_sort_key)
        own.add(k)
    return new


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
    the tests decide."""
    bounds: dict[str, list[float]] = {}
    for attr, op, fn, tol in ranges:
        v = fn(env)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            continue
        b = bounds.setdefault(attr, [-INF, INF])
        if op == "=":
            b[0], b[1] = max(b[0], v - tol), min(b[1], v + tol)
        elif op in (">=", ">"):
            b[0] = max(b[0], v - tol)
        else:
            b[1] = min(b[1], v + tol)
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
