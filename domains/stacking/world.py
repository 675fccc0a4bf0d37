"""A symbolic blocks-stacking world: towers on a table, a hand that holds one block.

Percepts (one line each, in name order):

- ``(block NAME on SUPPORT)``: SUPPORT is the block it rests on, the table (``table1``) or
  the hand holding it (``hand1``).
- ``(table table1)`` and ``(hand hand1 status S)``, S ``empty`` or the held block's name.

Actions: ``(*pickup A)`` a clear block off the table, ``(*unstack A B)`` a clear block off
block B, ``(*stack A B)`` the held block onto clear block B, ``(*putdown A)`` the held block
onto the table. An action whose conditions do not hold fails with a reason; an unknown
action name raises :class:`icarus.errors.ActionError`. Every action takes one cycle.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from icarus.env import Action, Percept
from icarus.errors import ActionError

from ..stepworld import StepWorld

TABLE = "table1"
HAND = "hand1"
MAX_BLOCKS = 64
CYCLE_TIME = 1.0  # [s] of simulated time per cognitive cycle
_NAME = re.compile(r"[a-z][a-z0-9-]{0,31}")


def parse_stacks(stacks: str | Sequence[Sequence[str]]) -> list[list[str]]:
    """Towers, bottom block first: ``"a c; b"`` (c on a, b alone) or ``[["a", "c"], ["b"]]``.
    Names are lower-case symbols, each used once; at most MAX_BLOCKS blocks."""
    if isinstance(stacks, str):
        towers = [t.replace(",", " ").split() for t in stacks.split(";")]
    elif isinstance(stacks, Sequence):
        towers = [[t] if isinstance(t, str) else list(t) for t in stacks]
    else:
        raise ValueError(f"stacks: expected a string like 'a c; b' or a list of towers, "
                         f"got {type(stacks).__name__}")
    towers = [t for t in towers if t]
    names = [b for t in towers for b in t]
    if not names:
        raise ValueError("stacks: expected at least one block")
    if len(names) > MAX_BLOCKS:
        raise ValueError(f"stacks: at most {MAX_BLOCKS} blocks, got {len(names)}")
    for b in names:
        if not isinstance(b, str) or not _NAME.fullmatch(b) or b in (TABLE, HAND):
            raise ValueError(f"stacks: block name {b!r} is not a lower-case symbol "
                             f"(a-z, 0-9, -; not {TABLE} or {HAND})")
    dup = sorted({b for b in names if names.count(b) > 1})
    if dup:
        raise ValueError(f"stacks: block {dup[0]!r} appears twice")
    return towers


class StackingWorld(StepWorld):
    """Implements :class:`icarus.env.Environment`."""

    def __init__(self, stacks: str | Sequence[Sequence[str]] = "a c; b",
                 cycle_time: float = CYCLE_TIME):
        self.below: dict[str, str] = {}  # block -> what it rests on (block, table or hand)
        for tower in parse_stacks(stacks):
            for i, b in enumerate(tower):
                self.below[b] = tower[i - 1] if i else TABLE
        self.held: str | None = None
        self.moves = 0  # actions that succeeded
        self.cycle_time = float(cycle_time)
        self.actions = {"*pickup": self._pickup, "*unstack": self._unstack,
                        "*stack": self._stack, "*putdown": self._putdown}

    # -- Environment ----------------------------------------------------------------------

    def percepts(self) -> tuple[Percept, ...]:
        out = [Percept("block", b, (("on", self.below[b]),)) for b in sorted(self.below)]
        out.append(Percept("table", TABLE))
        out.append(Percept("hand", HAND, (("status", self.held or "empty"),)))
        return tuple(out)

    def start(self, action: Action) -> None:
        fn = self.actions.get(action.name)
        if fn is None:
            raise ActionError(action.name, tuple(self.actions))
        reason = fn(*action.args) if len(action.args) == _ARITY[action.name] else (
            f"{action.name} takes {_ARITY[action.name]} argument(s), got {len(action.args)}")
        self._finished(action, reason)

    def towers(self) -> list[list[str]]:
        """The towers on the table, bottom first, in name order of their bottom blocks."""
        above = {s: b for b, s in self.below.items()}
        out = []
        for b in sorted(x for x, s in self.below.items() if s == TABLE):
            tower = [b]
            while tower[-1] in above:
                tower.append(above[tower[-1]])
            out.append(tower)
        return out

    # -- actions --------------------------------------------------------------------------

    def _why_not_liftable(self, a) -> str:
        if a not in self.below:
            return f"no block named {a!r}"
        if self.held is not None:
            return f"the hand already holds {self.held}"
        if any(s == a for s in self.below.values()):
            return f"block {a} is not clear"
        return ""

    def _pickup(self, a) -> str:
        why = self._why_not_liftable(a)
        if not why and self.below[a] != TABLE:
            why = f"block {a} is not on the table"
        return why or self._lift(a)

    def _unstack(self, a, b) -> str:
        why = self._why_not_liftable(a)
        if not why and self.below[a] != b:
            why = f"block {a} is not on {b!r}"
        return why or self._lift(a)

    def _lift(self, a) -> str:
        self.below[a], self.held = HAND, a
        return ""

    def _stack(self, a, b) -> str:
        if self.held is None or self.held != a:
            return f"block {a!r} is not held"
        if b not in self.below or b == a:
            return f"no other block named {b!r}"
        if self.below[b] == HAND or any(s == b for s in self.below.values()):
            return f"block {b} is not clear"
        self.below[a], self.held = b, None
        return ""

    def _putdown(self, a) -> str:
        if self.held is None or self.held != a:
            return f"block {a!r} is not held"
        self.below[a], self.held = TABLE, None
        return ""


_ARITY = {"*pickup": 1, "*unstack": 2, "*stack": 2, "*putdown": 1}
