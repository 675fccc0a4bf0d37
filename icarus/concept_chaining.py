"""Concept chaining for the problem solver (:mod:`icarus.solver`): decompose a goal with a
clause of its concept's definition, choose the bindings of its variables (the variant's
strategy), push its subgoals one at a time, and back up: another binding set, the same
bindings without keeping objects in place, then the concept's next clause.

A clause's negated relations become negated subgoals; their variables that occur nowhere
else in the clause stay universal (no instance may hold).
"""

from __future__ import annotations

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .bindings import BindingSet, Selection
from .events import (
    Backtrack,
    Bindings,
    Decompose,
    EndCause,
    Failed,
    Failure,
    Instantiate,
    NoBindings,
    Subgoal,
)
from .frames import Agenda, Decomposition, Frame, GoalFrame
from .goalmatch import holds, unify_head
from .goals import universal_vars
from .match import substitute
from .strategies import Request
from .terms import Concept, Literal, Var, canonical_bindings
from .unparse import literal_text

MAX_RIVALS_SHOWN = 10
MAX_PUSHES = 3  # a subgoal pushed this often without coming to hold counts as failed


class ConceptChaining:
    """The concept-chaining half of :class:`icarus.solver.ProblemSolver` (a mixin: it uses
    the solver's stack, executor, concepts, strategy, domain, memo and failure handling)."""

    def _unmet_parts(self, lit: Literal, bi) -> int:
        """How far an unmet literal is from holding: the fewest unmet relations of a clause
        of its definition (1 for a literal with no relations to count)."""
        best = None
        for c in self.concepts.get(lit.pred, ()):
            b = unify_head(c.head, lit) if c.relations and not lit.negated else None
            if b is not None:
                n = sum(1 for r in c.relations if not holds(substitute(r, b), bi))
                best = n if best is None else min(best, n)
        return max(best or 1, 1)

    def _concept_chain(self, top: GoalFrame, pi, bi, events) -> bool:
        """Decompose the goal with the next clause of its concept that has bindings (the
        clauses of a disjunctive concept in order, from ``top.clause``)."""
        clauses = self.concepts.get(top.goal.pred, ())
        while top.clause < len(clauses):
            c = clauses[top.clause]
            top.clause += 1
            rels = [r for r in c.relations if not r.negated]
            negs = [r for r in c.relations if r.negated]
            if not rels and not negs:
                continue
            initial = unify_head(c.head, top.goal)
            if initial is None:
                continue
            if rels:
                selection = self._select(c, initial, top.goal, pi, bi)
            else:  # only negated relations: the head binds what they need
                selection = Selection(BindingSet(canonical_bindings(initial), (), ()), ())
            events.append(Decompose(
                literal_text(top.goal), self.variant, tuple(literal_text(r) for r in rels),
                _pred_counts(rels), negated=tuple(literal_text(r) for r in negs) or None,
                clause=top.clause - 1 if top.clause > 1 else None))
            if selection.chosen is None:
                top.why = selection.reason
                events.append(NoBindings(literal_text(top.goal), selection.reason))
                continue
            outer = self._protected()  # (top is not decomposed yet)
            d = Decomposition(concept=c, alternatives=list(selection.rivals), held_at_start=bi)
            top.work, top.solved = d, True
            self._instantiate(top, d, selection.chosen, bi, events)
            if not rels:  # no anchors of its own: what the enclosing goal keeps stays kept
                d.protected = outer
            return True
        return False

    def _select(self, c: Concept, initial, goal: Literal, pi, bi,
                exclude: frozenset = frozenset()) -> Selection:
        ground = not any(isinstance(a, Var) for a in goal.args)
        free = self.domain.instantiation_order(pi, bi)
        if ground and all(v in initial for r in c.relations for v in r.vars()):
            b = canonical_bindings(initial)
            rels = [r for r in c.relations if not r.negated]
            sat = tuple(i for i, r in enumerate(rels) if holds(substitute(r, initial), bi))
            left = tuple(i for i in range(len(rels)) if i not in sat)
            return Selection(BindingSet(b, sat, left), ())
        return self.strategy.select(Request(c, initial, pi, bi, free, self.tol, self.domain,
                                            exclude, self.ex.budget, self._reserved))

    def _instantiate(self, top: GoalFrame, d: Decomposition, chosen: BindingSet, bi,
                     events) -> None:
        b = chosen.as_dict()
        rels = [r for r in d.concept.relations if not r.negated]
        d.binding = chosen
        d.protected = frozenset(chosen.anchors)
        d.subgoals = [substitute(r, b) for r in rels]
        univ = universal_vars(d.concept)  # stay universal: no instance may hold
        bn = {v: x for v, x in b.items() if v not in univ}
        d.subgoals += [substitute(r, bn) for r in d.concept.relations if r.negated]
        d.initially_true = [sg for sg in d.subgoals if holds(sg, bi)]
        d.failed_sub = set()
        events.append(Bindings(
            literal_text(top.goal), chosen,
            satisfied=tuple(literal_text(d.subgoals[i]) for i in chosen.satisfied),
            satisfied_counts=_pred_counts([rels[i] for i in chosen.satisfied]),
            left_out=tuple(literal_text(d.subgoals[i]) for i in chosen.left_out),
            rivals=tuple(d.alternatives[:MAX_RIVALS_SHOWN]),
            rival_count=len(d.alternatives)))
        bound_by_beliefs = {v for i in chosen.satisfied for v in rels[i].vars()}
        inst = tuple((f"?{v.name}", o) for v, o in chosen.bindings if v not in bound_by_beliefs)
        if inst:
            events.append(Instantiate(literal_text(top.goal), inst))

    def _next_binding(self, f: GoalFrame, pi, bi) -> BindingSet | None:
        """Another binding set, chosen afresh in the current state, not tried before."""
        d = f.decomposition
        d.tried_bindings.add(d.binding.bindings)
        if all(r.negated for r in d.concept.relations):
            return None  # the head's bindings were the only ones
        initial = unify_head(d.concept.head, f.goal) or {}
        sel = self._select(d.concept, initial, f.goal, pi, bi, frozenset(d.tried_bindings))
        for bs in ((sel.chosen,) if sel.chosen else ()) + sel.rivals:
            if bs.bindings not in d.tried_bindings:
                d.alternatives = [r for r in sel.rivals if r.bindings not in d.tried_bindings]
                return bs
        return None

    def _next_subgoal(self, top: Frame, pi, bi, events) -> Failure | None:
        """Push the next subgoal of a decomposed goal or of the root (the ones achievable
        now first, in the strategy's order), or fail the frame when none is left."""
        agenda = top.agenda
        for sg, n in agenda.pushes.items():
            if n >= MAX_PUSHES and sg not in agenda.failed_sub:
                agenda.failed_sub.add(sg)
                events.append(Failed(literal_text(sg), f"worked on {n} times without holding"))
        unsat = [
            (i, sg) for i, sg in enumerate(agenda.subgoals)
            if not holds(sg, bi) and sg not in agenda.failed_sub and not self._on_stack(sg)
            and sg not in self.memo
        ]
        if len(agenda.achieved) > 4 * len(agenda.subgoals) + 4:
            return self._fail(top, _no_skill("its subgoals keep undoing each other"),
                              pi, bi, events)
        if not unsat:
            if any(not holds(sg, bi) for sg in agenda.subgoals):
                return self._fail(top, _no_skill("every remaining subgoal failed"), pi, bi, events)
            return self._fail(top, _no_skill("all subgoals hold but the goal does not"),
                              pi, bi, events)
        if self.strategy.anchored:
            unsat = _outward(agenda, unsat)
        unsat = _in_fill_order(top.decomposition, unsat)
        choice = unsat[0]
        now = False
        for i, sg in unsat:
            if self.ex.find_path(sg, pi, bi, (), frozenset(self.banned), self._protected(),
                                 self.depth_limit):
                choice, now = (i, sg), True
                break
        agenda.pushes[choice[1]] = agenda.pushes.get(choice[1], 0) + 1
        events.append(Subgoal(top.text(), literal_text(choice[1]), now,
                              tuple(literal_text(sg) for _, sg in unsat)))
        self._push(choice[1], top, events)
        return None

    def _unprotect(self, f: GoalFrame, reason: str, events) -> bool:
        """The last binding set failed while objects were kept in place: try it once more
        letting achieved subgoals be undone and redone (goal interactions such as the
        Sussman anomaly need a built relation taken apart)."""
        d = f.decomposition
        if d.unprotected or not d.protected or d.binding is None \
                or all(r.negated for r in d.concept.relations):  # kept by the enclosing goal
            return False
        events.append(Backtrack(literal_text(f.goal), reason,
                                next="the same bindings, objects no longer kept in place"))
        self.memo.difference_update(d.failed_sub)
        d.unprotected, d.protected = True, frozenset()
        d.restart()
        return True

    def _next_clause(self, f: GoalFrame, reason: str, pi, bi, events) -> bool:
        """Decompose a failed concept frame with the next clause of its concept."""
        if f.clause >= len(self.concepts.get(f.goal.pred, ())):
            return False
        events.append(Backtrack(literal_text(f.goal), reason, next_clause=f.clause))
        failed, f.work = f.work, None
        if self._concept_chain(f, pi, bi, events):
            return True
        f.work = failed
        return False

    def _backtrack(self, f: GoalFrame, nxt: BindingSet, reason: str, bi, events) -> None:
        events.append(Backtrack(literal_text(f.goal), reason, next=nxt))
        self._instantiate(f, f.decomposition, nxt, bi, events)
        f.decomposition.restart()


