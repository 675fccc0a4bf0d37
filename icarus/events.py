"""What the agent and its problem solver report: one frozen dataclass per kind of event
(:class:`EventKind`), and how a run ends (:class:`EndCause`, set where the failure happens).

Every field is typed and immutable (tuples, :data:`~icarus.jsonform.Pairs` for mappings); an
optional field (default ``None``) is left out of the JSON while ``None``. The JSON form
(``{"kind": ..., field: value, ...}``) and its schema come from :mod:`icarus.jsonform`.
A domain's world may report events of its own (the blocks domain's injected faults:
:mod:`domains.blocks.events`), subclasses of :class:`Event` with a kind of their own; the
experiment layer records them beside these (:mod:`experiments.eventtypes`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import ClassVar

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .bindings import BindingSet
from .jsonform import Pairs, Scalar, leaf, record_json


class EventKind(enum.StrEnum):
    ACTION_SUCCEEDED = "action-succeeded"
    ACTION_FAILED = "action-failed"
    RETRY_LIMIT = "retry-limit"
    LOOP = "loop"
    VARIABLES_AS_CONSTANTS = "variables-as-constants"
    GROUNDED = "grounded"
    LEARNED = "learned"
    IMPASSE = "impasse"
    THINKING = "thinking"
    POPPED = "popped"
    ACHIEVED = "achieved"
    EXCLUDE = "exclude"
    SKILL_CHAIN = "skill-chain"
    PUSH = "push"
    FAILED = "failed"
    SUBGOAL = "subgoal"
    DECOMPOSE = "decompose"
    NO_BINDINGS = "no-bindings"
    BINDINGS = "bindings"
    INSTANTIATE = "instantiate"
    BACKTRACK = "backtrack"
    PROBLEM = "problem"  # the next of the knowledge's create-problems is started

    @property
    def decision(self) -> bool:
        """Whether the event is a problem-solving decision. The outcome of an action and a
        goal coming to hold are not: a cycle in which the problem solver, asked for a path to
        an unmet goal, reported anything else is a *problem-solving cycle*
        (:attr:`icarus.record.CycleRecord.problem_solving`)."""
        return self not in (EventKind.ACTION_SUCCEEDED, EventKind.ACTION_FAILED,
                            EventKind.ACHIEVED, EventKind.PROBLEM)


class EndCause(enum.StrEnum):
    """Why a run ended (``end_cause`` in summary.json), set by the code that ends it."""

    GOAL_ACHIEVED = "goal-achieved"
    UNSATISFIABLE_GOAL = "unsatisfiable-goal"  # no binding set, placement or objects for it
    NO_APPLICABLE_SKILL = "no-applicable-skill"
    ACTION_RETRY_LIMIT = "action-retry-limit"
    MAX_CYCLES = "max-cycles"
    DEPTH_LIMIT = "depth-limit"

    @property
    def end(self) -> str:
        """``success`` | ``failure`` | ``limit``."""
        if self is EndCause.GOAL_ACHIEVED:
            return "success"
        if self in (EndCause.MAX_CYCLES, EndCause.DEPTH_LIMIT):
            return "limit"
        return "failure"


@dataclass(frozen=True, slots=True)
class Failure:
    """Why a goal failed: the text (for people) and the cause (for tables)."""

    text: str
    cause: EndCause

    def within(self, before: str = "", after: str = "") -> Failure:
        """The same failure, explained inside a larger text (the cause is the inner one)."""
        return Failure(f"{before}{self.text}{after}", self.cause)


leaf(BindingSet, {
    "type": "object",
    "properties": {"bindings": {"type": "object",
                                "additionalProperties": {"type": ["string", "number"]}},
                   "satisfied": {"type": "array", "items": {"type": "integer"}},
                   "left_out": {"type": "array", "items": {"type": "integer"}},
                   "anchors": {"type": "array", "items": {"type": "string"}}},
    "required": ["bindings", "satisfied", "left_out", "anchors"],
    "additionalProperties": False,
})


class Event:
    """The common part of every event class below."""

    __slots__ = ()
    KIND: ClassVar[EventKind]

    @property
    def kind(self) -> EventKind:
        return self.KIND

    def to_json(self) -> dict:
        return record_json(self)


_event = dataclass(frozen=True, slots=True)


@_event
class ActionSucceeded(Event):
    KIND = EventKind.ACTION_SUCCEEDED
    action: str


@_event
class ActionFailed(Event):
    KIND = EventKind.ACTION_FAILED
    action: str
    reason: str


@_event
class RetryLimit(Event):
    KIND = EventKind.RETRY_LIMIT
    action: str
    attempts: int


@_event
class Loop(Event):
    KIND = EventKind.LOOP
    skill: str
    times: int
    note: str


@_event
class VariablesAsConstants(Event):
    KIND = EventKind.VARIABLES_AS_CONSTANTS
    goal: str
    note: str


@_event
class Grounded(Event):
    KIND = EventKind.GROUNDED
    goal: str
    grounding: str
    bindings: Pairs[Scalar]  # "?x" -> object
    result: str


@_event
class Problem(Event):
    KIND = EventKind.PROBLEM
    index: int  # 0-based, in the order of create-problems
    goals: str


@_event
class Learned(Event):
    KIND = EventKind.LEARNED
    skill: str


@_event
class Impasse(Event):
    KIND = EventKind.IMPASSE
    goal: str


@_event
class Thinking(Event):
    KIND = EventKind.THINKING
    note: str


@_event
class Popped(Event):
    KIND = EventKind.POPPED
    goal: str
    why: str


@_event
class Achieved(Event):
    KIND = EventKind.ACHIEVED
    goal: str
    depth: int


@_event
class Exclude(Event):
    KIND = EventKind.EXCLUDE
    goal: str
    by: str


@_event
class SkillChain(Event):
    KIND = EventKind.SKILL_CHAIN
    goal: str
    skill: str
    skill_index: int
    alternatives: int
    subgoal: str | None = None  # the skill's start holds: its subgoal without a path
    precondition: str | None = None  # else the unmet start condition pushed


@_event
class Push(Event):
    KIND = EventKind.PUSH
    goal: str
    depth: int


@_event
class Failed(Event):
    KIND = EventKind.FAILED
    goal: str
    reason: str


@_event
class Subgoal(Event):
    KIND = EventKind.SUBGOAL
    goal: str
    subgoal: str  # the one pushed
    achievable_now: bool  # it has an executable path
    candidates: tuple[str, ...]


@_event
class Decompose(Event):
    KIND = EventKind.DECOMPOSE
    goal: str
    variant: str
    subgoals: tuple[str, ...]
    counts: Pairs[int]  # predicate -> subgoals of it
    negated: tuple[str, ...] | None = None  # the clause's negated relations, if any
    clause: int | None = None  # the clause used, when not the first


@_event
class NoBindings(Event):
    KIND = EventKind.NO_BINDINGS
    goal: str
    reason: str


@_event
class Bindings(Event):
    KIND = EventKind.BINDINGS
    goal: str
    chosen: BindingSet
    satisfied: tuple[str, ...]
    satisfied_counts: Pairs[int]
    left_out: tuple[str, ...]
    rivals: tuple[BindingSet, ...]  # the first few
    rival_count: int


@_event
class Instantiate(Event):
    KIND = EventKind.INSTANTIATE
    goal: str
    free_objects: Pairs[Scalar]  # "?x" -> object


@_event
class Backtrack(Event):
    KIND = EventKind.BACKTRACK
    goal: str
    reason: str
    next: BindingSet | str | None = None  # the next binding set, or what is tried next
    next_clause: int | None = None  # or the next clause of the concept


EVENT_TYPES = (ActionSucceeded, ActionFailed, RetryLimit, Loop, VariablesAsConstants, Grounded,
               Learned, Impasse, Thinking, Popped, Achieved, Exclude, SkillChain, Push, Failed,
               Subgoal, Decompose, NoBindings, Bindings, Instantiate, Backtrack)
AnyEvent = (ActionSucceeded | ActionFailed | RetryLimit | Loop | VariablesAsConstants | Grounded
            | Learned | Impasse | Thinking | Popped | Achieved | Exclude | SkillChain | Push
            | Failed | Subgoal | Decompose | NoBindings | Bindings | Instantiate | Backtrack)
