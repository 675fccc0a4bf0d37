"""The ``optimal`` instantiation (beyond the paper): the fewest moves.

For every placement of the letter's shape anchored on an existing block (each block in
each cell), count the cells that already hold a block (*in place*). Every empty cell needs a
block put into it (E moves); every *stray*, a block that covers part of a cell without
sitting in it, must be moved off it (S moves); one move can do both, by putting the stray
into an empty cell. So a placement costs ``max(E, S)`` moves. The letter's skills put blocks
only into its own cells, so a stray can only leave by filling an empty cell: placements
with ``S > E``, or whose strays block each other's cells with no order that clears them
(:func:`domains.blocks.geometry.stray_order`), are skipped, and the rest cost ``E = cells -
in_place``. Infeasible placements (see :mod:`domains.blocks.geometry`) are skipped. The best
placement gives the bindings (strays bound to the cells they fill, the other empty cells
to free blocks); of equally short ones, one whose cells can be filled in any order (the
solver picks the order of its subgoals) goes first; a placement whose cells must be filled
in one order (a cell covered by two strays) gives its binding set that order
(:attr:`icarus.bindings.BindingSet.order`), and the solver works on its subgoals in it. The
other placements are the rivals.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from icarus.bindings import BindingSet, Selection, bind_placement, bounded
from icarus.budget import Budget, charge
from icarus.match import PerceptIndex
from icarus.terms import Concept, Var

from .geometry import Placement, Scene, links, shape

MAX_ALTERNATIVES = 50


def placements(
    concept: Concept, initial: Mapping[Var, object], pi: PerceptIndex, tol: float,
    budget: Budget | None = None,
) -> list[Placement]:
    """Every feasible placement anchored on an existing block, fewest moves first. Each
    placement tried costs a row of ``budget`` per cell, and its search for an order of moving
    strays a row per step (see :mod:`icarus.bindings`)."""
    budget = Budget() if budget is None else budget
    cells = shape(concept)
    if cells is None:
        return []
    scene = Scene(pi, tol)
    if len(scene.pos) < len(cells):
        return []
    fixed = {v: o for v, o in initial.items() if v in cells}
    linked = links(concept)
    seen: set[tuple[float, float]] = set()
    out: list[Placement] = []
    for anchor in sorted(scene.pos):
        ax, ay = scene.pos[anchor]
        for _, (cx, cy) in sorted(cells.items(), key=lambda kv: kv[0].name):
            ox, oy = ax - cx * scene.w, ay - cy * scene.w
            key = (round(ox, 4), round(oy, 4))
            if key in seen:
                continue
            seen.add(key)
            charge(budget, len(cells))
            p = scene.evaluate(cells, ox, oy, fixed, strays=linked, budget=budget)
            if p is not None:
                out.append(p)
    out.sort(key=lambda p: (p.moves, p.ordered, _spread(p), p.cells))
    return out


def _spread(p: Placement) -> float:
    return round(max(abs(x) + abs(y) for _, x, y in p.cells), 6)


def select_optimal(
    concept: Concept, initial: dict[Var, object], pi: PerceptIndex, tol: float,
    free_order: Sequence[str], exclude: frozenset = frozenset(), budget: Budget | None = None,
) -> Selection:
    """The fewest-moves placement's bindings, the next placements' as rivals; within
    ``budget``, else the error naming the concept."""
    return bounded(_select_optimal, concept, budget, initial, pi, tol, free_order, exclude)


def _select_optimal(concept, initial, pi, tol, free_order, exclude, budget) -> Selection:
    pls = placements(concept, initial, pi, tol, budget)
    if not pls:
        return Selection(None, (), "no feasible placement of the letter on the table")
    sets: list[BindingSet] = []
    for p in pls[: 1 + MAX_ALTERNATIVES]:
        bs = bind_placement(concept, initial, p, free_order, None, pi)
        if bs is not None and bs.bindings not in exclude:
            sets.append(bs)
    if not sets:
        return Selection(None, (), "not enough free objects to instantiate the goal")
    return Selection(sets[0], tuple(sets[1:]))
