"""Conjunctive matching of percept patterns, relations and tests, with planned joins.

Never enumerates permutations: conditions are ordered so each one is joined on variables
already bound (hash lookups on beliefs, name lookups on percepts) and numeric tests that
pin a percept attribute to a bound value are turned into range lookups (bisect on a
sorted attribute index); the plans are compiled in :mod:`icarus.plans`, the indexes
are :mod:`icarus.indexes`. Two percept patterns of one clause never match the same
percept; a negated literal holds when no belief matches it.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .budget import Budget, OverBudget
from .indexes import BeliefIndex, PerceptIndex
from .interp import DEFAULT_TOLERANCE, UNBOUND
from .joins import Over, Stop, chain
from .plans import INF, Plan, located, plan
from .terms import Literal, Var

__all__ = ["BeliefIndex", "Bindings", "PerceptIndex", "Plan", "located", "plan", "run", "solve",
           "substitute"]

Bindings = dict[Var, object]
UNB = UNBOUND

# -- execution -------------------------------------------------------------------------
#
# A depth-first search over the plan's steps, compiled once per plan into closures
# (icarus.joins), each calling the next step on what it bound. Its state is one _Search.


class _Search:
    """The state of one search: the steps read it (:mod:`icarus.joins`)."""

    __slots__ = ("env", "out", "emit", "limit", "cap", "spent", "used", "pi", "bi", "seed")

    def __init__(self, pi: PerceptIndex, bi: BeliefIndex, env: list, emit, limit, cap, seed):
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
    if bindings:
        slots = pl.slots
        for v, x in bindings.items():
            if v in slots:
                env[slots[v]] = x
    if emit is None:
        names = pl.names

        def emit(e):
            return {names[i]: x for i, x in enumerate(e) if x is not UNB}
    cap = INF if budget is None else budget.limit - budget.spent
    if pl.handlers is None:
        pl.handlers = chain(pl.steps)
    s = _Search(pi, bi, env, emit, limit, cap, seed)
    try:
        pl.handlers[0 if seed is None else 1](s)
    except Stop:
        pass
    except Over:
        raise OverBudget(f"join budget of {budget.limit} rows per cycle exhausted") from None
    finally:
        if budget is not None:
            budget.spent += s.spent
    return s.out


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
