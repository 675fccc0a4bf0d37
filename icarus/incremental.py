"""Incremental belief inference: each cycle recomputes only what depends on changed percepts.

Every solution of a concept's conditions is kept (its positive variables' values, which fix
the percepts and beliefs it used), with a count of solutions per belief, and indexed by what
it depends on: the percepts it matched (by type and name), the beliefs its positive
relations matched, and the keys its negated relations looked up. A cycle compares the
percepts with the last cycle's (the same type and name with other attributes is a change)
and goes through the strata in order (counting suffices without recursion):

* solutions that matched a changed or vanished percept, a belief that no longer holds, or
  whose negated relation now has a match are dropped;
* new solutions are found by *seeded* plans (:func:`icarus.plans.plan` with ``first``):
  the concept's conditions joined from one changed percept, from one new belief of a
  relation, or from the bindings under which a negated relation lost its last match;
* a belief holds while its count is positive; what changed feeds the strata above.

A recursive stratum (a loop of positive relations) is recomputed whole when anything it
depends on changed. A cycle with no changed percept returns the last beliefs as they are.
Percepts that share a type and name (only the first answers a look-up by name) fall back
to a full recomputation. All joins charge the cycle's :class:`~icarus.budget.Budget`.
"""

from __future__ import annotations

from collections.abc import Sequence

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .budget import Budget, OverBudget
from .match import BeliefIndex, PerceptIndex, run
from .percept_delta import inherit_sorted, percept_changes
from .rules import Rule, watch
from .terms import Concept, Var

# changes per percept beyond which a cycle is inferred in full (measured: following one
# change costs about a tenth of a full recomputation on 100 blocks)
REBUILD = 0.125
# changes followed whatever the number of percepts (measured on 7 blocks: following 3 moved
# blocks costs about what a full recomputation and the next cycle's rebuild of what is kept
# cost together: 1.45 ms against 1.25 + 1.45 ms)
FOLLOW = 3
WIDEN_AT = 40  # percepts (measured: on 10 the looser ranges cost 20 %, on 100 they save 15 %)
RUN_COST = 4  # rows a seeded plan's run is reckoned to cost beyond those it charges
Delta = dict[str, tuple[set[tuple], set[tuple]]]  # predicate -> (added, removed)


class Stratum:
    """Concepts inferred together: one predicate's (counted), or a recursive loop's."""

    def __init__(self, index: int, concepts: Sequence[Concept], recursive: bool, tol: float):
        self.index, self.recursive = index, recursive
        self.preds = frozenset(c.head.pred for c in concepts)
        self.rules = [] if recursive else [Rule(c, tol) for c in concepts]
        self.watch = watch([(p.type, frozenset(a for a, _ in p.attrs))
                             for c in concepts for p in c.percepts])
        self.deps = frozenset(r.pred for c in concepts for r in c.relations) - self.preds
        self.count: dict[tuple, int] = {}

    def keep(self, r: Rule, sols, touched: set[tuple]) -> None:
        """Keep ``r``'s solutions ``sols``, counting the head of each new one (and noting
        it in ``touched``)."""
        count = self.count
        for sol in sols:
            head = r.add(sol)
            if head is not None:
                count[head] = count.get(head, 0) + 1
                touched.add(head)


