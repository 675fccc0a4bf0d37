"""The contract between the cognitive core and a world: percepts out, actions in.

The core depends on nothing outside the standard library here. A world (the kinematic
blocks world in :mod:`domains.blocks.world`, the MuJoCo humanoid in ``robot/``) implements
:class:`Environment`; test fakes need no inheritance.

Percept vocabulary shared by every world (units: metres):

- ``(block NAME x X y Y z Z width W shape cube)``: a block's centre and edge length.
- ``(gripper NAME status S)``: ``S`` is ``empty`` or the name of the held block.
- ``(table NAME xmin . xmax . ymin . ymax . height .)``: the table top extents.
- ``(robot NAME reach-xmin . reach-xmax . reach-ymin . reach-ymax .)``: where the robot
  can put a block centre down.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Protocol, runtime_checkable

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

Value = float | str | None


@dataclass(frozen=True, slots=True)
class Percept:
    """One perceived object: its type, its name and its attributes (name -> value)."""

    type: str
    name: str
    attrs: tuple[tuple[str, Value], ...] = ()

    def get(self, attr: str, default: Value = None) -> Value:
        for key, value in self.attrs:
            if key == attr:
                return value
        return default

    def to_sexpr(self) -> str:
        parts = [self.type, self.name]
        for key, value in self.attrs:
            parts.append(key)
            parts.append(_fmt(value))
        return "(" + " ".join(parts) + ")"

    def to_json(self) -> list:
        return [self.type, self.name, [[k, v] for k, v in self.attrs]]


def _fmt(value: Value) -> str:
    if value is None:
        return "nil"
    if isinstance(value, float):
        return repr(round(value, 6))
    return str(value)


@dataclass(frozen=True, slots=True)
class Action:
    """A primitive action issued by a skill: ``(*grasp b3 g-right cube)``."""

    name: str  # with its leading star, lower case
    args: tuple[Value, ...] = ()

    def to_sexpr(self) -> str:
        return "(" + " ".join([self.name, *(_fmt(a) for a in self.args)]) + ")"

    def to_json(self) -> list:
        return [self.name, list(self.args)]


class Status(StrEnum):
    IDLE = "idle"  # no action issued yet
    ONGOING = "ongoing"
    SUCCEEDED = "succeeded"
    FAILED = "failed"


@dataclass(frozen=True, slots=True)
class ActionStatus:
    """Where the last issued action stands; ``reason`` says why it failed."""

    action: Action | None
    status: Status
    reason: str = ""


@runtime_checkable
class Environment(Protocol):
    """What the agent needs of a world. Time advances only in :meth:`advance`.

    Optionally, a world class declares the actions it accepts without being built: a
    classmethod ``action_names() -> tuple[str, ...]`` (both shipped worlds have one), so
    :func:`icarus.execute.check_actions` refuses knowledge that issues any other before a run.
    """

    def percepts(self) -> tuple[Percept, ...]:
        """The current percepts, in a stable order."""
        ...

    def start(self, action: Action) -> None:
        """Begin an action. Unknown actions or bad arguments give a FAILED status, not an
        exception (an unknown action *name* raises :class:`icarus.errors.ActionError`)."""
        ...

    def status(self) -> ActionStatus:
        """The status of the last started action."""
        ...

    def advance(self) -> None:
        """Run the world for one cognitive cycle's worth of time (N control ticks)."""
        ...

    @property
    def sim_time(self) -> float:
        """Simulated time [s] since the episode began."""
        ...
