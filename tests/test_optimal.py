"""The optimal solver against brute force, and feasibility of put-down spots."""

import itertools
import random

import pytest

from domains.blocks.geometry import shape
from domains.blocks.optimal import placements
from icarus.match import PerceptIndex
from tests.core_helpers import blocks, episode, failed_actions, knowledge, layout, letter_goal

TOL = 0.005
W = 0.05


def concept(pred):
    return next(c for c in knowledge().concepts if c.head.pred == pred)


def brute_force_moves(lay, pred) -> int | None:
    """Fewest moves over every injective binding of the letter's variables to blocks and
    every choice of the block that stays: the n!/(n-k)! enumeration the solver avoids."""
    c = concept(pred)
    cells = shape(c)
    vs = sorted(cells, key=lambda v: v.name)
    pos = {b.name: (b.x, b.y) for b in lay.blocks}
    t, r = lay.table, lay.reach
    best = None
    for perm in itertools.permutations(sorted(pos), len(vs)):
        sigma = dict(zip(vs, perm, strict=True))
        for anchor in vs:
            ox = pos[sigma[anchor]][0] - cells[anchor][0] * W
            oy = pos[sigma[anchor]][1] - cells[anchor][1] * W
            targets = {v: (ox + cells[v][0] * W, oy + cells[v][1] * W) for v in vs}
            if not all(t.xmin + W / 2 - TOL <= x <= t.xmax - W / 2 + TOL
                       and t.ymin + W / 2 - TOL <= y <= t.ymax - W / 2 + TOL
                       and r.xmin - TOL <= x <= r.xmax + TOL and r.ymin - TOL <= y <= r.ymax + TOL
                       for x, y in targets.values()):
                continue
            covered = False
            for x, y in targets.values():
                for bx, by in pos.values():
                    dx, dy = abs(bx - x), abs(by - y)
                    if not (dx <= TOL and dy <= TOL) and dx < W - TOL and dy < W - TOL:
                        covered = True
            if covered:
                continue
            in_place = sum(1 for v in vs if abs(pos[sigma[v]][0] - targets[v][0]) <= TOL
                           and abs(pos[sigma[v]][1] - targets[v][1]) <= TOL)
            moves = len(vs) - in_place
            best = moves if best is None else min(best, moves)
    return best


def small_layouts():
    """Random 5- and 6-block layouts with blocks snapped to a 5 cm grid in a small area, so
    that partial letters occur often."""
    out = []
    for seed in range(12):
        rng = random.Random(seed)
        cells = rng.sample([(x, y) for x in range(-3, 4) for y in range(-3, 4)], 5 + seed % 2)
        out.append(blocks(*[(x * W, y * W) for x, y in cells], name=f"small{seed}"))
    return out


@pytest.mark.parametrize("lay", small_layouts(), ids=lambda lay: lay.name)
def test_optimal_matches_brute_force(lay):
    """The best placement's move count equals brute force; the episode makes that many."""
    from domains.blocks.world import KinematicWorld

    pi = PerceptIndex(KinematicWorld(lay).percepts())
    for pred in ("letter-i",):
        expected = brute_force_moves(lay, pred)
        got = placements(concept(pred), {}, pi, TOL)
        assert (got[0].moves if got else None) == expected
        agent, recs, _ = episode(lay, letter_goal("i"), variant="optimal")
        assert agent.success and agent.moves == expected
        ext, _, _ = episode(lay, letter_goal("i"), variant="extended")
        assert ext.success and ext.moves >= expected


def test_optimal_beats_extended_where_relations_mislead():
    """Two touching blocks (one relation) vs three blocks of an I with gaps (no relation):
    extended anchors on the relation (3 moves), optimal on the gapped column (2)."""
    lay = blocks((0.4, 0.2), (0.4, 0.15), (0, 0.1), (0, 0.0), (0, -0.1), (-0.3, -0.2))
    ext, _, _ = episode(lay, letter_goal("i"), variant="extended")
    opt, _, _ = episode(lay, letter_goal("i"), variant="optimal")
    assert opt.success and opt.moves == 2 == brute_force_moves(lay, "letter-i")
    assert ext.success and ext.moves == 3


def test_partial_l_optimal_is_three_moves_like_the_paper():
    """On Fig. 4 the paper's extended instantiation is also the optimal one."""
    agent, _, _ = episode(layout("partial_L"), variant="optimal")
    assert agent.success and agent.moves == 3 == brute_force_moves(layout("partial_L"), "letter-t")


@pytest.mark.parametrize("variant", ["extended", "optimal"])
def test_letter_that_would_leave_the_table_is_placed_elsewhere(variant):
    """The L at the table's -y edge cannot anchor a T (its stem would leave the table):
    another instantiation is chosen and no block is ever put off the table."""
    lay = blocks((-0.05, -0.175), (0.0, -0.175), (0.0, -0.225), (0.0, -0.275), (0.3, 0.15),
                 (-0.3, 0.15), (0.4, 0.0), (-0.4, 0.0))
    agent, recs, world = episode(lay, variant=variant)
    assert agent.success and not failed_actions(recs)
    for x, y, _ in world.block_positions().values():
        assert -0.575 <= x <= 0.575 and -0.275 <= y <= 0.275


@pytest.mark.parametrize("variant", ["extended", "optimal"])
def test_occupied_spot_is_not_a_place_to_put_a_block(variant):
    """A block partly covering the T's +x bar cell: no block is put down on it. ``extended``
    builds elsewhere; ``optimal`` moves the stray into that cell (it must move anyway), so
    the L needs 3 moves, as it would without the stray."""
    lay = blocks((-0.05, 0.10), (0.0, 0.10), (0.0, 0.05), (0.0, 0.0), (0.3, -0.15), (-0.3, -0.15),
                 (0.35, 0.15), (0.065, 0.13))
    agent, recs, world = episode(lay, variant=variant)
    assert agent.success and not failed_actions(recs)
    pos = world.block_positions()
    if variant == "optimal":
        assert agent.moves == 3 and pos["b8"][:2] == (0.05, 0.10)
    else:
        assert agent.moves > 3
        assert pos["b8"][:2] == (0.065, 0.13) or agent.moves >= 4
    names = sorted(pos)
    for a, b in itertools.combinations(names, 2):
        (ax, ay, _), (bx, by, _) = pos[a], pos[b]
        assert abs(ax - bx) >= W - 1e-6 or abs(ay - by) >= W - 1e-6, (a, b)


def test_spot_out_of_reach_is_avoided():
    """With the reach limited to x >= -0.2, no block is put down left of it."""
    lay = layout({"name": "reach", "reach": {"xmin": -0.2, "xmax": 0.6, "ymin": -0.3, "ymax": 0.3},
                  "blocks": [{"x": -0.15, "y": 0.1}, {"x": 0.3, "y": -0.15}, {"x": 0.2, "y": 0.2},
                             {"x": 0.35, "y": 0.15}, {"x": 0.1, "y": -0.2}, {"x": 0.5, "y": 0.0},
                             {"x": 0.0, "y": 0.2}]})
    for variant in ("extended", "optimal"):
        agent, recs, world = episode(lay, variant=variant)
        assert agent.success and not failed_actions(recs)
        assert all(x >= -0.2 - 1e-9 for x, _, _ in world.block_positions().values())
