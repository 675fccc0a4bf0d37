"""The shape a letter concept describes, and where it can be put on the table.

A letter concept is built from spatial relations; each fixes the offset between two of its
variables (``next-on-x-axis ?a ?b``: ``a`` one width to +x of ``b``). A *placement* puts
every variable's cell at a point of the table. It is feasible when every cell is on the
table and within the robot's reach (as the worlds' put-downs define them) and no block
covers part of a cell without sitting in it (a block sitting in a cell, within the
tolerance, is *in place*). The ``optimal`` solver also accepts such *strays*: each must move
anyway, so it is moved into one of the empty cells (:func:`stray_order`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from icarus.budget import Budget, charge
from icarus.match import PerceptIndex
from icarus.terms import Concept, Var

from .layout import Reach, Table, off_table, out_of_reach

# relation -> (dx, dy) of its first argument from its second, in block widths
OFFSETS: Mapping[str, tuple[int, int]] = {"next-on-x-axis": (1, 0), "next-on-y-axis": (0, 1)}
MAX_ORDER_STEPS = 2000  # search steps for an order of moving strays (stray_order)
# [m] the room a hand needs beside a block's faces to pick it up: the MuJoCo gripper's
# fingertips reach 25 mm beyond a gripped face with the jaws opened up to 6 mm, and its
# double jaw 23 mm beyond the sides (robot/fingers.py); a free block this close to an empty
# cell of a placement is moved first, before the cell's block boxes it in (Placement.first)
HAND_CLEARANCE = 0.032


@dataclass(frozen=True, slots=True)
class Placement:
    moves: int
    cells: tuple[tuple[Var, float, float], ...]  # variable -> target centre [m]
    in_place: tuple[tuple[Var, str], ...]  # variable -> block already there
    # variable -> stray block moved into its cell, in an order that keeps each cell clear
    movers: tuple[tuple[Var, str], ...] = ()
    ordered: bool = False  # the strays must be moved in the order of ``movers``
    # every empty cell's variable in the order to fill them: the only order that works
    # (ordered), or the one preferred (outward_order), or () when there is none
    fill: tuple[Var, ...] = ()
    # blocks to put in place before the other free ones, nearest first: a free block within
    # HAND_CLEARANCE of an empty cell (filled later, the cell next to it would leave a hand no
    # room to pick it up)
    first: tuple[str, ...] = ()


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

    def near(self, x: float, y: float, k: int = 1):
        """The blocks in the (2k+1)² grid cells around (x, y)'s."""
        gx, gy = round(x / self.w), round(y / self.w)
        for i in range(-k, k + 1):
            for j in range(-k, k + 1):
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
        strays: Mapping[Var, set[Var]] | None = None, budget: Budget | None = None,
        linked: Mapping[Var, set[Var]] | None = None,
    ) -> Placement | None:
        """The placement with origin (ox, oy) [m], or None if infeasible. ``fixed`` binds
        some variables to blocks: another block may not sit in their cells. A block covering
        part of a cell without sitting in it (a *stray*) makes the placement infeasible,
        unless ``strays`` (the shape's :func:`links`) is given: then each stray is bound to an
        empty cell it is moved into (:func:`stray_order`, its steps charged to ``budget``), if
        there is an order that works. Where no order is forced, the placement's ``fill`` is
        :func:`outward_order` over ``strays`` or ``linked`` (the shape's links), a preference
        (``ordered`` false)."""
        fixed = fixed or {}
        in_place: dict[Var, str] = {}
        covers: dict[Var, set[str]] = {}
        targets = []
        for v, (cx, cy) in sorted(cells.items(), key=lambda kv: kv[0].name):
            x, y = ox + cx * self.w, oy + cy * self.w
            if not self.inside(x, y):
                return None
            targets.append((v, round(x, 6), round(y, 6)))
            sitting, partial = self._cell(x, y)
            if partial and strays is None:
                return None  # partly covered by a block that is not in the cell
            if sitting is not None:
                if partial:
                    return None  # a stray over a cell that is already filled
                in_place[v] = sitting
            elif partial:
                covers[v] = partial
            if v in fixed and v in in_place and in_place[v] != fixed[v]:
                return None
        placed = list(in_place.values())
        if len(set(placed)) != len(placed):
            return None
        if any(u != v and n == o for v, o in fixed.items() for u, n in in_place.items()):
            return None
        movers: tuple[tuple[Var, str], ...] = ()
        fill: tuple[Var, ...] = ()
        if covers:
            empty = [v for v, _, _ in targets if v not in in_place]
            movers = stray_order(in_place, empty, covers, strays, fixed, budget=budget,
                                 any_order=True)
            if movers is None:
                steps = fill_order(in_place, empty, covers, strays, fixed, budget=budget)
                if steps is None:
                    return None
                movers = _movers(steps, covers)
                fill = tuple(v for v, _ in steps)
        empty = [(x, y) for v, x, y in targets if v not in in_place]
        ordered = bool(fill)
        linked = strays if strays is not None else linked
        if not fill and linked is not None:  # any order works: one that leaves no slot
            fill = outward_order(cells, set(in_place), linked)  # (strays: the solver's)
        return Placement(
            len(cells) - len(in_place), tuple(targets),
            tuple(sorted(in_place.items(), key=lambda kv: kv[0].name)), movers, ordered, fill,
            self._crowding(empty, set(in_place.values()) | {o for _, o in movers}),
        )

    def _crowding(self, empty: list[tuple[float, float]], placed: set[str]) -> tuple[str, ...]:
        """The blocks other than ``placed`` within HAND_CLEARANCE of one of the ``empty``
        cells (centres [m]), nearest first (then by name)."""
        reach = self.w + HAND_CLEARANCE
        near: dict[str, float] = {}
        for x, y in empty:
            for n in self.near_within(x, y, reach):
                if n not in placed:
                    bx, by = self.pos[n]
                    gap = max(abs(bx - x), abs(by - y)) - self.w
                    if gap < HAND_CLEARANCE:
                        near[n] = min(gap, near.get(n, gap))
        return tuple(sorted(near, key=lambda n: (near[n], n)))

    def near_within(self, x: float, y: float, reach: float):
        """The blocks whose grid cell lies within ``reach`` [m] of (x, y) (a superset of
        those whose centre does)."""
        k = math.ceil(reach / self.w)
        if (2 * k + 1) ** 2 > len(self.pos):  # tiny blocks: fewer blocks than grid cells
            yield from (n for n, (bx, by) in self.pos.items()
                        if abs(bx - x) <= reach + self.w and abs(by - y) <= reach + self.w)
        else:
            yield from self.near(x, y, k)

    def _cell(self, x: float, y: float) -> tuple[str | None, set[str]]:
        """The block sitting in the cell centred at (x, y) (within the tolerance), and the
        blocks covering part of it (by more than the tolerance) without sitting in it."""
        w, tol = self.w, self.tol
        sitting, partial = None, set()
        for n in self.near(x, y):
            bx, by = self.pos[n]
            dx, dy = abs(bx - x), abs(by - y)
            if dx <= tol and dy <= tol:
                sitting = n
            elif dx < w - tol and dy < w - tol:
                partial.add(n)
        return sitting, partial


