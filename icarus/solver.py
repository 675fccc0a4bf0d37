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
from .concept_chaining import ConceptChaining, _has_vars
from .domain import NEUTRAL, Domain
from .events import (
    Achieved,
    EndCause,
    Event,
    Failed,
    Failure,
    Impasse,
    Popped,
    Push,
    Thinking,
)
from .execute import Executor, Path
from .frames import Agenda, Frame, GoalFrame, RootFrame, SkillStep
from .goalmatch import holds, witness
from .match import BeliefIndex, PerceptIndex, substitute
from .skill_chaining import SkillChaining
from .terms import Concept, Literal, Var
from .unparse import literal_text

__all__ = ["Frame", "Outcome", "ProblemSolver"]

MAX_DECISIONS = 200  # per cycle, before the solver yields


@dataclass(frozen=True)
class Outcome:
    path: Path | None = None
    done: bool = False
    failure: Failure | None = None


class ProblemSolver(SkillChaining, ConceptChaining):
    """The goal stack and its decisions. Its public face (what the agent uses):
    :meth:`reset`, :meth:`observe`, :meth:`decide`, :meth:`action_failed`, :meth:`ban`,
    :meth:`unban`, :meth:`goal_stack` and :attr:`strategy`."""

    def __init__(
        self,
        executor: Executor,
        concepts: tuple[Concept, ...],
        variant: str,
        depth_limit: int,
        tol: float,
        learn: Callable[[GoalFrame, PerceptIndex, BeliefIndex, list[Event]], None],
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
        self.banned: set = set()  # skill instances (index, bindings) not to use
        # goals that failed, per world state (the percepts): a state seen again is not
        # searched again the same way, so grasp / put-back loops end
        self.memos: dict[object, set[Literal]] = {}
        self.state: object = None
        self._reserved: frozenset = frozenset()
        # (depth, reason) of the deepest literal that had neither a skill nor a definition:
        # where the search came closest to a path, named when the task's goal fails
        self.leaf: tuple[int, str] | None = None

    # -- the public face --------------------------------------------------------------------

    def reset(self, goals: tuple[Literal, ...]) -> None:
        """The goal stack for a run: the goal, or a root frame over several goals."""
        self.leaf = None
        if len(goals) == 1:
            self.stack = [GoalFrame(goals[0], 0)]
        else:
            self.stack = [RootFrame(Agenda(list(goals)))]

    def observe(self, state: object) -> None:
        """The world state of this cycle (hashable: the percepts): what failed goals are
        remembered under."""
        self.state = state

    def ban(self, instance: tuple) -> bool:
        """Use skill instance ``(index, bindings)`` no more (until :meth:`unban`); whether
        it was allowed before."""
        new = instance not in self.banned
        self.banned.add(instance)
        return new

    def unban(self, instance: tuple) -> None:
        self.banned.discard(instance)

    def goal_stack(self) -> tuple[str, ...]:
        """The goal stack, bottom first, as text."""
        return tuple(f.text() for f in self.stack)

    @property
    def memo(self) -> set[Literal]:
        return self.memos.setdefault(self.state, set())

    # -- the cycle's decision -------------------------------------------------------------

    def decide(
        self, pi: PerceptIndex, bi: BeliefIndex, previous: Path, events: list[Event]
    ) -> Outcome:
        """Pop what holds; then, until a path is found, the task fails or the cycle's
        decisions run out: a path for the top goal, else one problem-solving step on it."""
        self.reserved(bi)
        self._pop_satisfied(pi, bi, events)
        for _ in range(MAX_DECISIONS):
            if not self.stack:
                return Outcome(done=True)
            top = self.stack[-1]
            if top.holds(bi):
                self._achieved(pi, bi, events)
                continue
            path = self._path_for(top, pi, bi, previous)
            if path:
                return Outcome(path=path)
            if len(self.stack) == 1 and _fresh(top):  # the task's goal has no path
                events.append(Impasse(top.text()))
            failure = self._solve_step(top, pi, bi, events)
            if failure is not None:
                return Outcome(failure=failure)
        events.append(Thinking(f"{MAX_DECISIONS} problem-solving steps without an executable "
                               "skill; continuing next cycle"))
        return Outcome()

    def _path_for(self, top: Frame, pi, bi, previous: Path) -> Path | None:
        """An executable path for the top frame's goal (the root: for one of its goals); a
        goal's first path records the start conditions of its first skill."""
        if isinstance(top, RootFrame):
            return self._root_path(top, pi, bi, previous)
        path = self.ex.find_path(top.goal, pi, bi, previous, frozenset(self.banned),
                                 self._protected(), self.depth_limit)
        if path and not top.pre:
            first = self.ex.skills[path[0].index]
            b = path[0].binding_dict()
            top.pre = [substitute(x, b) for x in first.start]
        return path

    def _root_path(self, root: RootFrame, pi, bi, previous: Path) -> Path | None:
        """Execution over several goals: a path for the first unsatisfied goal that has one
        (the current path's goal first, so a path under way is kept)."""
        agenda = root.agenda
        todo = [g for g in agenda.subgoals if not holds(g, bi) and g not in agenda.failed_sub]
        if previous:
            todo.sort(key=lambda g: g != previous[0].goal)
        reserved = self.reserved(bi)
        for g in todo:
            path = self.ex.find_path(g, pi, bi, previous, frozenset(self.banned),
                                     reserved, self.depth_limit, reserved)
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
            if _binding(f) is not None:
                nxt = self._next_binding(f, pi, bi)
                if nxt is None:
                    return
                while len(self.stack) > i + 1:
                    g = self.stack.pop()
                    events.append(Popped(g.text(), "an action under it failed again"))
                self._backtrack(f, nxt, f"an action failed again: {reason}", bi, events)
                return

    def _pop_satisfied(self, pi, bi, events) -> None:
        for i, f in enumerate(self.stack):
            if f.holds(bi):
                while len(self.stack) > i + 1:
                    if self.stack[-1].holds(bi):
                        self._achieved(pi, bi, events)
                        continue
                    g = self.stack.pop()
                    events.append(Popped(g.text(), "an enclosing goal holds"))
                return

    def _achieved(self, pi, bi, events) -> None:
        """The top frame's goal holds: pop it, learn from it, tell its parent."""
        f = self.stack.pop()
        events.append(Achieved(f.text(), f.depth))
        if f.solved:
            self.learn(f, pi, bi, events)
        if not self.stack:
            return
        parent = self.stack[-1]
        agenda = parent.agenda
        if agenda is not None:
            agenda.achieved.append((f.goal, tuple(f.pre)))
            d = parent.decomposition
            if d is not None and d.binding is not None and self.strategy.anchored \
                    and not d.unprotected:
                d.protected = d.protected | {a for a in f.goal.args if isinstance(a, str)}
        parent.pre.extend(p for p in f.pre if p not in parent.pre)
        chain = parent.chain if isinstance(parent, GoalFrame) else None
        if chain and chain[2] == f.goal and chain not in parent.chains:
            parent.chains.append(chain)

    # -- one problem-solving step on the top frame ----------------------------------------

    def _solve_step(self, top: Frame, pi, bi, events) -> Failure | None:
        if top.agenda is not None:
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
        # skills learned in this run serve execution; problem solving chains onto them last,
        # after the goal's definition (their start holds what happened to be true when they
        # were learned, not what the goal needs: a delivery skill learned with the truck at
        # the destination would send it there before fetching the package)
        if self._skill_chain(top, pi, bi, events, learned=False):
            return None
        if not top.concept_tried:
            top.concept_tried = True
            if self._concept_chain(top, pi, bi, events):
                return None
        if self._skill_chain(top, pi, bi, events, learned=True):
            return None
        why = Failure(top.why, EndCause.UNSATISFIABLE_GOAL) if top.why else None
        return self._fail(top, why or self._no_way(top, "decomposes"), pi, bi, events)

    def _no_way(self, top: GoalFrame, how: str) -> Failure:
        reason = f"no skill achieves {literal_text(top.goal)} and no definition {how} it"
        if self.leaf is None or top.depth > self.leaf[0]:
            self.leaf = (top.depth, reason)
        return Failure(reason, EndCause.NO_APPLICABLE_SKILL)

    def _protected(self) -> frozenset:
        """Objects the nearest concept-chaining frame keeps in place (its anchors and the
        objects of subgoals achieved since), and those serving a held top-level goal."""
        reserved = self._reserved
        for f in reversed(self.stack):
            d = f.decomposition
            if d is not None and d.binding is not None:
                return reserved if d.unprotected else d.protected | reserved
        return reserved

    def reserved(self, bi: BeliefIndex) -> frozenset:
        """The objects by which the held top-level goals with variables hold (the first
        instance of each): a free variable of another goal gets them last, and no action
        under another goal may act on them, so goals bound freely do not undo each other.
        Goals that name their objects reserve nothing (the Sussman anomaly must take a
        built relation apart)."""
        root = self.stack[0] if self.stack else None
        out: set = set()
        if isinstance(root, RootFrame):
            for g in root.agenda.subgoals:
                if g.negated or not _has_vars(g):
                    continue
                w = witness(g, bi)
                if w is not None:
                    out.update(a for a, x in zip(w, g.args, strict=True) if isinstance(x, Var))
        self._reserved = frozenset(out)
        return self._reserved

    def _on_stack(self, lit: Literal) -> bool:
        return any(f.goal == lit for f in self.stack if isinstance(f, GoalFrame))

    def _push(self, lit: Literal, parent: Frame, events) -> None:
        self.stack.append(GoalFrame(lit, parent.depth + 1))
        events.append(Push(literal_text(lit), parent.depth + 1))

    def _fail(self, f: Frame, reason: Failure, pi, bi, events) -> Failure | None:
        """``f`` (the top frame) failed: another binding set or clause if it has one (None),
        else it is popped and its parent told; the failure of the task's goal is returned."""
        assert self.stack and self.stack[-1] is f
        if f.decomposition is not None and self._retry(f, reason, pi, bi, events):
            return None
        self.stack.pop()
        text = f.text()
        if isinstance(f, GoalFrame):
            self.memo.add(f.goal)
        events.append(Failed(text, reason.text))
        if not self.stack:
            if self.leaf is not None and self.leaf[1] not in reason.text:
                reason = reason.within(after=f" ({self.leaf[1]})")
            return reason.within(before=f"goal {text} failed: ")
        parent = self.stack[-1]
        if parent.agenda is not None:
            parent.agenda.failed_sub.add(f.goal)
            if self.strategy.anchored and _binding(parent) is not None:
                # every subgoal is needed: these bindings cannot succeed; choose others now
                return self._fail(parent, reason.within(f"subgoal {literal_text(f.goal)} failed: "),
                                  pi, bi, events)
        elif isinstance(parent.work, SkillStep):
            parent.work = None  # try another precondition, another skill, or concepts
        return None

    def _retry(self, f: GoalFrame, reason: Failure, pi, bi, events) -> bool:
        """A decomposed goal failed: another binding set, the same without keeping objects
        in place, or the concept's next clause (whether one is being tried)."""
        if f.decomposition.binding is not None:
            nxt = self._next_binding(f, pi, bi)
            if nxt is not None:
                self._backtrack(f, nxt, reason.text, bi, events)
                return True
        return self._unprotect(f, reason.text, events) or \
            self._next_clause(f, reason.text, pi, bi, events)


def _fresh(f: Frame) -> bool:
    """Whether no problem solving has begun on ``f`` (the root: each time it is worked on)."""
    return isinstance(f, RootFrame) or (f.work is None and not f.solved)


def _binding(f: Frame):
    """The binding set of a decomposed goal's frame (None for any other frame)."""
    d = f.decomposition
    return d.binding if d is not None else None
