"""The shape a letter concept describes, and where it can be put on the table.

A letter concept is built from spatial relations; each fixes the offset between two of its
variables (``next-on-x-axis ?a ?b``: ``a`` one width to +x of ``b``). A *placement* puts
every variable's cell at a point of the table. It is feasible when every cell is on the
table and within the robot's reach (as the worlds' put-downs define them) and no block
covers part of a cell without sitting in it (a block sitting in a cell, within the
tolerance, is *in place*).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from domains.blocks.layout import Reach, Table, off_table, out_of_reach

from .match import PerceptIndex
from .terms import Concept, Var

# relation -> (dx, dy) of its first argument from its second, in block widths
OFFSETS: Mapping[str, tuple[int, int]] = {"next-on-x-axis": (1, 0), "next-on-y-axis": (0, 1)}


@dataclass(frozen=True, slots=True)
class Placement:
    moves: int
    cells: tuple[tuple[Var, float, float], ...]  # variable -> target centre [m]
    in_place: tuple[tuple[Var, str], ...]  # variable -> block already there


def shape(concept: Concept, offsets: Mapping[str, tuple[int, int]] = OFFSETS):
    """Variable -> integer cell, or None if the relations are not one rigid shape."""
    rels = [r for r in concept.relations if not r.negated]
    if not rels or any(r.pred not in offsets or r.arity != 2 for r in rels):
        return None
    if any(not isinstance(a, Var) for r in rels for a in r.args):
        return None
    cells: dict[Var, tuple[int, int]] = {rels[0].args[1]: (0, 0)}
    changed = True
    while changed:
        changed = False
        for r in rels:
            a, b = r.args
            dx, dy = offsets[r.pred]
            if b in cells and a not in cells:
                cells[a] = (cells[b][0] + dx, cells[b][1] + dy)
                changed = True
            elif a in cells and b not in cells:
                cells[b] = (cells[a][0] - dx, cells[a][1] - dy)
                changed = True
    for r in rels:
        a, b = r.args
        if a not in cells or b not in cells:
            return None  # not connected
        dx, dy = offsets[r.pred]
        if (cells[a][0] - cells[b][0], cells[a][1] - cells[b][1]) != (dx, dy):
            return None
    if len(set(cells.values())) != len(cells):
        return None
    return cells


class Scene:
    """Blocks, table and reach of one cycle, with a grid hash for cell look-ups."""

    def __init__(self, pi: PerceptIndex, tol: float):
        self.tol = tol
        self.pos: dict[str, tuple[float, float]] = {}
        w = 0.05
        for i in pi.by_type.get("block", ()):
            a = pi.attrs[i]
            self.pos[pi.percepts[i].name] = (float(a["x"]), float(a["y"]))
            w = float(a.get("width", w))
        self.w = w
        t, r = _first(pi, "table"), _first(pi, "robot")
        keys = ("xmin", "xmax", "ymin", "ymax")
        self.table = Table(*(float(t[k]) for k in keys)) if t is not None else None
        self.reach = (Reach(*(float(r[f"reach-{k}"]) for k in keys))
                      if r is not None and "reach-xmin" in r else None)
        self.grid: dict[tuple[int, int], list[str]] = {}
        for n, (x, y) in sorted(self.pos.items()):
            self.grid.setdefault((round(x / w), round(y / w)), []).append(n)

    def near(self, x: float, y: float):
        gx, gy = round(x / self.w), round(y / self.w)
        for i in (-1, 0, 1):
            for j in (-1, 0, 1):
                yield from self.grid.get((gx + i, gy + j), ())

    def inside(self, x: float, y: float) -> bool:
        """A block can be put down at (x, y): on the table, in reach, as both worlds'
        put-downs decide (domains.blocks.layout.off_table, out_of_reach)."""
        if self.table is not None and off_table(self.table, self.w, x, y):
            return False
        return self.reach is None or not out_of_reach(self.reach, x, y)

    def evaluate(
        self, cells: Mapping[Var, tuple[int, int]], ox: float, oy: float,
        fixed: Mapping[Var, object] | None = None,
    ) -> Placement | None:
        """The placement with origin (ox, oy) [m], or None if infeasible. ``fixed`` binds
        some variables to blocks: another block may not sit in their cells."""
        fixed = fixed or {}
        w, tol = self.w, self.tol
        in_place: dict[Var, str] = {}
        targets = []
        for v, (cx, cy) in sorted(cells.items(), key=lambda kv: kv[0].name):
            x, y = ox + cx * w, oy + cy * w
            if not self.inside(x, y):
                return None
            targets.append((v, round(x, 6), round(y, 6)))
            for n in self.near(x, y):
                bx, by = self.pos[n]
                dx, dy = abs(bx - x), abs(by - y)
                if dx <= tol and dy <= tol:
                    in_place[v] = n
                elif dx < w - tol and dy < w - tol:
                    return None  # partly covered by a block that is not in the cell
            if v in fixed and v in in_place and in_place[v] != fixed[v]:
                return None
        placed = list(in_place.values())
        if len(set(placed)) != len(placed):
            return None
        for v, o in fixed.items():
            if any(u != v and n == o for u, n in in_place.items()):
                return None
        return Placement(
            len(cells) - len(in_place), tuple(targets),
            tuple(sorted(in_place.items(), key=lambda kv: kv[0].name)),
        )


def _first(pi: PerceptIndex, ptype: str):
    idx = pi.by_type.get(ptype)
    return pi.attrs[idx[0]] if idx else None