class Maintained:
    """The beliefs of one set of concepts, kept up to date from cycle to cycle.
    ``full_stratum(i, pi, bi, budget)``: adds stratum ``i``'s beliefs to ``bi`` from
    scratch (the recursive strata); ``failed(concept, budget, bi)``: the error to raise
    when a concept's match runs out of budget."""

    def __init__(self, strata, tol: float, full_stratum, failed):
        self.strata = [Stratum(i, cs, rec, tol) for i, (cs, rec) in enumerate(strata)]
        self.full_stratum, self.failed = full_stratum, failed
        self.pi: PerceptIndex | None = None  # the percepts the beliefs kept are of
        self.bi: BeliefIndex | None = None
        self.seen: PerceptIndex | None = None  # the last percepts given

    def infer(self, pi: PerceptIndex, budget: Budget) -> BeliefIndex | None:
        """This cycle's beliefs; None for "infer them in full": when percepts share a type
        and name, or when many changed since the last cycle (following each change would
        cost more; the beliefs are kept again once a cycle changes little)."""
        if len(pi.by_name) != len(pi.percepts):
            self.pi = self.bi = self.seen = None
            return None
        prev, old, seen = self.pi, self.bi, self.seen
        self.pi = self.bi = None  # until it all worked
        self.seen = pi
        if old is None:
            if seen is not None and _many(*percept_changes(seen, pi), pi):
                return None
            bi = self._build(pi, budget)
        else:
            gone, fresh = percept_changes(prev, pi)
            inherit_sorted(prev, pi, fresh)
            if not gone and not fresh:
                bi = old
            elif _many(gone, fresh, pi):
                return None
            else:
                bi = self._update(pi, old, gone, fresh, budget)
        self.pi, self.bi = pi, bi
        return bi

    def _build(self, pi: PerceptIndex, budget: Budget) -> BeliefIndex:
        bi = BeliefIndex()
        for st in self.strata:
            if st.recursive:
                self.full_stratum(st.index, pi, bi, budget)
                continue
            st.count.clear()
            for r in st.rules:
                r.sols.clear()
                r.by_pid.clear()
                r.by_fact.clear()
                r.by_neg.clear()
                pl, emit = r.main
                start = budget.spent
                found = self._run(r, pl, pi, bi, None, emit, budget, None)
                r.cost = max(1, budget.spent - start)
                st.keep(r, found, set())
            for pred in st.preds:
                bi.apply(pred, set(st.count), set())
        return bi

    def _run(self, r: Rule, pl, pi, bi, bindings, emit, budget, seed) -> list:
        try:
            return run(pl, pi, bi, bindings, emit, None, budget, seed)
        except OverBudget:
            raise self.failed(r.concept, budget, bi) from None

    def _update(self, pi, old: BeliefIndex, gone: dict, fresh: dict, budget) -> BeliefIndex:
        bi = old.fork()
        delta: Delta = {}
        matched: dict = {}  # (pred, signature) -> the new beliefs a literal can match
        gone_by_type: dict[str, list] = {}
        for pid, ch in gone.items():
            gone_by_type.setdefault(pid[0], []).append((pid, ch))
        changes = {(t, a) for (t, _), ch in gone.items() for a in (ch or (None,))}
        changes |= {(t, a) for t, new in fresh.items() for _, ch in new for a in (ch or (None,))}
        preds = delta.keys()  # (isdisjoint goes through the smaller side)
        for st in self.strata:
            if st.watch.isdisjoint(changes) and preds.isdisjoint(st.deps):
                continue
            if st.recursive:
                _recompute(self.full_stratum, st, pi, bi, budget, delta)
                continue
            touched: set[tuple] = set()
            for r in st.rules:
                if not (r.watch.isdisjoint(changes) and preds.isdisjoint(r.preds)):
                    self._drop(st, r, gone_by_type, delta, touched)
                    self._seed(st, r, pi, bi, fresh, delta, budget, touched, matched)
            (pred,) = st.preds
            held = bi.facts.get(pred, ())
            added = {h for h in touched if h in st.count and h not in held}
            removed = {h for h in touched if h not in st.count and h in held}
            if added or removed:
                delta[pred] = (added, removed)
                bi.apply(pred, added, removed)
        return bi

    def _drop(self, st: Stratum, r: Rule, gone: dict, delta: Delta, touched: set) -> None:
        """Forget the solutions of ``r`` that no longer hold (``gone``: type -> (type and
        name, attributes changed or None) of the percepts that changed or vanished)."""
        dead: set[tuple] = set()
        by_pid = r.by_pid
        for j, ptype, reads, _ in r.patterns:
            for pid, change in gone.get(ptype, ()):
                if change is None or not change.isdisjoint(reads):
                    sols = by_pid.get((j, *pid))
                    if sols:
                        dead |= sols
        for pred in r.preds:
            d = delta.get(pred)
            if d is None:
                continue
            added, removed = d
            for f in removed:
                sols = r.by_fact.get((pred, f))
                if sols:
                    dead |= sols
            for npred, mask, _, _ in r.neg_keys:
                if npred == pred:
                    for f in added:
                        sols = r.by_neg.get((pred, mask, tuple([f[i] for i in mask])))
                        if sols:
                            dead |= sols
        count = st.count
        for sol in dead:
            head = r.drop(sol)
            n = count[head] - 1
            if n:
                count[head] = n
            else:
                del count[head]
            touched.add(head)

    def _seed(self, st, r: Rule, pi, bi, fresh: dict, delta: Delta, budget, touched,
              matched: dict) -> None:
        """Find and keep the new solutions of ``r``: by its seeded plans, or by its full
        plan once they cost more than it did (many changes, or many places a change fits)."""
        by_type = pi.by_type
        for t, n in r.need:  # fewer percepts of a type than patterns: no solution
            if len(by_type.get(t, ())) < n:
                return
        found: list = []
        start = budget.spent
        runs = 0
        for pl, emit, b, seed in _seeds(r, pi, bi, fresh, delta, matched):
            if budget.spent - start + RUN_COST * runs > r.cost:
                pl, emit = r.main
                found = self._run(r, pl, pi, bi, None, emit, budget, None)
                r.cost = max(1, budget.spent - start)
                break
            runs += 1
            found += self._run(r, pl, pi, bi, b, emit, budget, seed)
        st.keep(r, found, touched)


