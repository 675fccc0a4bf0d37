"""The frames of the problem solver's goal stack (:mod:`icarus.solver`), one class per kind.

- :class:`RootFrame`: the task's several top-level goals, worked on one at a time.
- :class:`GoalFrame`: one goal, with what problem solving has tried for it and how it works
  on it now (:attr:`GoalFrame.work`): nothing yet (or again, after that failed), a
  :class:`SkillStep` (skill chaining: the skill instance chained on and the literal pushed
  for it), or a :class:`Decomposition` (concept chaining: a clause of the goal's concept,
  its bindings and its subgoals).
- :class:`Agenda`: subgoals worked on one at a time, what a decomposition and the root share.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .bindings import BindingSet
from .goalmatch import holds
from .goals import goals_text
from .match import BeliefIndex
from .terms import Concept, Literal
from .unparse import literal_text

# a skill-chaining step to learn from: (skill index, its bindings, the literal pushed)
Chain = tuple[int, tuple, Literal]


@dataclass(eq=False)
class Agenda:
    """Subgoals worked on one at a time (each pushed in turn) until all hold."""

    subgoals: list[Literal] = field(default_factory=list)
    failed_sub: set[Literal] = field(default_factory=set)
    # (subgoal, the start conditions of the skills first run for it), in order of achievement
    achieved: list[tuple[Literal, tuple[Literal, ...]]] = field(default_factory=list)
    pushes: dict[Literal, int] = field(default_factory=dict)  # subgoal -> times pushed
    protected: frozenset = frozenset()  # objects kept in place while it is worked on

    def restart(self) -> None:
        """Forget the subgoals' history (new bindings, a new clause, objects unprotected)."""
        self.achieved, self.pushes, self.failed_sub = [], {}, set()


@dataclass(eq=False)
class Decomposition(Agenda):
    """Concept chaining: the goal decomposed with a clause of its concept."""

    concept: Concept | None = None
    binding: BindingSet | None = None
    alternatives: list[BindingSet] = field(default_factory=list)  # rival binding sets
    tried_bindings: set = field(default_factory=set)
    initially_true: list[Literal] = field(default_factory=list)  # subgoals that held at once
    held_at_start: BeliefIndex | None = None  # the beliefs when it was decomposed
    unprotected: bool = False  # its binding retried without keeping objects in place


@dataclass(frozen=True)
class SkillStep:
    """Skill chaining: ``chain`` is the step to learn from (None for a negated goal, whose
    learned head could not be negated, and for a concept that excludes it)."""

    chain: Chain | None = None


@dataclass(eq=False)
class GoalFrame:
    """One goal on the stack."""

    goal: Literal
    depth: int
    work: SkillStep | Decomposition | None = None  # how it is worked on now
    # what problem solving tried: skill-chaining options and exclusions, whether its concept
    # was decomposed, the next clause of the concept, why decomposition found no bindings
    tried: set = field(default_factory=set)
    concept_tried: bool = False
    clause: int = 0
    why: str = ""
    solved: bool = False  # problem solving worked on this frame
    pre: list[Literal] = field(default_factory=list)  # starts of skills first run for it
    # the chaining steps whose pushed literal came true, and the beliefs when each began
    chains: list[Chain] = field(default_factory=list)
    held_at_chain: dict[Chain, BeliefIndex] = field(default_factory=dict)

    @property
    def decomposition(self) -> Decomposition | None:
        return self.work if isinstance(self.work, Decomposition) else None

    @property
    def agenda(self) -> Agenda | None:
        return self.decomposition

    @property
    def chain(self) -> Chain | None:
        return self.work.chain if isinstance(self.work, SkillStep) else None

    def text(self) -> str:
        return literal_text(self.goal)

    def holds(self, bi: BeliefIndex) -> bool:
        return holds(self.goal, bi)


@dataclass(eq=False)
class RootFrame:
    """The task's several goals."""

    agenda: Agenda
    depth: int = 0
    pre: list[Literal] = field(default_factory=list)
    solved: bool = False
    decomposition = None  # (not a field) the root has no bindings of its own

    def text(self) -> str:
        return goals_text(self.agenda.subgoals)

    def holds(self, bi: BeliefIndex) -> bool:
        return all(holds(g, bi) for g in self.agenda.subgoals)


Frame = GoalFrame | RootFrame
