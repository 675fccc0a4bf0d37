"""A kinematic blocks world: exact, instant moves, no physics.

Implements :class:`icarus.env.Environment` with the percept vocabulary of the MuJoCo
world (see :mod:`icarus.env`). ``*grasp`` lifts a block off the table into the gripper;
``*release`` puts the held block down with its centre at (x, y) on the table top. A put-down
off the table, out of reach (as :func:`domains.blocks.layout.off_table` and ``out_of_reach`` define
them), or onto another block fails with a reason.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from icarus.env import Action, Percept
from icarus.errors import ActionError

from ..stepworld import StepWorld
from .layout import REST_SLACK, TABLE_SLACK, Layout, off_table, out_of_reach, validate

CARRY_HEIGHT = 0.20  # [m] above the table top, where a held block is
CYCLE_TIME = 0.1  # [s] of simulated time per cognitive cycle
# [m] a put-down overlapping a neighbour by less ends up touching it: a target computed from
# percepts within the default 5 mm tolerance (noisy perception) is corrected as the block is
# lowered against its neighbour, as in the MuJoCo world (robot/actions.py _beside)
OCCUPIED_SLACK = 0.005


class KinematicWorld(StepWorld):
    def __init__(self, layout: Layout, cycle_time: float = CYCLE_TIME):
        validate(layout, layout.name)
        self.layout = layout
        self.w = layout.block_width
        self.z0 = layout.block_z()
        self.blocks: dict[str, tuple[float, float, float]] = {
            b.name: (float(b.x), float(b.y), self.z0) for b in layout.blocks
        }
        self.grippers: dict[str, str | None] = {g: None for g in layout.grippers}
        self.cycle_time = cycle_time
        self.on_tick: Callable | None = None
        self.actions: dict[str, Callable[[tuple], str]] = {
            name: getattr(self, method) for name, method in self.ACTIONS.items()
        }

    ACTIONS = {"*grasp": "_grasp", "*release": "_release"}  # action name -> method

    @classmethod
    def action_names(cls) -> tuple[str, ...]:
        """The actions this world accepts, known without building one (checked against the
        knowledge before a run: icarus.execute.check_actions)."""
        return tuple(cls.ACTIONS)

    # -- Environment ----------------------------------------------------------------------

    def percepts(self) -> tuple[Percept, ...]:
        out = []
        for name in sorted(self.blocks):
            x, y, z = self.blocks[name]
            out.append(Percept("block", name, (
                ("x", round(x, 6)), ("y", round(y, 6)), ("z", round(z, 6)),
                ("width", self.w), ("shape", "cube"))))
        for g in sorted(self.grippers):
            out.append(Percept("gripper", g, (("status", self.grippers[g] or "empty"),)))
        t, r = self.layout.table, self.layout.reach
        out.append(Percept("table", "t1", (
            ("xmin", t.xmin), ("xmax", t.xmax), ("ymin", t.ymin), ("ymax", t.ymax),
            ("height", t.height))))
        out.append(Percept("robot", "mahru", (
            ("reach-xmin", r.xmin), ("reach-xmax", r.xmax),
            ("reach-ymin", r.ymin), ("reach-ymax", r.ymax))))
        return tuple(out)

    def start(self, action: Action) -> None:
        fn = self.actions.get(action.name)
        if fn is None:
            raise ActionError(action.name, tuple(self.actions))
        self._finished(action, fn(action.args))

    def block_positions(self) -> dict[str, tuple[float, float, float]]:
        return dict(sorted(self.blocks.items()))

    # -- faults (domains.blocks.faults) ------------------------------------------------

    def displace_block(self, name: str, x: float, y: float) -> None:
        """Put block ``name`` (on the table, not held) down at (x, y): a push."""
        self.blocks[name] = (float(x), float(y), self.z0)

    def drop_held(self, x: float, y: float) -> tuple[float, float] | None:
        """The held block falls out of the gripper onto the table at (x, y): a slip.
        Returns where it landed (None if nothing was held)."""
        for g, b in self.grippers.items():
            if b is not None:
                self.grippers[g] = None
                self.blocks[b] = (float(x), float(y), self.z0)
                return float(x), float(y)
        return None

    # -- actions --------------------------------------------------------------------------

    def _grasp(self, args: tuple) -> str:
        if len(args) < 2:
            return f"*grasp needs (block gripper [shape]), got {args!r}"
        block, gripper = args[0], args[1]
        if block not in self.blocks:
            return f"no block named {block!r}"
        if gripper not in self.grippers:
            return f"no gripper named {gripper!r}"
        if self.grippers[gripper] is not None:
            return f"gripper {gripper} already holds {self.grippers[gripper]}"
        x, y, z = self.blocks[block]
        if abs(z - self.z0) > 1e-6:
            return f"block {block} is not on the table"
        why = self._unplaceable(x, y, TABLE_SLACK + REST_SLACK)  # a block at rest: see REST_SLACK
        if why:
            return f"block {block} at {why}"
        self.grippers[gripper] = block
        self.blocks[block] = (x, y, self.z0 + CARRY_HEIGHT)
        return ""

    def _release(self, args: tuple) -> str:
        if len(args) < 3:
            return f"*release needs (block x y [z] [place-type]), got {args!r}"
        block, x, y = args[0], args[1], args[2]
        holder = next((g for g, b in self.grippers.items() if b == block), None)
        if holder is None:
            return f"block {block!r} is not held"
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (x, y)):
            return f"*release position must be numbers, got ({x!r}, {y!r})"
        w = self.w
        why = self._unplaceable(x, y)
        if why:
            return why
        x, y = float(x), float(y)
        for other, (ox, oy, oz) in self.blocks.items():
            if other != block and abs(oz - self.z0) < 1e-6:
                over_x, over_y = w - abs(ox - x), w - abs(oy - y)
                if over_x > 1e-6 and over_y > 1e-6:
                    if min(over_x, over_y) > OCCUPIED_SLACK:
                        return f"({x:.3f}, {y:.3f}) is occupied by block {other}"
                    # a target a hair into a neighbour (from noisy percepts): the block comes
                    # to rest against it, as in the MuJoCo world (robot/actions.py _beside,
                    # which also keeps clear of the corners of a neighbour turned on the
                    # table; blocks here never turn)
                    if over_x < over_y:
                        x += math.copysign(over_x, x - ox)
                    else:
                        y += math.copysign(over_y, y - oy)
        for other, (ox, oy, oz) in self.blocks.items():  # the corrected spot must be clear
            if other != block and abs(oz - self.z0) < 1e-6:
                if w - abs(ox - x) > 1e-6 and w - abs(oy - y) > 1e-6:
                    return f"({x:.3f}, {y:.3f}) is occupied by block {other}"
        why = self._unplaceable(x, y)  # ... and still on the table, in reach
        if why:
            return why
        self.grippers[holder] = None
        self.blocks[block] = (x, y, self.z0)
        return ""

    def _unplaceable(self, x: float, y: float, slack: float = TABLE_SLACK) -> str:
        """Why a block centre at (x, y) is not on the table in reach (domains.blocks.layout), or ''."""
        why = off_table(self.layout.table, self.w, x, y, slack) or out_of_reach(
            self.layout.reach, x, y, slack)
        return f"({x:.3f}, {y:.3f}) is {why}" if why else ""
