"""Binding choices the world agrees with (issue 12, item 9).

1. ``optimal`` with stray blocks partly covering target cells, against a brute-force search
   over move sequences, in real kinematic episodes.
2. The solvers' placement test and the world's put-down check agree: on random 9-block
   layouts no put-down is refused for being off the table or out of reach, and ``optimal``
   makes the moves it planned.
3. The binding search is bounded by the cycle's budget: a hostile letter concept ends with
   the budget error naming the concept.
"""

from __future__ import annotations

import random
from collections import deque

import pytest

from domains.blocks import DOMAIN as BLOCKS
from domains.blocks import select_extended
from domains.blocks.geometry import links, shape, stray_order
from domains.blocks.layout import Layout, Table, off_table, out_of_reach, random_layout
from domains.blocks.optimal import placements, select_optimal
from domains.blocks.world import KinematicWorld
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.budget import Budget, InferenceBudgetError
from icarus.infer import Inference
from icarus.knowledge import parse_goal
from icarus.match import PerceptIndex
from icarus.terms import Var
from tests.core_helpers import ROOT, blocks, episode, knowledge, letter_goal
from tests.test_safety_core import deadline

W, TOL = 0.05, 0.005
SMALL = [ROOT / "tests" / "data" / "small_letters.lisp"]
ARITY = {"l3": 3, "t4": 4, "t5": 5, "i": 5}


def concept(pred, extra=SMALL):
    return next(c for c in knowledge(None, extra).concepts if c.head.pred == pred)


# -- brute force over move sequences ----------------------------------------------------------
def brute_force(pos: dict, cells: dict, table, reach, park: bool) -> int | None:
    """Fewest moves to build the shape ``cells`` (variable -> integer cell) from the blocks at
    ``pos``: over every placement anchored on a block (each block in each cell), a
    breadth-first search over moves (any block to any empty target cell no other block
    covers by more than the tolerance, or, if ``park``, anywhere out of the way) until every
    cell holds a block within the tolerance. Knows nothing of strays, in-place blocks or
    the solver's cost model."""
    offs = sorted(set(cells.values()))
    best, seen = None, set()
    for b in sorted(pos):
        for ci, cj in offs:
            ox, oy = pos[b][0] - ci * W, pos[b][1] - cj * W
            if (round(ox, 4), round(oy, 4)) in seen:
                continue
            seen.add((round(ox, 4), round(oy, 4)))
            tg = [(ox + i * W, oy + j * W) for i, j in offs]
            if any(off_table(table, W, x, y) or out_of_reach(reach, x, y) for x, y in tg):
                continue
            m = _bfs(pos, tg, park)
            if m is not None and (best is None or m < best):
                best = m
    return best


def _bfs(pos: dict, tg: list, park: bool) -> int | None:
    names = sorted(pos)

    def where(n, loc):  # loc: -1 where it was, -2 parked, k in target cell k
        return pos[n] if loc == -1 else (None if loc == -2 else tg[loc])

    def filled(state):
        return {k for n, loc in zip(names, state, strict=True) if (p := where(n, loc))
                for k, (x, y) in enumerate(tg) if abs(p[0] - x) <= TOL + 1e-9
                and abs(p[1] - y) <= TOL + 1e-9}

    def clear(state, k, mover):
        x, y = tg[k]
        return not any(n != mover and (p := where(n, loc)) and abs(p[0] - x) < W - TOL
                       and abs(p[1] - y) < W - TOL for n, loc in zip(names, state, strict=True))

    start = tuple(-1 for _ in names)
    dist, queue = {start: 0}, deque([start])
    while queue:
        s = queue.popleft()
        full = filled(s)
        if len(full) == len(tg):
            return dist[s]
        for i, n in enumerate(names):
            dests = [k for k in range(len(tg)) if k not in full and clear(s, k, n)]
            for k in dests + ([-2] if park and s[i] != -2 else []):
                t = s[:i] + (k,) + s[i + 1:]
                if t not in dist:
                    dist[t] = dist[s] + 1
                    queue.append(t)
    return None


