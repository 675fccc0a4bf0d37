"""Join plans: the conditions of a clause put in an order, compiled into slot instructions.

A plan fixes the order of the conditions once, so which variables are bound before each
step is known when planning: each condition is joined on variables already bound (hash
lookups on beliefs, name lookups on percepts), and numeric tests that pin a percept
attribute to a bound value become range lookups. Variables live in the slots of a list
(faster than hashing Var objects); each step is a tuple of precomputed instructions that
:func:`icarus.match.run` executes.
"""

from __future__ import annotations

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .bounds import _FLIP, interval_fn, loose_ranges
from .errors import EvalError
from .interp import DEFAULT_TOLERANCE, compile_expr
from .terms import Call, Expr, Literal, PerceptPattern, Var, expr_vars

INF = float("inf")
_CONST, _BOUND, _BIND, _SAME = 0, 1, 2, 3  # how a term meets a value at its step


class Plan:
    """Compiled conditions: ``steps`` over slot ``slots`` (Var -> index)."""

    __slots__ = ("steps", "slots", "names", "bound", "handlers")

    def __init__(self, steps, slots: dict[Var, int], bound: frozenset[Var]):
        self.steps = steps
        self.handlers = None  # how icarus.match.run executes the steps (set on first run)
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
    first: PerceptPattern | Literal | None = None,
    widen: bool = False,
) -> Plan:
    """Order the conditions so each joins on what is bound; tests as early as possible.
    ``first``: one of the percept patterns or positive literals to put first (a seeded
    plan: :func:`icarus.match.run` then takes that step's candidates from its ``seed``).
    ``widen``: also range look-ups bounded by other attributes of the pattern
    (:mod:`icarus.bounds`; they change the order candidates come in)."""
    pos_vars: set[Var] = set(bound)
    for p in percepts:
        pos_vars.update(p.vars())
    for lit in literals:
        if not lit.negated:
            pos_vars.update(lit.vars())
    order = _order(percepts, literals, tests, bound, pos_vars, first, widen)
    slots = _slots(bound, pos_vars, order)
    return Plan(tuple(_compile(order, slots, tol)), slots, frozenset(bound))


def _order(percepts, literals, tests, bound, pos_vars, first,
           widen=False) -> list[tuple[str, object, tuple]]:
    """The conditions in join order: (kind, condition, what is bound before it)."""
    bound_now = set(bound)
    todo_p = list(percepts)
    todo_l = [x for x in literals if not x.negated]
    todo_n = [x for x in literals if x.negated]
    todo_t = [(t, frozenset(expr_vars(t))) for t in tests]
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

    if first is None:
        flush()
    while todo_p or todo_l:
        if first is not None:
            best, ranges, first = first, (), None
        else:
            best, ranges = _choose(todo_p, todo_l, todo_t, bound_now, widen)
        before = frozenset(bound_now)
        if isinstance(best, PerceptPattern):
            todo_p.remove(best)
            order.append(("percept", best, (before, ranges)))
        else:
            todo_l.remove(best)
            order.append(("lit", best, (before,)))
        bound_now.update(best.vars())
        flush()
    for n in todo_n:
        order.append(("neg", n, frozenset(bound_now)))
    for t, _ in todo_t:  # unbound variables: the parser rejects these; kept for safety
        order.append(("test", t, ()))
    return order


def _choose(todo_p, todo_l, todo_t, bound_now, widen=False):
    """The cheapest next condition (bound literals, then name look-ups, then partly bound
    literals, range look-ups, unbound literals, scans by type), with its ranges."""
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
            if widen:
                ranges += loose_ranges(p, bound_now, todo_t)
            cost = 2.5 if ranges else 4
        if cost < best_cost:
            best, best_cost, best_ranges = p, cost, ranges
    return best, best_ranges


def _slots(bound, pos_vars, order) -> dict[Var, int]:
    """Slots: the bound variables first (by name), then the others; then those only
    negated literals and tests name."""
    slots: dict[Var, int] = {}
    for v in sorted(bound, key=lambda v: v.name):
        slots.setdefault(v, len(slots))
    for v in sorted(pos_vars | set(bound), key=lambda v: v.name):
        slots.setdefault(v, len(slots))
    for kind, c, _ in order:
        vs = c.vars() if kind == "neg" else expr_vars(c) if kind == "test" else ()
        for v in vs:
            slots.setdefault(v, len(slots))
    return slots


def _compile(order, slots, tol) -> list[tuple]:
    steps: list[tuple] = []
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
            steps.append(_percept_step(c, *extra, slots, tol))
    return steps


def _percept_step(c: PerceptPattern, before, ranges, slots, tol) -> tuple:
    name_spec = _term_specs((c.name,), before, slots)[0]
    seen = set(before) | ({c.name} if isinstance(c.name, Var) else set())
    attrs = []
    for a, t in c.attrs:
        spec = _term_specs((t,), seen, slots)[0]
        attrs.append((a,) + spec)
        if isinstance(t, Var):
            seen.add(t)
    rng = tuple((r[0], r[1], compile_expr(r[2], tol, slots), tol, None) if len(r) == 3
                else (r[0], r[1], None, tol, interval_fn(r[2], slots, r[3])) for r in ranges)
    return ("percept", c.type, name_spec, tuple(attrs), rng)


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
            if isinstance(v, Var) and v in attr_of and set(expr_vars(other)) <= bound:
                found.append((attr_of[v], "=" if op in ("equal", "eq") else op, other))
    found.sort(key=lambda r: r[1] != "=")  # an equality makes the best primary attribute
    return tuple(found)
