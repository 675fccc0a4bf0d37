"""The immutable record of one cognitive cycle: what the recorders consume.

Every part is typed (frozen dataclasses, tuples, enums); :meth:`CycleRecord.to_json` is the
one place it becomes JSON (by the rules of :mod:`icarus.jsonform`, which also give the
recording's JSON Schema of it).
"""

from __future__ import annotations

from dataclasses import dataclass

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .env import Status
from .events import AnyEvent
from .jsonform import Pairs, Scalar, record_json
from .terms import term_text

Percept = tuple[str, str, Pairs[Scalar]]  # (type, name, ((attr, value), ...))


@dataclass(frozen=True, slots=True)
class PathStep:
    """One skill instance of the skill path being executed."""

    skill: str  # the instance's goal, as text
    index: int  # of the skill in the agent's skill list
    bindings: Pairs[Scalar]  # variable ("?x") -> value


@dataclass(frozen=True, slots=True)
class ActionReport:
    """Where the last issued action stands, as the world reported it this cycle."""

    action: str | None  # as an s-expression; None before the first action
    status: Status
    reason: str  # why it failed, or ""


@dataclass(frozen=True, slots=True)
class CycleRecord:
    cycle: int
    sim_time: float  # [s]
    percepts: tuple[Percept, ...]
    beliefs: tuple[str, ...]
    goal_stack: tuple[str, ...]  # bottom (the task's goal) first
    skill_path: tuple[PathStep, ...]  # top skill first
    impasse: str | None
    actions: tuple[str, ...]
    action_status: ActionReport
    events: tuple[AnyEvent, ...]
    learned: tuple[str, ...]
    moves: int
    # A problem-solving cycle: asked for a path to an unmet goal, the problem solver made a
    # decision (an event whose kind is a decision: icarus.events.EventKind.decision). The one
    # definition: the agent's count (summary.json), the MCAP, the .rrd and analysis read it.
    problem_solving: bool
    done: bool
    success: bool | None
    failure_reason: str

    def to_json(self) -> dict:
        return record_json(self)


class BeliefTexts:
    """The beliefs of a cycle as text, sorted (:attr:`CycleRecord.beliefs`), kept from one
    cycle to the next: the last tuple when the beliefs are the same index (nothing changed),
    else each belief formatted only if it did not hold last cycle (a belief's text depends on
    its values' types too: 1, 1.0 and t differ)."""

    def __init__(self):
        self._of = None  # the BeliefIndex the texts are of
        self._texts: dict = {}  # belief key -> text
        self._all: tuple[str, ...] = ()

    def __call__(self, bi) -> tuple[str, ...]:
        if bi is self._of:
            return self._all
        old, new = self._texts, {}
        for x in bi.sorted_items():
            args = x[1]
            key = x if all(a.__class__ is str for a in args) else (x, tuple(map(type, args)))
            text = old.get(key)
            new[key] = belief_text(*x) if text is None else text
        self._of, self._texts, self._all = bi, new, tuple(new.values())
        return self._all


def belief_text(pred: str, args: tuple) -> str:
    return "(" + " ".join([pred, *(term_text(a) for a in args)]) + ")"