def stray_layout(seed: int):
    """A small letter partly built on a 5 cm grid, 1-3 strays over its empty cells (offset
    1-4 cm along x, y or both; on odd seeds over distinct cells, on even seeds possibly
    several over one), spare blocks far away: 3-6 blocks in all."""
    rng = random.Random(seed)
    letter = rng.choice(sorted(ARITY))
    cells = sorted(set(shape(concept(f"letter-{letter}")).values()))
    inplace = rng.sample(cells, rng.randint(0, len(cells) - 1))
    empty = [c for c in cells if c not in inplace]
    xy = [(i * W, j * W) for i, j in inplace]
    n = rng.randint(1, 3)
    over = rng.sample(empty, min(n, len(empty))) if seed % 2 else [rng.choice(empty)
                                                                    for _ in range(n)]
    for c in over:
        for _ in range(20):
            d = rng.choice([0.01, 0.015, 0.02, 0.025, 0.03, 0.035, 0.04])
            dx, dy = rng.choice([(d, 0), (-d, 0), (0, d), (0, -d), (d, d), (-d, d), (d, -d)])
            p = (round(c[0] * W + dx, 4), round(c[1] * W + dy, 4))
            if all(abs(p[0] - q[0]) >= W - 1e-9 or abs(p[1] - q[1]) >= W - 1e-9 for q in xy):
                xy.append(p)
                break
    total = max(rng.randint(max(3, len(cells)), 6), len(cells))
    for s in [(-0.4, 0.2), (0.4, 0.2), (-0.4, -0.2), (0.4, -0.2), (0.0, 0.22), (0.0, -0.22)]:
        if len(xy) < total:
            xy.append(s)
    rng.shuffle(xy)
    return letter, blocks(*xy, name=f"strays{seed}")


def small_goal(letter):
    return f"(letter-{letter} " + " ".join(f"?x{i}" for i in range(1, ARITY[letter] + 1)) + ")"


STRAY_SEEDS = [s for s in range(0, 48)]


@pytest.mark.parametrize("seed", STRAY_SEEDS)
def test_optimal_with_strays_needs_the_fewest_moves(seed):
    """The best placement's cost equals brute force over move sequences, and the episode
    makes exactly that many moves. The letters' skills put a block down only next to one it
    is related to, so no move parks a block out of the way: where parking a stray would save
    a move (several strays over one empty cell) the optimum is over moves into the letter,
    and brute force with parking is never worse. Where the only fewest-moves placements need
    their strays moved in one order (a cell covered by two strays: seeds 0, 5, 10, 31, 38),
    the binding set carries the fill order and the solver works on the subgoals in it.
    Learning is off: a skill learned from
    moving a block that covered its own target cell lacks the cell's spot-open start
    condition and later misleads (see the report), which is not a binding choice."""
    letter, lay = stray_layout(seed)
    pos = {b.name: (b.x, b.y) for b in lay.blocks}
    c = concept(f"letter-{letter}")
    best = brute_force(pos, shape(c), lay.table, lay.reach, park=False)
    assert brute_force(pos, shape(c), lay.table, lay.reach, park=True) <= best
    got = placements(c, {}, PerceptIndex(KinematicWorld(lay).percepts()), TOL)
    assert got and got[0].moves == best
    agent, _, _ = episode(lay, small_goal(letter), variant="optimal", extra=SMALL, learning=False)
    assert agent.success and agent.moves == best
    assert got[0].ordered or len(got[0].fill) in (0, got[0].moves)
    if got[0].ordered:  # every empty cell, the strays' in their order
        assert len(got[0].fill) == got[0].moves
        assert [v for v in got[0].fill if v in dict(got[0].movers)] == [
            v for v, _ in got[0].movers]


