"""The events a recording holds: the core's (:data:`icarus.events.AnyEvent`) and those the
domains' worlds add (the blocks domain's injected faults, :mod:`domains.blocks.events`), and
the cycle record typed with them, for the recorder's channel schemas."""

from __future__ import annotations

from dataclasses import dataclass

from domains.blocks.events import Fault
from icarus.events import AnyEvent
from icarus.record import CycleRecord

RecordedEvent = AnyEvent | Fault


@dataclass(frozen=True, slots=True)
class RecordedCycle(CycleRecord):
    """:class:`icarus.record.CycleRecord` whose events may include the domains' own (the
    same fields in the same order: only the type of ``events`` is wider)."""

    events: tuple[RecordedEvent, ...]
