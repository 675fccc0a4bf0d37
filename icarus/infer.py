"""Bottom-up belief inference: every concept instance that holds, to a fixpoint.

Concepts are stratified by their dependencies (Tarjan's SCCs); a loop through negation is
a :class:`KnowledgeError` at load time. Recursive concepts (positive loops) iterate to a
fixpoint, which terminates because heads only carry values found in the percepts.

Work is bounded: every cycle has a :class:`~icarus.budget.Budget` of join rows (the
``inference_budget``); running out is an :class:`InferenceBudgetError` naming the concept.
"""

from __future__ import annotations

from collections.abc import Sequence

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .budget import DEFAULT_BUDGET, Budget, OverBudget, budget_error
from .env import Percept
from .errors import KnowledgeError
from .incremental import Maintained
from .interp import DEFAULT_TOLERANCE
from .match import BeliefIndex, PerceptIndex, plan, run
from .terms import Concept, Var
from .unparse import literal_text


class Inference:
    """Compiled inference for one set of concepts (plans built once, reused every cycle).
    ``budget``: join rows one :meth:`infer` may explore (see :class:`~icarus.budget.Budget`).
    ``incremental``: keep the beliefs from call to call and recompute only what depends on
    percepts that changed since the last call (:mod:`icarus.incremental`; the same beliefs
    as a full recomputation, for less work: the budget is charged the work done)."""

    def __init__(self, concepts: Sequence[Concept], tol: float = DEFAULT_TOLERANCE,
                 budget: int = DEFAULT_BUDGET, incremental: bool = False):
        self.concepts = tuple(concepts)
        self.tol = tol
        self.budget = Budget(budget).limit  # checked here, at construction
        self.strata = _stratify(self.concepts)
        self._plans = {id(c): _compiled(c, tol) for c in self.concepts}  # (plan, emit)
        self.incremental = incremental
        self._kept = Maintained(self.strata, tol, self._stratum, self._failed) \
            if incremental else None

    def infer(self, percepts: Sequence[Percept] | PerceptIndex,
              budget: Budget | None = None) -> BeliefIndex:
        """Every belief that holds. ``budget``: the cycle's (shared with skill matching);
        by default a fresh one of ``self.budget`` rows. The index returned is never changed
        afterwards (an incremental inference shares what did not change with the next)."""
        pi = percepts if isinstance(percepts, PerceptIndex) else PerceptIndex(percepts)
        budget = Budget(self.budget) if budget is None else budget
        if self._kept is not None:
            bi = self._kept.infer(pi, budget)
            if bi is not None:
                return bi
        bi = BeliefIndex()
        for i in range(len(self.strata)):
            self._stratum(i, pi, bi, budget)
        return bi

    def _stratum(self, i: int, pi: PerceptIndex, bi: BeliefIndex, budget: Budget) -> None:
        """Add stratum ``i``'s beliefs to ``bi`` (those of the strata below are there)."""
        stratum, recursive = self.strata[i]
        while True:
            new = False
            for c in stratum:
                pl, emit = self._plans[id(c)]
                pred = c.head.pred
                try:
                    found = run(pl, pi, bi, None, emit, None, budget)
                except OverBudget:
                    raise self._failed(c, budget, bi) from None
                for args in found:
                    new |= bi.add(pred, args)
            if not (recursive and new):
                break

    @staticmethod
    def _failed(c: Concept, budget: Budget, bi: BeliefIndex) -> Exception:
        n = sum(len(f) for f in bi.facts.values())
        return budget_error(f"concept {literal_text(c.head)}", c.pos, budget, n)


def _compiled(c: Concept, tol: float):
    """``c``'s plan, and the function giving its head's arguments from a solution."""
    pl = plan(c.percepts, c.relations, c.tests, frozenset(), tol)
    spec = tuple((True, pl.slots[a]) if isinstance(a, Var) else (False, a) for a in c.head.args)

    def emit(env):
        return tuple(env[s] if v else s for v, s in spec)

    return pl, emit


def _stratify(concepts: Sequence[Concept]) -> list[tuple[list[Concept], bool]]:
    by_pred: dict[str, list[Concept]] = {}
    for c in concepts:
        by_pred.setdefault(c.head.pred, []).append(c)
    edges: dict[str, list[tuple[str, bool, object]]] = {p: [] for p in by_pred}
    for c in concepts:
        for r in c.relations:
            if r.pred in by_pred:
                edges[c.head.pred].append((r.pred, r.negated, r.pos))
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    sccs: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:  # iterative enough for knowledge-base sizes
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w, _, _ in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            sccs.append(comp)

    for p in sorted(by_pred):
        if p not in index:
            visit(p)
    out = []
    for comp in sccs:  # Tarjan emits dependencies before dependents
        members = set(comp)
        recursive = len(comp) > 1 or any(w == comp[0] for w, _, _ in edges[comp[0]])
        for p in comp:
            for w, neg, pos in edges[p]:
                if neg and w in members:
                    loop = " -> ".join(sorted(members))
                    raise KnowledgeError(
                        f"definition loop through negation: ({p} ...) depends on (not ({w} ...))"
                        f" within the loop {loop}; such concepts have no well-defined meaning",
                        pos,
                    )
        out.append(([c for p in sorted(comp) for c in by_pred[p]], recursive))
    return out