def _seeds(r: Rule, pi: PerceptIndex, bi: BeliefIndex, fresh: dict, delta: Delta,
           matched: dict):
    """The seeded plans (plan, emit, bindings, seed) that find ``r``'s new solutions: from
    each changed percept a pattern reads, each new belief of a relation, and the bindings
    under which a negated relation lost its last belief. Looser range look-ups pay from
    :data:`WIDEN_AT` percepts on (below, scanning costs less). ``matched``: the cycle's
    :func:`_matching` answers."""
    widen = len(pi.percepts) >= WIDEN_AT
    for j, ptype, reads, name in r.patterns:
        new = fresh.get(ptype)
        if not new:
            continue
        cands = [i for i, change in new if change is None or not change.isdisjoint(reads)]
        if cands and name is not None:
            percepts = pi.percepts
            cands = [i for i in cands if percepts[i].name == name]
        if cands:
            yield (*r.seeded("p", j, widen), None, cands)
    for j, pred, sig in r.lit_sigs:
        d = delta.get(pred)
        if d is not None and d[0]:
            key = (pred, sig)
            seed = matched.get(key)
            if seed is None:
                seed = matched[key] = _matching(sig, d[0])
            if seed:
                yield (*r.seeded("l", j, widen), None, seed)
    for j, (pred, mask, _, _) in enumerate(r.neg_keys):
        if pred in delta:
            for b in _released(r.negs[j], mask, delta[pred][1], bi):
                yield (*r.seeded("n", j, widen), b, None)


def _many(gone: dict, fresh: dict, pi: PerceptIndex) -> bool:
    """More percepts changed, came or went than :data:`REBUILD` of them (and than
    :data:`FOLLOW`)."""
    n = sum(map(len, fresh.values())) + sum(1 for ch in gone.values() if ch is None)
    return n > FOLLOW and n > REBUILD * len(pi.percepts)


def _matching(sig: tuple, facts: set[tuple]) -> list[tuple]:
    """The ``facts`` a literal of signature ``sig`` (:func:`_signature`) can match,
    sorted."""
    n, consts = sig
    return sorted((f for f in facts if len(f) == n and all(f[i] == a for i, a in consts)),
                  key=repr)


def _released(lit, mask, removed: set[tuple], bi: BeliefIndex) -> list[dict]:
    """Bindings of ``lit``'s looked-up variables under which the negated ``lit`` lost its
    last matching belief (one of ``removed`` was it), sorted."""
    out: dict[tuple, dict] = {}
    for f in removed:
        key = tuple(f[i] for i in mask)
        if key in out or bi.lookup(lit.pred, mask, key):
            continue
        b: dict = {}
        for i in mask:
            a = lit.args[i]
            if not isinstance(a, Var):
                ok = f[i] == a
            else:
                ok = b.setdefault(a, f[i]) == f[i]
            if not ok:
                break
        else:
            out[key] = b
    return [out[k] for k in sorted(out, key=repr)]


def _recompute(full_stratum, st: Stratum, pi, bi: BeliefIndex, budget, delta: Delta) -> None:
    """A recursive stratum from scratch, and what changed in it."""
    old = {p: bi.facts.get(p, set()) for p in st.preds}
    for p in st.preds:
        bi.apply(p, set(), old[p])
    full_stratum(st.index, pi, bi, budget)
    for p in st.preds:
        new = bi.facts.get(p, set())
        if new != old[p]:
            delta[p] = (new - old[p], old[p] - new)