def _outward(agenda: Agenda, unsat: list) -> list:
    """Work outward from what stays in place: a subgoal joining an anchored object to a free
    one first; one with no anchored object only when none is left (a relation that holds
    outside the chosen consistent part is in the wrong place: its objects are not anchors,
    it will be broken and redone)."""
    anch = set(agenda.protected)

    def category(sg):
        n = sum(1 for a in sg.args if a in anch)
        return 0 if n == 1 else (1 if n == 0 else 2)

    best = min(category(sg) for _, sg in unsat)
    return [(i, sg) for i, sg in unsat if category(sg) == best]


def _in_fill_order(d: Decomposition | None, unsat: list) -> list:
    """Where the binding set says in which order its objects must be put in place (a
    placement whose strays must move one after the other), only the subgoals that come
    first: a subgoal's place is that of its variable filled last. Where the order is only
    preferred (``BindingSet.strict`` false), every subgoal, in that order."""
    order = d.binding.order if d is not None and d.binding is not None else ()
    if not order:
        return unsat
    rels = [r for r in d.concept.relations if not r.negated]
    rank = {v: k for k, v in enumerate(order)}

    def place(i: int) -> int:
        return max((rank.get(v, -1) for v in rels[i].vars()), default=-1) \
            if i < len(rels) else len(order)

    if not d.binding.strict:
        return sorted(unsat, key=lambda p: place(p[0]))
    best = min(place(i) for i, _ in unsat)
    return [(i, sg) for i, sg in unsat if place(i) == best]


def _pred_counts(lits) -> tuple[tuple[str, int], ...]:
    out: dict[str, int] = {}
    for r in lits:
        out[r.pred] = out.get(r.pred, 0) + 1
    return tuple(out.items())


def _no_skill(text: str) -> Failure:
    return Failure(text, EndCause.NO_APPLICABLE_SKILL)


def _has_vars(lit: Literal) -> bool:
    return any(isinstance(a, Var) for a in lit.args)