def links(concept: Concept, offsets: Mapping[str, tuple[int, int]] = OFFSETS) -> dict[Var, set[Var]]:
    """Variable -> the variables it shares a spatial relation with: a block is put down
    next to one it is related to, so a cell can be filled once a linked cell is."""
    out: dict[Var, set[Var]] = {}
    for r in concept.relations:
        if not r.negated and r.pred in offsets and r.arity == 2:
            a, b = r.args
            out.setdefault(a, set()).add(b)
            out.setdefault(b, set()).add(a)
    return out


def outward_order(cells: Mapping[Var, tuple[int, int]], filled: set[Var],
                  linked: Mapping[Var, set[Var]]) -> tuple[Var, ...]:
    """The empty cells' variables in an order to fill them (``()`` if the shape is not
    connected to ``filled``): each next to a filled cell it is ``linked`` to, a cell with a
    filled cell on one side and, on the other, an empty cell of the shape that could be filled
    now first, a cell between two filled cells (a slot exactly one block wide) only when no
    other is left, nor one that shuts a run of empty cells in between two filled ones (the
    run's last cell would be a slot), and otherwise in the order of ``cells`` (the
    clause's). Greedy: a slot it cannot foresee is left to the robot. Any
    order costs the same moves; in MuJoCo a block dropped into a slot as wide as itself
    wedged on its neighbours' edges (H from random layout 6: its middle bar, after both
    columns), and one filled before the cells either side of it needs no such drop."""
    at = {c: v for v, c in cells.items()}
    rank = {v: k for k, v in enumerate(cells)}
    done, out = set(filled), []
    empty = [v for v in cells if v not in done]
    axes = ((1, 0), (0, 1))

    def sides(v: Var):
        i, j = cells[v]
        for di, dj in axes:
            yield at.get((i + di, j + dj)), at.get((i - di, j - dj))

    def slot(v: Var) -> bool:
        return any(a in done and b in done for a, b in sides(v))

    def closes(v: Var) -> int:
        """Runs of empty cells of the shape that filling ``v`` would shut in between two
        filled ones (the last of such a run to be filled is a slot, in any order)."""
        i, j = cells[v]
        n = 0
        for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            k = 1
            while (u := at.get((i + k * di, j + k * dj))) is not None and u not in done:
                k += 1
            n += k > 1 and u is not None
        return n

    def threatened(v: Var, ready: set[Var]) -> bool:
        return any((a in done and b in ready) or (b in done and a in ready)
                   for a, b in sides(v))

    while len(out) < len(empty):
        ready = {v for v in empty if v not in done and linked.get(v, set()) & done}
        if not ready:
            return ()
        v = min(ready, key=lambda u: (slot(u), closes(u), not threatened(u, ready), rank[u]))
        out.append(v)
        done.add(v)
    return tuple(out)


