"""Skill chaining for the problem solver (:mod:`icarus.solver`): a skill for the goal whose
start conditions are unmet gets one of them pushed; a skill whose start holds but whose
next subgoal has no path gets that subgoal pushed (it is descended into). A negated goal is
chained onto skills that delete it, or onto a concept whose definition excludes it.
"""

from __future__ import annotations

from typing import NamedTuple

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .events import Exclude, SkillChain
from .frames import GoalFrame, SkillStep
from .goalmatch import holds
from .goals import excluders
from .match import substitute
from .terms import Literal, Var
from .unparse import literal_text

MAX_MATCHES = 16  # bindings of one skill considered per chaining step


class Option(NamedTuple):
    """One way to chain: ordered so that the closest to executable comes first."""

    unmet: int  # unmet start conditions (0 when descending)
    descend: bool  # the start holds: work on its next subgoal
    far: int  # unmet parts of the unmet conditions, by their definitions
    order: int  # skill order, then binding order
    index: int  # the skill
    bindings: tuple
    push: Literal  # the condition or subgoal pushed


class SkillChaining:
    """The skill-chaining half of :class:`icarus.solver.ProblemSolver` (a mixin: it uses
    the solver's executor, stack, memo and protection)."""

    def _skill_chain(self, top: GoalFrame, pi, bi, events, learned: bool | None = None) -> bool:
        """Push an unmet start condition of a skill for the goal; for a skill whose start
        holds but whose first unsatisfied subgoal has no path, push that subgoal (only when
        no skill has an unmet start condition to push). Among the skills and bindings, the
        one with the fewest unmet start conditions goes first (then the fewest unmet parts of
        them by their definitions, then skill order, then binding order): the closest to
        executable. ``learned``: only the skills learned in this run (True), only the others
        (False), or all (None)."""
        options = self._chain_options(top, pi, bi, learned)
        if not options:
            return False
        best = min(options)
        chain = (best.index, best.bindings, best.push)
        top.tried.add(chain)
        learnable = not top.goal.negated  # a learned head is never negated
        top.work, top.solved = SkillStep(chain if learnable else None), True
        top.held_at_chain[chain] = bi
        # descend: the skill's start holds, work on its subgoal that has no path
        pushed = literal_text(best.push)
        events.append(SkillChain(
            literal_text(top.goal), literal_text(self.ex.skills[best.index].head), best.index,
            alternatives=sum(1 for o in options if o.descend == best.descend) - 1,
            subgoal=pushed if best.descend else None,
            precondition=None if best.descend else pushed))
        self._push(best.push, top, events)
        return True

    def _chain_options(self, top: GoalFrame, pi, bi, learned: bool | None) -> list[Option]:
        """For each skill for the goal and each of its first bindings: the first unmet start
        condition (or pending subgoal) not tried, on the stack or failed in this state."""
        options: list[Option] = []
        for i, via in self.ex.retrieve(top.goal):
            if learned is not None and (i >= self.ex.given) != learned:
                continue
            s = self.ex.skills[i]
            if not s.start and s.primitive:
                continue
            for n, b in enumerate(self.ex.percept_matches(i, top.goal, pi, bi, via)):
                if n >= MAX_MATCHES:
                    break
                if s.primitive and self._touches_protected(i, b):
                    continue
                bt = tuple(sorted(b.items(), key=lambda kv: kv[0].name))
                unmet = [c for c in (substitute(c, b) for c in s.start) if not holds(c, bi)]
                descend = not unmet and not s.primitive
                if descend:  # its next subgoal (a v3.1 skill: its next call's effect)
                    unmet = self.ex.pending(i, b, bi)
                for pre in unmet:
                    if self._on_stack(pre) or (i, bt, pre) in top.tried or pre in self.memo:
                        continue
                    far = 0 if descend else sum(self._unmet_parts(c, bi) for c in unmet)
                    options.append(Option(0 if descend else len(unmet), descend, far,
                                          len(options), i, bt, pre))
                    break
        return options

    def _exclude_chain(self, top: GoalFrame, events) -> bool:
        """A negated goal: push a concept instance whose definition excludes it."""
        for lit in excluders(top.goal, self.concepts):
            if self._on_stack(lit) or lit in self.memo or ("exclude", lit) in top.tried:
                continue
            top.tried.add(("exclude", lit))
            top.work, top.solved = SkillStep(None), True
            events.append(Exclude(literal_text(top.goal), literal_text(lit)))
            self._push(lit, top, events)
            return True
        return False

    def _touches_protected(self, i: int, b: dict) -> bool:
        """Whether a primitive skill's action would act on an object kept in place."""
        protected = self._protected()
        if not protected:
            return False
        for a in self.ex.skills[i].actions:
            arg = a.args[0] if a.args else None
            if isinstance(arg, Var):
                arg = b.get(arg)
            if arg in protected:
                return True
        return False
