"""Block layouts on the table: validation and generators (pure, seeded).

Units: metres, world frame, z up. A layout lists block centres (x, y) on the table top;
z follows from the table height and the block width.
"""

from __future__ import annotations

import math
import random
import re
from dataclasses import dataclass, field

from icarus.errors import IcarusError
from icarus.terms import Var


class LayoutError(IcarusError):
    """A layout is invalid: names the block and what is wrong."""


@dataclass(frozen=True, slots=True)
class Table:
    xmin: float = -0.6  # [m]
    xmax: float = 0.6  # [m]
    ymin: float = -0.3  # [m]
    ymax: float = 0.3  # [m]
    height: float = 0.75  # [m] of the top surface


@dataclass(frozen=True, slots=True)
class Reach:
    """Where the robot can put a block centre down [m]. Defaults to the whole table top."""

    xmin: float = -0.6
    xmax: float = 0.6
    ymin: float = -0.3
    ymax: float = 0.3


@dataclass(frozen=True, slots=True)
class BlockSpec:
    name: str
    x: float  # [m]
    y: float  # [m]


@dataclass(frozen=True, slots=True)
class Layout:
    name: str
    blocks: tuple[BlockSpec, ...]
    table: Table = field(default_factory=Table)
    reach: Reach = field(default_factory=Reach)
    block_width: float = 0.05  # [m]
    grippers: tuple[str, ...] = ("g-right",)

    def block_z(self) -> float:
        return self.table.height + self.block_width / 2


_NAME = re.compile(r"[a-z][a-z0-9_-]*")

# -- where a block may be: the one definition every part uses --------------------------------
# [m] a block centre may lie this far beyond the table top inset by half a block (the block
# overhangs the edge by at most this; its centre stays over the top). The layout validator,
# both worlds' put-downs and the solvers' placements use it, so what a solver plans can be put
# down; it equals the default test tolerance, so the knowledge's spot tests agree with it.
TABLE_SLACK = 0.005
# [m] further, for a block already resting on the table to count as on it (a grasp): a
# put-down may leave a block up to 3 mm from its target (robot.actions.PLACE_TOL) and contact
# may nudge it, so a block that was accepted or put down can always be picked up again
REST_SLACK = 0.005
EPS = 1e-9  # [m] rounding


def off_table(table, width: float, x: float, y: float, slack: float = TABLE_SLACK) -> str:
    """``""`` if a block of ``width`` with its centre at (x, y) is on ``table`` (anything with
    ``xmin xmax ymin ymax``), else why not: the ranges its centre must lie in."""
    h, e = width / 2, slack + EPS
    if table.xmin + h - e <= x <= table.xmax - h + e and table.ymin + h - e <= y <= table.ymax - h + e:
        return ""
    return (f"off the table (centres must lie in x [{table.xmin + h - slack:.6g}, "
            f"{table.xmax - h + slack:.6g}], y [{table.ymin + h - slack:.6g}, "
            f"{table.ymax - h + slack:.6g}])")


def out_of_reach(reach, x: float, y: float, slack: float = TABLE_SLACK) -> str:
    """``""`` if (x, y) is within ``reach`` (anything with ``xmin xmax ymin ymax``), else why."""
    e = slack + EPS
    if reach.xmin - e <= x <= reach.xmax + e and reach.ymin - e <= y <= reach.ymax + e:
        return ""
    return f"out of reach (x [{reach.xmin}, {reach.xmax}], y [{reach.ymin}, {reach.ymax}])"


def validate(layout: Layout, source: str = "layout") -> Layout:
    """Raise :class:`LayoutError` naming the block if one is off the table or overlaps."""
    w = layout.block_width
    t = layout.table
    if not (w > 0):
        raise LayoutError(f"{source}: block_width must be > 0, got {w}")
    if not (t.xmin < t.xmax and t.ymin < t.ymax):
        raise LayoutError(f"{source}: table extents are empty: {t}")
    seen: dict[str, BlockSpec] = {}
    for b in layout.blocks:
        if not isinstance(b.name, str) or not _NAME.fullmatch(b.name):
            raise LayoutError(
                f"{source}: block name {b.name!r} is not a lower-case symbol "
                "(letters, digits, '-' or '_', starting with a letter)"
            )
        if b.name in seen:
            raise LayoutError(f"{source}: block {b.name}: name used twice")
        for v, what in ((b.x, "x"), (b.y, "y")):
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise LayoutError(f"{source}: block {b.name}: {what} must be a number, got {v!r}")
        why = off_table(t, w, b.x, b.y)
        if why:
            raise LayoutError(f"{source}: block {b.name} at ({b.x}, {b.y}) is {why}")
        for o in seen.values():
            if abs(o.x - b.x) < w - 1e-6 and abs(o.y - b.y) < w - 1e-6:
                raise LayoutError(
                    f"{source}: block {b.name} at ({b.x}, {b.y}) overlaps block {o.name} "
                    f"at ({o.x}, {o.y}); centres must be at least {w} m apart in x or y"
                )
        seen[b.name] = b
    return layout


