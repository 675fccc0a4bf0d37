"""Room for a hand: a free block beside an empty cell of the letter is put in place before the
other free blocks (``domains.blocks.geometry.Placement.first``), so that no cell next to it
is filled while it still has to be picked up. In the kinematic world any order costs the same
moves; in MuJoCo with robot collisions on, a block boxed in by the letter built around it
leaves no hand yaw whose fingertips clear its neighbours (F from random layout 7: b8, next to
the stem's cells, was moved last, and every grasp of it stopped on a stem block)."""

from __future__ import annotations

import pytest

from domains.blocks.geometry import HAND_CLEARANCE
from domains.blocks.optimal import placements
from domains.blocks.world import KinematicWorld
from experiments import letter_episode as le
from icarus.match import PerceptIndex
from tests.core_helpers import blocks, knowledge

W, TOL = 0.05, 0.005


def _gap(p, q) -> float:
    """Between the faces of two cubes centred at p and q [m] (largest axis; < 0: overlap)."""
    return max(abs(p[0] - q[0]), abs(p[1] - q[1])) - W


def test_a_free_block_beside_an_empty_cell_comes_first():
    """The T of the paper with its bar's first block in place: a spare block 1 cm off the
    stem's side is named first, one 2 cm below the stem's foot next, the far ones not."""
    lay = blocks((0.0, 0.0), (0.4, 0.2), (0.11, -0.15), (-0.4, 0.2), (0.05, -0.27),
                 (-0.4, -0.2), (0.4, -0.2), (0.3, 0.0))
    concept = next(c for c in knowledge().concepts if c.head.pred == "letter-t"
                   and len(c.percepts) == 7)
    pi = PerceptIndex(KinematicWorld(lay).percepts())
    ps = placements(concept, {}, pi, TOL)
    assert ps
    for p in ps:
        cells = {v: (x, y) for v, x, y in p.cells}
        taken = {o for _, o in p.in_place} | {o for _, o in p.movers}
        empty = [cells[v] for v in cells if v not in dict(p.in_place)]
        pos = {b.name: (b.x, b.y) for b in lay.blocks}
        want = sorted((min(_gap(pos[n], c) for c in empty), n) for n in pos
                      if n not in taken and min(_gap(pos[n], c) for c in empty) < HAND_CLEARANCE)
        assert list(p.first) == [n for _, n in want]


def _episode(letter: str, seed: int):
    k = le.knowledge()
    concept = le.letter_concept(k, letter)
    lay = le.random_layout(len(concept.percepts), seed)
    moved: list[tuple[str, tuple[float, float]]] = []

    def hook(env, agent):
        start = env.start

        def recorded(action):
            if action.name == "*release":
                moved.append((str(action.args[0]), (float(action.args[1]),
                                                    float(action.args[2]))))
            start(action)
        env.start = recorded

    ep = le.run(letter, lay, "kinematic", on_world=hook)
    return ep, {b.name: (b.x, b.y) for b in lay.blocks}, moved


@pytest.mark.parametrize("letter", ["t", "f", "e", "h"])
def test_blocks_beside_the_letter_move_before_the_other_free_blocks(letter):
    """Over ten random layouts: every block that started within HAND_CLEARANCE of a cell
    another block was moved into is moved before every block that started further from
    them (strays, which cover part of a cell, aside), and no such cell is filled while a
    block beside it still waits to be moved; the move counts stay the kinematic optimum
    of the extended solver (one per empty cell)."""
    checked = 0
    for seed in range(10):
        ep, start, moved = _episode(letter, seed)
        assert ep.success, (letter, seed, ep.failure_reason)
        assert ep.moves == len(moved) == len({b for b, _ in moved})
        targets = [xy for _, xy in moved]

        near = {b: min(_gap(start[b], t) for t in targets) for b, _ in moved}
        free = [b for b, _ in moved if near[b] >= -TOL]
        crowded = [b for b in free if near[b] < HAND_CLEARANCE]
        order = [b for b, _ in moved if b in free]
        assert order[:len(crowded)] == sorted(crowded, key=order.index), (letter, seed, order)
        for i, (b, _) in enumerate(moved):
            if b in crowded:
                before = targets[:i]
                assert all(_gap(start[b], t) >= HAND_CLEARANCE for t in before), (letter, seed, b)
                checked += 1
    assert checked  # the layouts do put blocks beside the letters


def _slots(cells, filled, order):
    """The cells of ``order`` filled with both cells either side of them (along x or y)
    already filled: slots exactly one block wide."""
    at = {c: v for v, c in cells.items()}
    done, out = set(filled), []
    for v in order:
        i, j = cells[v]
        if any(at.get((i + a, j + b)) in done and at.get((i - a, j - b)) in done
               for a, b in ((1, 0), (0, 1))):
            out.append(v)
        done.add(v)
    return out


def test_the_fill_order_leaves_no_slot():
    """The U of eleven with its bottom's middle block and the right column's fourth in place
    (u random4, 1 mm noise: filled from the bottom up to below the fourth, the column's third
    cell was 49.7 mm wide and no release fitted): outward_order fills every empty cell next to a
    filled one it is linked to, none of them between two filled ones; so does the H with its
    right column's middle in place (its bar after both columns was the slot of h random6)."""
    from domains.blocks.geometry import links, outward_order, shape

    k = knowledge()
    for pred, n, anchors in (("letter-u", 11, [(1, 0), (2, 3)]), ("letter-h", 11, [(2, 2)])):
        concept = next(c for c in k.concepts if c.head.pred == pred and len(c.percepts) == n)
        cells = shape(concept)
        lo = (min(i for i, _ in cells.values()), min(j for _, j in cells.values()))
        norm = {v: (i - lo[0], j - lo[1]) for v, (i, j) in cells.items()}
        filled = {v for v, c in norm.items() if c in anchors}
        assert len(filled) == len(anchors), (pred, sorted(norm.values()))
        linked = links(concept)
        order = outward_order(norm, filled, linked)
        assert sorted(order, key=lambda v: v.name) == sorted(set(norm) - filled,
                                                              key=lambda v: v.name)
        done = set(filled)
        for v in order:
            assert linked[v] & done, (pred, v)
            done.add(v)
        assert _slots(norm, filled, order) == [], pred
