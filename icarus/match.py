"""Conjunctive matching of percept patterns, relations and tests, with planned joins.

Never enumerates permutations: conditions are ordered so each one is joined on variables
already bound (hash lookups on beliefs, name lookups on percepts) and numeric tests that
pin a percept attribute to a bound value are turned into range lookups (bisect on a
sorted attribute index). Two percept patterns of one clause never match the same percept;
a negated literal holds when no belief matches it.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right
from collections.abc import Iterator, Mapping, Sequence

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .budget import SOLUTION_COST, Budget, OverBudget
from .env import Percept
from .errors import EvalError
from .interp import DEFAULT_TOLERANCE, UNBOUND, compile_expr
from .terms import Call, Expr, Literal, PerceptPattern, Var, lisp_value

Bindings = dict[Var, object]
INF = float("inf")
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


# -- plans -----------------------------------------------------------------------------
#
# A plan fixes the order of the conditions once, so which variables are bound before each
# step is known when planning. Variables live in the slots of a list (faster than hashing
# Var objects); each step is a tuple of precomputed instructions.

UNB = UNBOUND
_CONST, _BOUND, _BIND, _SAME = 0, 1, 2, 3  # how a term meets a value at its step


class Plan:
    """Compiled conditions: ``steps`` over slot ``slots`` (Var -> index)."""

    __slots__ = ("steps", "slots", "names", "bound")

    def __init__(self, steps, slots: dict[Var, int], bound: frozenset[Var]):
        self.steps = steps
        self.slots = slots
        self.names = tuple(sorted(slots, key=lambda v: slots[v]))
        self.bound = bound

    def __len__(self) -> int:
        return len(self.steps)


def plan(
    percepts: tuple[PerceptPattern, ...],
    literals: tuple[Literal, ...],
    tests: tuple[Expr, ...],
    bound: frozenset[Var],
    tol: float = DEFAULT_TOLERANCE,
) -> Plan:
    """Order the conditions so each joins on what is bound; tests as early as possible."""
    slots: dict[Var, int] = {}

    def slot(v: Var) -> int:
        if v not in slots:
            slots[v] = len(slots)
        return slots[v]

    for v in sorted(bound, key=lambda v: v.name):
        slot(v)
    bound_now = set(bound)
    pos_vars: set[Var] = set(bound)
    for p in percepts:
        pos_vars.update(p.vars())
    for lit in literals:
        if not lit.negated:
            pos_vars.update(lit.vars())
    todo_p = list(percepts)
    todo_l = [x for x in literals if not x.negated]
    todo_n = [x for x in literals if x.negated]
    todo_t = [(t, frozenset(_vars(t))) for t in tests]
    order: list[tuple[str, object, tuple]] = []

    def flush() -> None:
        for t, vs in list(todo_t):
            if vs <= bound_now:
                order.append(("test", t, ()))
                todo_t.remove((t, vs))
        for n in list(todo_n):
            if all(v in bound_now for v in n.vars() if v in pos_vars):
                order.append(("neg", n, frozenset(bound_now)))
                todo_n.remove(n)

    flush()
    while todo_p or todo_l:
        best, best_cost, best_ranges = None, INF, ()
        for lit in todo_l:
            nb = sum(1 for a in lit.args if not isinstance(a, Var) or a in bound_now)
            cost = 0 if nb == len(lit.args) else (2 if nb else 3)
            if cost < best_cost:
                best, best_cost, best_ranges = lit, cost, ()
        for p in todo_p:
            if not isinstance(p.name, Var) or p.name in bound_now:
                cost, ranges = 1, ()
            else:
                ranges = _ranges(p, bound_now, todo_t)
                cost = 2.5 if ranges else 4
            if cost < best_cost:
                best, best_cost, best_ranges = p, cost, ranges
        before = frozenset(bound_now)
        if isinstance(best, PerceptPattern):
            todo_p.remove(best)
            order.append(("percept", best, (before, best_ranges)))
        else:
            todo_l.remove(best)
            order.append(("lit", best, (before,)))
        bound_now.update(best.vars())
        flush()
    for n in todo_n:
        order.append(("neg", n, frozenset(bound_now)))
    for t, _ in todo_t:  # unbound variables: the parser rejects these; kept for safety
        order.append(("test", t, ()))
    for v in sorted(pos_vars | set(bound), key=lambda v: v.name):
        slot(v)
    for kind, c, _ in order:
        if kind == "neg":
            for v in c.vars():
                slot(v)
        if kind == "test":
            for v in _vars(c):
                slot(v)

    steps = []
    for kind, c, extra in order:
        if kind == "test":
            test = (compile_expr(c, tol, slots), c)
            if steps and steps[-1][0] == "test":  # consecutive tests: one step
                steps[-1] = ("test", steps[-1][1] + (test,))
            else:
                steps.append(("test", (test,)))
        elif kind == "neg":
            mask, key = _lit_key(c.args, extra, slots)
            steps.append(("neg", c.pred, mask, key))
        elif kind == "lit":
            before = extra[0]
            mask, key = _lit_key(c.args, before, slots)
            steps.append(("lit", c.pred, mask, key, _term_specs(c.args, before, slots), len(c.args)))
        else:
            before, ranges = extra
            name_spec = _term_specs((c.name,), before, slots)[0]
            seen = set(before) | ({c.name} if isinstance(c.name, Var) else set())
            attrs = []
            for a, t in c.attrs:
                spec = _term_specs((t,), seen, slots)[0]
                attrs.append((a,) + spec)
                if isinstance(t, Var):
                    seen.add(t)
            rng = tuple((at, op, compile_expr(e, tol, slots), tol) for at, op, e in ranges)
            steps.append(("percept", c.type, name_spec, tuple(attrs), rng))
    return Plan(tuple(steps), slots, frozenset(bound))


def _located(exc: EvalError, e: Expr, what: str) -> EvalError:
    # deferred: icarus.unparse imports icarus.match: a cycle at module level
    from .unparse import expr_text

    return EvalError(f"{getattr(e, 'pos', None) or '<expr>'}: in {what} {expr_text(e)}: {exc}")


def located(fn, e: Expr, what: str):
    """``fn`` with its EvalErrors naming where the expression is in its file."""

    def run(env):
        try:
            return fn(env)
        except EvalError as exc:
            raise _located(exc, e, what) from None

    return run


def _term_specs(args, bound, slots):
    """(mode, slot-or-const) per argument, given what is bound before the step."""
    out, seen = [], set()
    for a in args:
        if not isinstance(a, Var):
            out.append((_CONST, a))
        elif a in bound:
            out.append((_BOUND, slots[a]))
        elif a in seen:
            out.append((_SAME, slots[a]))
        else:
            out.append((_BIND, slots[a]))
            seen.add(a)
    return tuple(out)


def _lit_key(args, bound, slots):
    mask, key = [], []
    for i, a in enumerate(args):
        if not isinstance(a, Var):
            mask.append(i)
            key.append((False, a))
        elif a in bound:
            mask.append(i)
            key.append((True, slots[a]))
    return tuple(mask), tuple(key)


_FLIP = {"=": "=", "equal": "=", "eq": "=", "<=": ">=", ">=": "<=", "<": ">", ">": "<"}


def _ranges(p: PerceptPattern, bound: set[Var], tests) -> tuple:
    """Range lookups for ``p``: tests ``(op ?v e)`` where ``?v`` is an attribute of ``p``
    and ``e`` is bound already. Equality first; otherwise lower/upper bounds."""
    attr_of = {t: a for a, t in p.attrs if isinstance(t, Var) and t not in bound}
    found = []
    for t, _ in tests:
        if not (isinstance(t, Call) and t.fn in _FLIP and len(t.args) == 2):
            continue
        a, b = t.args
        for v, other, op in ((a, b, t.fn), (b, a, _FLIP[t.fn])):
            if isinstance(v, Var) and v in attr_of and set(_vars(other)) <= bound:
                found.append((attr_of[v], "=" if op in ("equal", "eq") else op, other))
    found.sort(key=lambda r: r[1] != "=")  # an equality makes the best primary attribute
    return tuple(found)


def _vars(e: Expr) -> Iterator[Var]:
    if isinstance(e, Var):
        yield e
    elif isinstance(e, Call):
        for a in e.args:
            yield from _vars(a)


# -- execution -------------------------------------------------------------------------


class _Stop(Exception):
    pass


class _Over(Exception):
    pass


def run(
    pl: Plan,
    pi: PerceptIndex,
    bi: BeliefIndex,
    bindings: Mapping[Var, object] | None = None,
    emit=None,
    limit: int | None = None,
    budget: Budget | None = None,
) -> list:
    """Every solution of the plan, in a stable order: ``emit(env)`` of each (default: a
    dict Var -> value of the bound variables), at most ``limit`` of them. Rows tried and
    solutions are charged to ``budget``: :class:`OverBudget` when it runs out."""
    env = [UNB] * len(pl.slots)
    for v, x in (bindings or {}).items():
        if v in pl.slots:
            env[pl.slots[v]] = x
    out: list = []
    steps = pl.steps
    n = len(steps)
    names = pl.names
    if emit is None:
        def emit(e):
            return {names[i]: x for i, x in enumerate(e) if x is not UNB}
    used: set[int] = set()
    percepts, attrs_of, by_name, by_type = pi.percepts, pi.attrs, pi.by_name, pi.by_type
    cap = INF if budget is None else budget.limit - budget.spent
    spent = 0

    def step(k: int) -> None:
        nonlocal spent
        if k == n:
            spent += SOLUTION_COST
            if spent > cap:
                raise _Over
            out.append(emit(env))
            if limit is not None and len(out) >= limit:
                raise _Stop
            return
        st = steps[k]
        kind = st[0]
        if kind == "test":
            for fn, expr in st[1]:
                try:
                    x = fn(env)
                except EvalError as exc:
                    raise _located(exc, expr, "test") from None
                if x is None or x is False or x == "nil":
                    return
            step(k + 1)
            return
        if kind == "neg":
            key = tuple(env[s] if isvar else s for isvar, s in st[3])
            if not bi.lookup(st[1], st[2], key):
                step(k + 1)
            return
        if kind == "lit":
            _, pred, mask, keyspec, specs, arity = st
            key = tuple(env[s] if isvar else s for isvar, s in keyspec)
            facts = bi.lookup(pred, mask, key)
            spent += len(facts)
            if spent > cap:
                raise _Over
            for fact in facts:
                if len(fact) != arity:
                    continue
                bound = []
                ok = True
                for (mode, s), v in zip(specs, fact, strict=True):
                    if mode == _BIND:
                        env[s] = v
                        bound.append(s)
                    elif mode == _SAME:
                        if env[s] != v:
                            ok = False
                            break
                    # _CONST and _BOUND positions matched through the index key
                if ok:
                    step(k + 1)
                for s in bound:
                    env[s] = UNB
            return
        # percept
        _, ptype, (nmode, ns), attrs, ranges = st
        if nmode == _CONST or nmode == _BOUND:
            name = ns if nmode == _CONST else env[ns]
            i = by_name.get((ptype, name))
            cands = () if i is None else (i,)  # at most one row per row before: not charged
        else:
            cands = _range_candidates(pi, ptype, ranges, env) if ranges else by_type.get(ptype, ())
            spent += len(cands)
            if spent > cap:
                raise _Over
        for i in cands:
            if i in used:
                continue
            a = attrs_of[i]
            bound = []
            ok = True
            if nmode == _BIND:
                env[ns] = percepts[i].name
                bound.append(ns)
            for attr, mode, s in attrs:
                if attr not in a:
                    ok = False
                    break
                v = a[attr]
                if mode == _BIND:
                    env[s] = v
                    bound.append(s)
                elif mode == _CONST:
                    if v != s:
                        ok = False
                        break
                elif env[s] != v:
                    ok = False
                    break
            if ok:
                used.add(i)
                step(k + 1)
                used.discard(i)
            for s in bound:
                env[s] = UNB

    try:
        step(0)
    except _Stop:
        pass
    except _Over:
        raise OverBudget(f"join budget of {budget.limit} rows per cycle exhausted") from None
    finally:
        if budget is not None:
            budget.spent += spent
    return out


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
