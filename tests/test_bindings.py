"""The extended solver's binding selection (icarus.bindings.select_extended) against brute
force: the satisfied part is the largest connected set of subgoals that holds under one
binding, and every chosen satisfied subgoal holds."""

import itertools
import random

import pytest

from domains.blocks import free_order as _free_order
from domains.blocks import select_extended
from domains.blocks.layout import BlockSpec, Layout
from domains.blocks.world import KinematicWorld
from icarus.bindings import subgoals_of
from icarus.goalmatch import holds
from icarus.infer import Inference
from icarus.match import PerceptIndex, substitute
from tests.core_helpers import knowledge

TOL = 0.005


def _setup(xy):
    k = knowledge()
    lay = Layout("t", tuple(BlockSpec(f"b{i + 1}", x, y) for i, (x, y) in enumerate(xy)))
    pi = PerceptIndex(KinematicWorld(lay).percepts())
    bi = Inference(k.concepts).infer(pi)
    concepts = {c.head.pred: c for c in k.concepts}
    return concepts, pi, bi


def _largest_connected_holding(concept, blocks, bi) -> int:
    subgoals = subgoals_of(concept)
    vars_ = sorted({v for g in subgoals for v in g.vars()}, key=lambda v: v.name)
    best = 0
    for objs in itertools.permutations(blocks, len(vars_)):
        b = dict(zip(vars_, objs, strict=True))
        held = [i for i, g in enumerate(subgoals) if holds(substitute(g, b), bi)]
        seen: set[int] = set()
        for i in held:  # components of the holding subgoals (sharing variables)
            if i in seen:
                continue
            comp, todo = {i}, [i]
            while todo:
                j = todo.pop()
                for m in held:
                    if m not in comp and set(subgoals[j].vars()) & set(subgoals[m].vars()):
                        comp.add(m)
                        todo.append(m)
            seen |= comp
            best = max(best, len(comp))
    return best


def _random_fragments(seed: int) -> list[tuple[float, float]]:
    """Seven blocks in a band across the middle of the table (y in [-0.05, 0.1]): short
    horizontal and vertical runs; a T through any of them fits on the table."""
    rng = random.Random(seed)
    cells: list[tuple[int, int]] = []
    while len(cells) < 7:
        x, y = rng.randrange(-6, 7), rng.randrange(-1, 2)
        dx, dy = rng.choice([(1, 0), (0, 1)])
        for s in range(rng.randrange(1, 4)):
            c = (x + s * dx, y + s * dy)
            if c not in cells and abs(c[0]) <= 8 and -1 <= c[1] <= 2 and len(cells) < 7:
                cells.append(c)
    return [(round(0.05 * x, 3), round(0.05 * y, 3)) for x, y in cells]


@pytest.mark.parametrize("seed", range(12))
def test_satisfied_part_is_the_largest_connected_holding_set(seed):
    concepts, pi, bi = _setup(_random_fragments(seed))
    c = concepts["letter-t"]
    sel = select_extended(c, {}, pi, bi, _free_order(pi, bi), TOL)
    assert sel.chosen is not None
    b = sel.chosen.as_dict()
    subgoals = subgoals_of(c)
    assert all(holds(substitute(subgoals[i], b), bi) for i in sel.chosen.satisfied)
    assert len(set(b.values())) == len(b)  # distinct blocks
    ref = _largest_connected_holding(c, [f"b{i + 1}" for i in range(7)], bi)
    # (the geometric check may reject a holding part whose letter would not fit the table;
    # in this band every part fits)
    assert len(sel.chosen.satisfied) == ref >= 1


def test_disconnected_fragments_do_not_add_up():
    """A crossbar pair and a separate stem pair far away: only one connected pair counts."""
    concepts, pi, bi = _setup([(-0.4, 0.1), (-0.35, 0.1), (0.3, 0.0), (0.3, -0.05),
                               (0.0, -0.2), (0.1, -0.2), (0.2, -0.2)])
    sel = select_extended(concepts["letter-t"], {}, pi, bi, _free_order(pi, bi), TOL)
    assert len(sel.chosen.satisfied) == 1


@pytest.mark.parametrize("letter,cells", [("e", 10), ("u", 10), ("t", 6)])
def test_dense_grid_satisfies_the_whole_letter(letter, cells):
    """100 blocks in a 10 x 10 grid: every letter lies in it, all its relations hold."""
    xy = [(round(-0.25 + 0.05 * i, 3), round(-0.25 + 0.05 * j, 3))
          for i in range(10) for j in range(10)]
    concepts, pi, bi = _setup(xy)
    sel = select_extended(concepts[f"letter-{letter}"], {}, pi, bi, _free_order(pi, bi), TOL)
    assert len(sel.chosen.satisfied) == cells and not sel.chosen.left_out
