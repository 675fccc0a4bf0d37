"""The blocks domain's own event: a fault its faulty world injected
(:class:`domains.blocks.faults.FaultyWorld`), typed like the core's events
(:mod:`icarus.events`) and recorded beside them (:mod:`experiments.eventtypes`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

from icarus.events import Event


class FaultKind(enum.StrEnum):
    FAULT = "fault"  # added to a cycle's events by the experiment layer, before it perceives

    @property
    def decision(self) -> bool:
        """Never a problem-solving decision (see :attr:`icarus.events.EventKind.decision`)."""
        return False


@dataclass(frozen=True, slots=True)
class Fault(Event):
    """A fault :class:`domains.blocks.faults.FaultyWorld` injected (its log entry, typed)."""

    KIND = FaultKind.FAULT
    fault: str  # noise | push | slip
    cycle: int
    sim_time: float  # [s]
    std: float | None = None  # [m] noise
    z: bool | None = None  # noise on z too
    skipped: str | None = None  # why nothing was pushed
    block: str | None = None
    from_: tuple[float, ...] | None = field(default=None, metadata={"json": "from"})  # [m]
    to: tuple[float, ...] | None = None  # [m]
    distance: float | None = None  # [m]
    after_move: int | None = None
    move: int | None = None

    @classmethod
    def from_log(cls, entry: dict) -> Fault:
        """From an entry of ``FaultyWorld.injected`` (``{"kind", "cycle", ...}``); a key
        this class does not know is a ValueError (a new fault field needs a field here)."""
        known = {"kind": "fault", "from": "from_", "to": "to"}
        args = {}
        for k, v in entry.items():
            name = known.get(k, k)
            if name not in cls.__dataclass_fields__:
                raise ValueError(f"fault log entry: unknown field {k!r}")
            args[name] = tuple(v) if isinstance(v, list) else v
        return cls(**args)