def test_stray_fills_the_cell_it_covers():
    """An L of three with its corner in place and a stray 2 cm off the upper cell: one move
    (the stray into that cell) and one more for the third cell; the stray is bound to a
    cell, not a reason to build elsewhere."""
    lay = blocks((0.0, 0.0), (0.02, 0.05), (0.4, 0.2), (-0.4, 0.2))
    c = concept("letter-l3")
    p = placements(c, {}, PerceptIndex(KinematicWorld(lay).percepts()), TOL)[0]
    assert p.moves == 2 and [o for _, o in p.movers] == ["b2"]
    agent, _, world = episode(lay, small_goal("l3"), variant="optimal", extra=SMALL)
    assert agent.success and agent.moves == 2
    assert world.block_positions()["b2"][:2] == (0.0, 0.05)


def test_strays_that_block_each_other_or_outnumber_the_cells():
    """stray_order: two strays straddling the same two empty cells block each other (each
    cell stays covered by the other); two strays over the one empty cell outnumber it. Both
    would need a parking move the letter's skills cannot make: no order. One stray per cell
    has one."""
    a, b, c = Var("a"), Var("b"), Var("c")
    linked = {a: {b}, b: {a, c}, c: {b}}
    assert stray_order({a: "x"}, [b, c], {b: {"s1", "s2"}, c: {"s1", "s2"}}, linked, {}) is None
    assert stray_order({a: "x", b: "y"}, [c], {c: {"s1", "s2"}}, linked, {}) is None
    assert stray_order({a: "x"}, [b, c], {b: {"s1"}, c: {"s1", "s2"}}, linked, {}) == (
        (b, "s1"), (c, "s2"))
    # a stray over the far cell only: it fills the near one (clear), which frees the far one
    assert stray_order({a: "x"}, [b, c], {c: {"s1"}}, linked, {}) == ((b, "s1"),)
    # ... unless it is bound to the far cell: a free block fills the near one first
    assert stray_order({a: "x"}, [b, c], {c: {"s1"}}, linked, {c: "s1"}) == ((c, "s1"),)
    assert links(concept("letter-l3")) == {Var("b1"): {Var("b2")},
                                           Var("b2"): {Var("b1"), Var("b3")},
                                           Var("b3"): {Var("b2")}}


# -- 2. one definition of on the table and in reach -------------------------------------------
def _edge_cases(seeds, letters=("t", "l", "i")):
    for seed in seeds:
        lay = Layout(f"random9-{seed}", tuple(random_layout(Table(), W, 9, seed)))
        for letter in letters:
            yield seed, letter, lay


def _refusals(recs):
    status = [r.to_json()["action_status"] for r in recs]
    return [a["reason"] for a in status if a.get("status") == "failed"
            and any(t in a["reason"] for t in ("off the table", "out of reach"))]


EDGE_SEEDS = [4, 9, 16, 23, 31, 42]  # random 9-block layouts (see the report for the search)


@pytest.mark.parametrize("seed", EDGE_SEEDS)
def test_no_put_down_is_refused_for_the_table_edge(seed):
    """Random 9-block layouts x letters T, L, I: neither solver plans a put-down the world
    refuses as off the table or out of reach, and ``optimal`` makes the moves it planned."""
    for _, letter, lay in _edge_cases([seed]):
        c = concept(f"letter-{letter}", ())
        planned = placements(c, {}, PerceptIndex(KinematicWorld(lay).percepts()), TOL)
        for variant in ("extended", "optimal"):
            agent, recs, _ = episode(lay, letter_goal(letter), variant=variant)
            assert agent.success and not _refusals(recs), (letter, variant, _refusals(recs))
            if variant == "optimal":
                assert agent.moves == planned[0].moves, letter


