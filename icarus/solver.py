"""Means-ends problem solving over a goal stack, interleaved with execution.

Invoked when no executable skill path exists for the current goal. Skill chaining first
(a skill for the goal whose start conditions are unmet: push one of them; a skill whose
start holds but whose next subgoal has no path: push that subgoal), concept chaining
otherwise (decompose the goal with a clause of its definition and push a subconcept; a
clause that fails gives way to the concept's next clause). A negated goal is chained onto
skills that delete it or onto a concept whose definition excludes it. Several top-level
goals form a root frame: a goal with an executable path is executed as it is; when none
has one, one of them is pushed (the Sussman anomaly is solved by working again on a goal
that a later one undid). The variants are binding strategies registered by name
(:mod:`icarus.strategies`): how a decomposed goal's variables get their bindings, and
whether the paper's extension keeps objects in place. What the solver needs of the domain
comes through :class:`icarus.domain.Domain`.

Every decision is an event (:mod:`icarus.events`); a goal that fails says why with a
:class:`~icarus.events.Failure` (text and end cause); the solver never does I/O.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from . import strategies
from .concept_chaining import ConceptChaining, Frame, _has_vars
from .domain import NEUTRAL, Domain
from .events import (
    Achieved,
    EndCause,
    Event,
    Exclude,
    Failed,
    Failure,
    Impasse,
    Popped,
    Push,
    SkillChain,
    Thinking,
)
from .execute import Executor, Path, holds
from .goals import excluders, goals_text
from .match import BeliefIndex, PerceptIndex, substitute
from .terms import Concept, Literal, Var
from .unparse import literal_text

__all__ = ["Frame", "Outcome", "ProblemSolver"]

MAX_DECISIONS = 200  # per cycle, before the solver yields


@dataclass(frozen=True)
class Outcome:
    path: Path | None = None
    done: bool = False
    failure: Failure | None = None


class ProblemSolver(ConceptChaining):
    leaf: str = ""  # the last literal that had neither a skill nor a definition

    def __init__(
        self,
        executor: Executor,
        concepts: tuple[Concept, ...],
        variant: str,
        depth_limit: int,
        tol: float,
        learn: Callable[[Frame, PerceptIndex, BeliefIndex, list[Event]], None],
        domain: Domain = NEUTRAL,
    ):
        self.ex = executor
        self.concepts: dict[str, list[Concept]] = {}
        for c in concepts:
            self.concepts.setdefault(c.head.pred, []).append(c)
        self.variant = variant
        self.strategy = strategies.get(variant)
        self.domain = domain
        self.depth_limit = depth_limit
        self.tol = tol
        self.learn = learn
        self.stack: list[Frame] = []
        self.banned: set = set()
        # goals that failed, per world state (the percepts): a state seen again is not
        # searched again the same way, so grasp / put-back loops end
        self.memos: dict[object, set[Literal]] = {}
        self.state: object = None

    @property
    def memo(self) -> set[Literal]:
        return self.memos.setdefault(self.state, set())

    def reset(self, goals: tuple[Literal, ...]) -> None:
        """The goal stack for a run: the goal, or a root frame over several goals."""
        if len(goals) == 1:
            self.stack = [Frame(goals[0], 0)]
        else:
            self.stack = [Frame(Literal("and", ()), 0, "goals", subgoals=list(goals))]

    @staticmethod
    def frame_text(f: Frame) -> str:
        return goals_text(f.subgoals) if f.kind == "goals" else literal_text(f.goal)

    @staticmethod
    def frame_holds(f: Frame, bi: BeliefIndex) -> bool:
        if f.kind == "goals":
            return all(holds(g, bi) for g in f.subgoals)
        return holds(f.goal, bi)

    # -- the cycle's decision -------------------------------------------------------------

    def decide(
        self, pi: PerceptIndex, bi: BeliefIndex, previous: Path, events: list[Event]
    ) -> Outcome:
        self._pop_satisfied(pi, bi, events)
        for _ in range(MAX_DECISIONS):
            if not self.stack:
                return Outcome(done=True)
            top = self.stack[-1]
            if self.frame_holds(top, bi):
                self._achieved(pi, bi, events)
                continue
            if top.kind == "goals":
                path = self._root_path(top, pi, bi, previous)
                if path:
                    return Outcome(path=path)
                if len(self.stack) == 1:
                    events.append(Impasse(self.frame_text(top)))
                failure = self._next_subgoal(top, pi, bi, events)
                if failure is not None:
                    return Outcome(failure=failure)
                continue
            path = self.ex.find_path(
                top.goal, pi, bi, previous, frozenset(self.banned), self._protected(),
                self.depth_limit,
            )
            if path:
                if not top.pre:
                    first = self.ex.skills[path[0].index]
                    b = path[0].binding_dict()
                    top.pre = [substitute(x, b) for x in first.start]
                return Outcome(path=path)
            if len(self.stack) == 1 and top.kind == "new" and not top.solved:
                events.append(Impasse(literal_text(top.goal)))
            failure = self._solve_step(top, pi, bi, events)
            if failure is not None:
                return Outcome(failure=failure)
        events.append(Thinking(f"{MAX_DECISIONS} problem-solving steps without an executable "
                               "skill; continuing next cycle"))
        return Outcome()

    def _root_path(self, root: Frame, pi, bi, previous: Path) -> Path | None:
        """Execution over several goals: a path for the first unsatisfied goal that has one
        (the current path's goal first, so a path under way is kept)."""
        todo = [g for g in root.subgoals if not holds(g, bi) and g not in root.failed_sub]
        if previous:
            todo.sort(key=lambda g: g != previous[0].goal)
        for g in todo:
            path = self.ex.find_path(g, pi, bi, previous, frozenset(self.banned),
                                     frozenset(), self.depth_limit)
            if path:
                return path
        return None

    def action_failed(self, pi, bi, reason: str, events) -> None:
        """The same action failed again: give up the binding set of the nearest concept
        frame for another one chosen afresh (as a failed subgoal would), so the solver stops
        returning to a spot or block that does not work. Without another binding set (a
        ground goal) nothing changes: the action is retried up to the agent's limit."""
        for i in range(len(self.stack) - 1, -1, -1):
            f = self.stack[i]
            if f.kind == "concept" and f.binding is not None:
                nxt = self._next_binding(f, pi, bi)
                if nxt is None:
                    return
                while len(self.stack) > i + 1:
                    g = self.stack.pop()
                    events.append(Popped(literal_text(g.goal), "an action under it failed again"))
                self._backtrack(f, nxt, f"an action failed again: {reason}", bi, events)
                return

    def _pop_satisfied(self, pi, bi, events) -> None:
        for i, f in enumerate(self.stack):
            if self.frame_holds(f, bi):
                while len(self.stack) > i + 1:
                    if self.frame_holds(self.stack[-1], bi):
                        self._achieved(pi, bi, events)
                        continue
                    g = self.stack.pop()
                    events.append(Popped(literal_text(g.goal), "an enclosing goal holds"))
                return

    def _achieved(self, pi, bi, events) -> None:
        f = self.stack.pop()
        events.append(Achieved(self.frame_text(f), f.depth))
        if f.solved:
            self.learn(f, pi, bi, events)
        if self.stack:
            parent = self.stack[-1]
            if parent.kind in ("concept", "goals"):
                parent.achieved.append((f.goal, tuple(f.pre)))
                if parent.binding is not None and self.strategy.anchored \
                        and not parent.unprotected:
                    parent.protected = parent.protected | {
                        a for a in f.goal.args if isinstance(a, str)}
            parent.pre.extend(p for p in f.pre if p not in parent.pre)
            if parent.kind == "skill" and parent.chain and parent.chain[2] == f.goal \
                    and parent.chain not in parent.chains:
                parent.chains.append(parent.chain)

    # -- one problem-solving step on the top frame ----------------------------------------

    def _solve_step(self, top: Frame, pi, bi, events) -> Failure | None:
        if top.kind in ("concept", "goals"):
            return self._next_subgoal(top, pi, bi, events)
        if top.depth >= self.depth_limit:
            return self._fail(top, Failure(f"depth limit {self.depth_limit} reached",
                                           EndCause.DEPTH_LIMIT), pi, bi, events)
        if top.goal.negated:
            if self._skill_chain(top, pi, bi, events) or self._exclude_chain(top, events):
                return None
            return self._fail(top, self._no_way(top, "excludes"), pi, bi, events)
        if self.strategy.anchored and not top.concept_tried and _has_vars(top.goal):
            # An underspecified goal: skill chaining would bind its variables by percept
            # order (a learned letter skill's start conditions on b1, b2, ...), which is the
            # grounding the extension replaces; decompose with chosen bindings first.
            top.concept_tried = True
            if self._concept_chain(top, pi, bi, events):
                return None
        # skills learned in this run serve execution; where the goal has a definition to
        # decompose they are chained onto last (their start holds what happened to be true
        # when they were learned, not what the goal needs)
        split = any(c.relations for c in self.concepts.get(top.goal.pred, ()))
        if self._skill_chain(top, pi, bi, events, learned=False if split else None):
            return None
        if not top.concept_tried:
            top.concept_tried = True
            if self._concept_chain(top, pi, bi, events):
                return None
        if split and self._skill_chain(top, pi, bi, events, learned=True):
            return None
        why = Failure(top.why, EndCause.UNSATISFIABLE_GOAL) if top.why else None
        return self._fail(top, why or self._no_way(top, "decomposes"), pi, bi, events)

    def _no_way(self, top: Frame, how: str) -> Failure:
        reason = f"no skill achieves {literal_text(top.goal)} and no definition {how} it"
        self.leaf = reason
        return Failure(reason, EndCause.NO_APPLICABLE_SKILL)

    def _exclude_chain(self, top: Frame, events) -> bool:
        """A negated goal: push a concept instance whose definition excludes it."""
        for lit in excluders(top.goal, self.concepts):
            if self._on_stack(lit) or lit in self.memo or ("exclude", lit) in top.tried:
                continue
            top.tried.add(("exclude", lit))
            top.kind, top.chain, top.solved = "skill", None, True
            events.append(Exclude(literal_text(top.goal), literal_text(lit)))
            self._push(lit, top, events)
            return True
        return False

    def _protected(self) -> frozenset:
        """Objects the nearest concept-chaining frame keeps in place (its anchors and the
        objects of subgoals achieved since)."""
        for f in reversed(self.stack):
            if f.kind == "concept" and f.binding is not None:
                return frozenset() if f.unprotected else f.protected
        return frozenset()

    def _touches_protected(self, i: int, b: dict) -> bool:
        protected = self._protected()
        if not protected:
            return False
        s = self.ex.skills[i]
        for a in s.actions:
            arg = a.args[0] if a.args else None
            if isinstance(arg, Var):
                arg = b.get(arg)
            if arg in protected:
                return True
        return False

    def _on_stack(self, lit: Literal) -> bool:
        return any(f.goal == lit for f in self.stack if f.kind != "goals")

    def _skill_chain(self, top: Frame, pi, bi, events, learned: bool | None = None) -> bool:
        """Push an unmet start condition of a skill for the goal; for a skill whose start
        holds but whose first unsatisfied subgoal has no path, push that subgoal (only when
        no skill has an unmet start condition to push). Among the skills and bindings, the
        one with the fewest unmet start conditions goes first (then the fewest unmet parts of
        them by their definitions, then skill order, then binding order): the closest to
        executable. ``learned``: only the skills learned in
        this run (True), only the others (False), or all (None)."""
        options = []
        for i, via in self.ex.retrieve(top.goal):
            if learned is not None and (i >= self.ex.given) != learned:
                continue
            s = self.ex.skills[i]
            if not s.start and s.primitive:
                continue
            for n, b in enumerate(self.ex.percept_matches(i, top.goal, pi, bi, via)):
                if n >= 16:
                    break
                if s.primitive and self._touches_protected(i, b):
                    continue
                bt = tuple(sorted(b.items(), key=lambda kv: kv[0].name))
                unmet = [substitute(c, b) for c in s.start]
                unmet = [c for c in unmet if not holds(c, bi)]
                descend = not unmet and not s.primitive
                if descend:  # its next subgoal (a v3.1 skill: its next call's effect)
                    unmet = self.ex.pending(i, b, bi)
                for pre in unmet:
                    if self._on_stack(pre) or (i, bt, pre) in top.tried or pre in self.memo:
                        continue
                    far = 0 if descend else sum(self._unmet_parts(c, bi) for c in unmet)
                    options.append((0 if descend else len(unmet), descend, far, len(options),
                                    i, bt, pre))
                    break
        if not options:
            return False
        _, descend, _, _, i, bt, pre = min(options)
        s = self.ex.skills[i]
        top.tried.add((i, bt, pre))
        learnable = not top.goal.negated  # a learned head is never negated
        top.kind, top.chain, top.solved = "skill", (i, bt, pre) if learnable else None, True
        if top.held_at_start is None:
            top.held_at_start = bi
        # descend: the skill's start holds, work on its subgoal that has no path
        events.append(SkillChain(
            literal_text(top.goal), literal_text(s.head), i,
            alternatives=sum(1 for o in options if o[1] == descend) - 1,
            subgoal=literal_text(pre) if descend else None,
            precondition=None if descend else literal_text(pre)))
        self._push(pre, top, events)
        return True

    def _push(self, lit: Literal, parent: Frame, events) -> None:
        self.stack.append(Frame(lit, parent.depth + 1))
        events.append(Push(literal_text(lit), parent.depth + 1))

    def _fail(self, f: Frame, reason: Failure, pi, bi, events) -> Failure | None:
        """``f`` (the top frame) failed: another binding set or clause if it has one (None),
        else it is popped and its parent told; the failure of the task's goal is returned."""
        assert self.stack and self.stack[-1] is f
        if f.kind == "concept":
            if f.binding is not None:
                nxt = self._next_binding(f, pi, bi)
                if nxt is not None:
                    self._backtrack(f, nxt, reason.text, bi, events)
                    return None
            if self._unprotect(f, reason.text, events) or \
                    self._next_clause(f, reason.text, pi, bi, events):
                return None
        self.stack.pop()
        text = self.frame_text(f)
        if f.kind != "goals":
            self.memo.add(f.goal)
        events.append(Failed(text, reason.text))
        if not self.stack:
            if self.leaf and self.leaf not in reason.text:
                reason = reason.within(after=f" ({self.leaf})")
            return reason.within(before=f"goal {text} failed: ")
        parent = self.stack[-1]
        if parent.kind in ("concept", "goals"):
            parent.failed_sub.add(f.goal)
            if self.strategy.anchored and parent.binding is not None:
                # every subgoal is needed: these bindings cannot succeed; choose others now
                return self._fail(parent, reason.within(f"subgoal {literal_text(f.goal)} failed: "),
                                  pi, bi, events)
        elif parent.kind == "skill":
            parent.kind = "new"  # try another precondition, another skill, or concepts
        return None