def check_goal_blocks(layout: Layout, goal, concepts, source: str = "layout",
                      goal_text: str | None = None, block_type: str = "block") -> None:
    """Before a run: the layout has every block the goal names and at least as many blocks
    as the goal needs: its distinct block arguments (variables or names), and no fewer
    than the clause's ``(block ...)`` percept patterns (two patterns never match one
    percept). A goal argument is a block where the clause binds its head variable by a
    ``(block ?v ...)`` percept; of several clauses (a disjunction) the one needing fewest
    blocks counts."""
    shown = goal_text or f"({goal.pred} ...)"
    names = {b.name for b in layout.blocks}
    need = None
    for c in concepts:
        if c.head.pred != goal.pred or c.head.arity != goal.arity:
            continue
        typed = {p.name for p in c.percepts if isinstance(p.name, Var) and p.type == block_type}
        args = [g for h, g in zip(c.head.args, goal.args, strict=True) if h in typed]
        for g in args:
            if isinstance(g, str) and g not in names:
                raise LayoutError(
                    f"{source}: goal {shown} names block {g}, which the layout does not have "
                    f"(its blocks: {', '.join(sorted(names)) or 'none'})"
                )
        n = max(len(set(args)), sum(p.type == block_type for p in c.percepts))
        need = n if need is None else min(need, n)
    if need is not None and need > len(layout.blocks):
        raise LayoutError(
            f"{source}: {len(layout.blocks)} block(s), but goal {shown} needs {need} distinct "
            f"blocks ({need - len(layout.blocks)} missing)"
        )


def from_mapping(data: dict, source: str = "layout") -> Layout:
    """Build and validate a layout from plain data (a resolved Hydra config, a dict)."""
    try:
        name = str(data.get("name", source))
        w = float(data.get("block_width", 0.05))
        table = Table(**dict(data.get("table") or {}))
        reach_d = dict(data.get("reach") or {})
        reach = Reach(**reach_d) if reach_d else Reach(table.xmin, table.xmax, table.ymin, table.ymax)
        grippers = tuple(str(g) for g in (data.get("grippers") or ("g-right",)))
        gen = data.get("generator")
        if gen:
            gen = dict(gen)
            kind = gen.pop("kind")
            if kind not in GENERATORS:
                raise LayoutError(
                    f"{source}: unknown generator {kind!r}; known: {', '.join(sorted(GENERATORS))}"
                )
            try:
                specs = GENERATORS[kind](table=table, width=w, **gen)
            except LayoutError as exc:
                raise LayoutError(f"{source}: {exc}") from None
        else:
            specs = []
            for i, b in enumerate(data.get("blocks") or ()):
                if not isinstance(b, dict) or not {"x", "y"} <= set(b):
                    raise LayoutError(
                        f"{source}: blocks[{i}] must be a mapping with x and y (and a name), "
                        f"got {b!r}"
                    )
                bname = str(b.get("name", f"b{i + 1}")).lower()  # symbols fold case
                specs.append(BlockSpec(bname, b["x"], b["y"]))
    except TypeError as exc:
        raise LayoutError(f"{source}: {exc}") from None
    return validate(Layout(name, tuple(specs), table, reach, w, grippers), source)


def scattered(table: Table, width: float, count: int = 7, spacing: float = 0.15) -> list[BlockSpec]:
    """Blocks on a grid with gaps wider than a block, so no relation holds between them."""
    if count < 0:
        raise LayoutError(f"scattered: count must be >= 0, got {count}")
    xs = _grid(table.xmin + width, table.xmax - width, spacing)
    ys = _grid(table.ymin + width, table.ymax - width, spacing)
    cells = [(x, y) for y in ys for x in xs]
    if count > len(cells):
        raise LayoutError(f"scattered: {count} blocks do not fit with spacing {spacing} m")
    return [BlockSpec(f"b{i + 1}", x, y) for i, (x, y) in enumerate(cells[:count])]


def random_layout(
    table: Table, width: float, count: int = 7, seed: int = 0, resolution: float = 0.01
) -> list[BlockSpec]:
    """``count`` blocks drawn with a seeded generator on a ``resolution`` grid, no overlaps."""
    rng = random.Random(seed)
    specs: list[BlockSpec] = []
    lo_x, hi_x = table.xmin + width / 2, table.xmax - width / 2
    lo_y, hi_y = table.ymin + width / 2, table.ymax - width / 2
    nx = int((hi_x - lo_x) / resolution)
    ny = int((hi_y - lo_y) / resolution)
    fit = int((table.xmax - table.xmin) / width + 1e-9) * int((table.ymax - table.ymin) / width + 1e-9)
    if count > fit // 2:  # random placement jams long before a perfect packing
        raise LayoutError(
            f"random: {count} blocks of {width} m do not fit at random on the table "
            f"(at most {fit // 2}: half of the {fit} a perfect packing holds)"
        )
    tries = 0
    while len(specs) < count:
        tries += 1
        if tries > 1000 * max(count, 1):
            raise LayoutError(f"random: could not place {count} blocks without overlap "
                              f"(seed {seed}, {tries - 1} draws)")
        x = round(lo_x + rng.randint(0, nx) * resolution, 6)
        y = round(lo_y + rng.randint(0, ny) * resolution, 6)
        if all(abs(s.x - x) >= width + 1e-9 or abs(s.y - y) >= width + 1e-9 for s in specs):
            specs.append(BlockSpec(f"b{len(specs) + 1}", x, y))
    return specs


def _grid(lo: float, hi: float, step: float) -> list[float]:
    n = int((hi - lo) / step + 1e-9) + 1
    return [round(lo + i * step, 6) for i in range(n)]


GENERATORS = {"scattered": scattered, "random": random_layout}