def test_cell_one_millimetre_past_the_inset_edge_is_put_down():
    """A T whose stem ends at y = -0.276 (1 mm past -0.275, within TABLE_SLACK): the
    solvers plan it and the world accepts the put-down, in the minimal number of moves."""
    lay = blocks((-0.05, -0.076), (0.0, -0.076), (0.05, -0.076), (0.0, -0.126), (0.0, -0.176),
                 (0.0, -0.226), (0.4, 0.2), (-0.4, 0.2), (0.3, 0.1))
    for variant in ("extended", "optimal"):
        agent, recs, world = episode(lay, variant=variant)
        assert agent.success and not _refusals(recs) and agent.moves == 1, variant
        assert any(abs(y + 0.276) < 1e-9 for _, y, _ in world.block_positions().values())


# -- 3. the binding search is bounded ---------------------------------------------------------
def snake(tmp_path, n=7):
    """A hostile letter: a chain of ``adjacent`` relations over n identical blocks, closed by
    a relation that never holds, so the goal never holds and every connected part of the
    chain matches on a grid in thousands of ways (unbounded: minutes in one cycle)."""
    vs = [f"?v{i}" for i in range(n)]
    rels = " ".join(f"(adjacent {vs[i]} {vs[i + 1]})" for i in range(n - 1))
    text = (f"(create-concepts\n ((snake {' '.join(vs)})\n  :percepts ("
            + " ".join(f"(block {v})" for v in vs) + f")\n  :relations ({rels} "
            f"(on-table {vs[-1]} {vs[0]}))))\n")
    path = tmp_path / "snake.lisp"
    path.write_text(text)
    goal = parse_goal(f"(snake {' '.join(f'?x{i}' for i in range(n))})")
    return knowledge(None, [path]), goal


GRID = [(round(-0.25 + 0.05 * i, 3), round(-0.25 + 0.05 * j, 3)) for i in range(8)
        for j in range(8)]


def blocks_of(pi):
    return sorted(n for t, n in pi.by_name if t == "block")


def test_hostile_letter_ends_with_the_budget_error(tmp_path):
    """Through the agent (extended): the first cycle ends with the budget error naming the
    concept and where it is defined, within seconds, not minutes."""
    k, goal = snake(tmp_path)
    agent = Agent(k, goal, AgentConfig(SolverConfig("extended"), inference_budget=2_000_000),
                  BLOCKS)
    with deadline(60), pytest.raises(InferenceBudgetError) as e:
        agent.step(KinematicWorld(blocks(*GRID)))
    msg = str(e.value)
    assert "snake.lisp:2:2: " in msg and "binding sets for concept (snake ?v0" in msg, msg
    assert "more than 2000000 join rows" in msg and "inference_budget" in msg, msg


def test_binding_budget_is_counted_not_timed(tmp_path):
    """The same budget runs out at the same point every time; a larger one gets further."""
    k, goal = snake(tmp_path, 5)
    c = next(x for x in k.concepts if x.head.pred == "snake")
    pi = PerceptIndex(KinematicWorld(blocks(*GRID)).percepts())
    bi = Inference(k.concepts).infer(pi)
    spent = set()
    for _ in range(2):
        b = Budget(50_000)
        with pytest.raises(InferenceBudgetError, match="binding sets for concept"):
            select_extended(c, {}, pi, bi, blocks_of(pi), TOL, budget=b)
        spent.add(b.spent)
    assert len(spent) == 1 and 50_000 < spent.pop() <= 50_000 + 10


def test_optimal_placement_search_is_bounded():
    """``optimal`` charges every placement it tries: a budget too small for 100 blocks runs
    out with the error naming the letter; the default budget is far more than it needs."""
    xy = [(round(-0.25 + 0.05 * i, 3), round(-0.25 + 0.05 * j, 3)) for i in range(10)
          for j in range(10)]
    pi = PerceptIndex(KinematicWorld(blocks(*xy)).percepts())
    c = concept("letter-e", ())
    with pytest.raises(InferenceBudgetError, match=r"concept \(letter-e .*more than 500 join"):
        select_optimal(c, {}, pi, TOL, [], budget=Budget(500))
    b = Budget()
    assert select_optimal(c, {}, pi, TOL, blocks_of(pi), budget=b).chosen
    assert 0 < b.spent * 100 < b.limit
