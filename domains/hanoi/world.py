"""A Tower of Hanoi world: disks of sizes 1..n on pegs, one move per cycle.

Percepts, in a stable order (pegs by name, then disks by size):

- ``(peg NAME)``: the pegs ``pega``, ``pegb``, ``pegc``, ... (the disks start on ``pega``).
- ``(disk NAME size S peg P)``: disk ``diskS`` (S = 1 is the smallest) rests on peg P.

Action: ``(*move DISK FROM TO)`` moves the top disk of peg FROM onto peg TO; it fails (with a
reason) unless DISK is on top of FROM and TO is empty or its top disk is larger. An unknown
action name raises :class:`icarus.errors.ActionError`. :attr:`HanoiWorld.moves` counts the
moves that succeeded.
"""

from __future__ import annotations

from icarus.env import Action, Percept
from icarus.errors import ActionError

from ..stepworld import StepWorld

MAX_DISKS = 12
MAX_PEGS = 8


def _count(value, name: str, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ValueError(f"{name}: expected a whole number from {lo} to {hi}, got {value!r}")
    return value


class HanoiWorld(StepWorld):
    """Implements :class:`icarus.env.Environment`. ``disks`` (1..12) start on ``pega``, the
    largest at the bottom; ``pegs`` (3..8) are ``pega``, ``pegb``, ..."""

    def __init__(self, disks: int = 3, pegs: int = 3):
        n = _count(disks, "disks", 1, MAX_DISKS)
        self.pegs = tuple("peg" + chr(ord("a") + i) for i in range(_count(pegs, "pegs", 3, MAX_PEGS)))
        self.stacks: dict[str, list[int]] = {p: [] for p in self.pegs}  # bottom first
        self.stacks[self.pegs[0]] = list(range(n, 0, -1))
        self.moves = 0

    @classmethod
    def action_names(cls) -> tuple[str, ...]:
        return ("*move",)

    # -- Environment ----------------------------------------------------------------------

    def percepts(self) -> tuple[Percept, ...]:
        out = [Percept("peg", p) for p in self.pegs]
        where = {d: p for p, stack in self.stacks.items() for d in stack}
        out += [Percept("disk", f"disk{d}", (("size", d), ("peg", where[d])))
                for d in sorted(where)]
        return tuple(out)

    def start(self, action: Action) -> None:
        if action.name != "*move":
            raise ActionError(action.name, self.action_names())
        reason = self._move(*action.args) if len(action.args) == 3 else (
            f"*move takes 3 arguments (disk from to), got {len(action.args)}")
        self._finished(action, reason)

    def report(self) -> dict:
        """The puzzle's outcome, JSON-native (a run's summary carries it): moves made against
        the optimum 2^n - 1, and where each disk ended (bottom first)."""
        n = sum(len(s) for s in self.stacks.values())
        return {"disks": n, "moves": self.moves, "optimal_moves": 2 ** n - 1,
                "solved": self.solved(self.pegs[-1]),
                "pegs": {p: list(s) for p, s in self.stacks.items()}}

    def solved(self, peg: str = "pegc") -> bool:
        """Every disk on ``peg``."""
        return sum(len(s) for s in self.stacks.values()) == len(self.stacks.get(peg, ()))

    # -- the move -------------------------------------------------------------------------

    def _move(self, disk, src, dst) -> str:
        for peg in (src, dst):
            if peg not in self.stacks:
                return f"no peg named {peg!r}"
        if src == dst:
            return f"{disk} is already on {src}"
        stack = self.stacks[src]
        if not stack or f"disk{stack[-1]}" != disk:
            return f"{disk!r} is not the top disk of {src}"
        target = self.stacks[dst]
        if target and target[-1] < stack[-1]:
            return f"disk{target[-1]} on {dst} is smaller than {disk}"
        target.append(stack.pop())
        return ""