def stray_order(
    in_place: Mapping[Var, str], empty: list[Var], covers: Mapping[Var, set[str]],
    linked: Mapping[Var, set[Var]], fixed: Mapping[Var, object], limit: int = MAX_ORDER_STEPS,
    budget: Budget | None = None, any_order: bool = False,
) -> tuple[tuple[Var, str], ...] | None:
    """The strays' part of :func:`fill_order`: ``((variable, stray), ...)`` in fill order."""
    steps = fill_order(in_place, empty, covers, linked, fixed, limit, budget, any_order)
    return None if steps is None else _movers(steps, covers)


def _movers(steps, covers: Mapping[Var, set[str]]) -> tuple[tuple[Var, str], ...]:
    strays = set().union(*covers.values())
    return tuple((v, c) for v, c in steps if c in strays)


def fill_order(
    in_place: Mapping[Var, str], empty: list[Var], covers: Mapping[Var, set[str]],
    linked: Mapping[Var, set[Var]], fixed: Mapping[Var, object], limit: int = MAX_ORDER_STEPS,
    budget: Budget | None = None, any_order: bool = False,
) -> tuple[tuple[Var, object], ...] | None:
    """Every empty cell in fill order, ``((variable, block or None), ...)`` (None: a free
    block). Each stray (a block covering part of an empty cell) bound to an empty cell it is moved
    into, such that the empty cells can be filled one at a time, each next to a filled cell
    it is ``linked`` to (as the letter's skills put blocks down) and clear when filled (no
    stray but its own block still covers it), or None if there is no such order within
    ``limit`` search steps. A stray must move anyway;
    filling an empty cell is the only move the letter's skills make, so a placement with more
    strays than empty cells, or whose strays block each other's cells, is not built (it would
    need a move that parks a block elsewhere). ``fixed`` strays go to their own variable's
    cell. ``any_order``: every cell is clear as soon as its own block is lifted, so the
    cells can be filled in any order outward (the solver chooses the order of its subgoals).
    Depth-first, in name order; states already refuted are not revisited. Each step costs
    a row of ``budget`` (:class:`~icarus.budget.OverBudget` when it runs out)."""
    strays = sorted(set().union(*covers.values()))
    spare = len(empty) - len(strays)  # cells filled by free blocks, not strays
    owner = {o: v for v, o in fixed.items() if o in strays}
    if spare < 0 or any(v not in empty for v in owner.values()):
        return None
    steps = [0]
    refuted: set[tuple[frozenset, frozenset]] = set()

    def options(v: Var, left: frozenset) -> list[str | None]:
        block = covers.get(v, set()) if any_order else covers.get(v, set()) & left
        if v in fixed:
            cand = [fixed[v]] if fixed[v] in left or fixed[v] not in strays else []
        else:
            cand = [s for s in sorted(left) if owner.get(s, v) == v]
            cand += [None]  # a free block
        return [c for c in cand if block <= ({c} if c in strays else set())]

    def search(left: frozenset, filled: frozenset) -> list | None:
        if len(filled) == len(in_place) + len(empty):
            return []
        if (left, filled) in refuted or steps[0] >= limit:
            return None
        steps[0] += 1
        if budget is not None:
            charge(budget)
        used_free = len(filled) - len(in_place) - (len(strays) - len(left))
        for v in sorted(set(empty) - filled, key=lambda u: u.name):
            if not linked.get(v, set()) & filled:
                continue
            for c in options(v, left):
                if c is None or c not in strays:
                    if used_free >= spare:
                        continue
                    rest = search(left, filled | {v})
                else:
                    rest = search(left - {c}, filled | {v})
                if rest is not None:
                    return [(v, c), *rest]
        refuted.add((left, filled))
        return None

    out = search(frozenset(strays), frozenset(in_place))
    return None if out is None else tuple(out)


def _first(pi: PerceptIndex, ptype: str):
    idx = pi.by_type.get(ptype)
    return pi.attrs[idx[0]] if idx else None
