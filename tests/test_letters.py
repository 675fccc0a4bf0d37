"""Every shipped letter, by extended and optimal, from scattered and random layouts."""

import itertools

import pytest

from domains.blocks.geometry import shape
from tests.core_helpers import LETTERS, episode, failed_actions, knowledge, layout, letter_goal

W = 0.05


def final_checks(agent, recs, world, letter):
    assert agent.success, agent.failure_reason
    assert not failed_actions(recs)  # never off the table, out of reach, or onto a block
    assert any(b.startswith(f"(letter-{letter} ") for b in recs[-1].beliefs)
    pos = world.block_positions()
    for (ax, ay, _), (bx, by, _) in itertools.combinations(pos.values(), 2):
        assert abs(ax - bx) >= W - 1e-6 or abs(ay - by) >= W - 1e-6
    for x, y, _ in pos.values():
        assert -0.575 - 1e-9 <= x <= 0.575 + 1e-9 and -0.275 - 1e-9 <= y <= 0.275 + 1e-9


def predicted(lay, letter) -> int:
    from domains.blocks.optimal import placements
    from domains.blocks.world import KinematicWorld
    from icarus.match import PerceptIndex

    c = next(c for c in knowledge().concepts if c.head.pred == f"letter-{letter}")
    return placements(c, {}, PerceptIndex(KinematicWorld(lay).percepts()), 0.005)[0].moves


def test_letters_are_spatial_shapes():
    """Each letter concept is a rigid shape of next-on-x/y-axis relations over blocks."""
    for letter, n in LETTERS.items():
        c = next(c for c in knowledge().concepts if c.head.pred == f"letter-{letter}")
        assert c.head.arity == n and len(shape(c)) == n
        assert {r.pred for r in c.relations} <= {"next-on-x-axis", "next-on-y-axis"}
        assert {p.type for p in c.percepts} == {"block"}


@pytest.mark.parametrize("variant", ["extended", "optimal"])
@pytest.mark.parametrize("letter", sorted(LETTERS))
def test_letter_from_scattered(letter, variant):
    """From scattered blocks (exactly as many as needed): at most n - 1 moves (fewer where
    scattered blocks happen to sit in cells of one placement); optimal makes exactly the
    moves its best placement predicts."""
    n = LETTERS[letter]
    lay = layout({"name": "scattered", "generator": {"kind": "scattered", "count": n}})
    agent, recs, world = episode(lay, letter_goal(letter), variant=variant)
    final_checks(agent, recs, world, letter)
    assert agent.moves <= n - 1
    if variant == "optimal":
        assert agent.moves == predicted(lay, letter)


@pytest.mark.parametrize("variant", ["extended", "optimal"])
@pytest.mark.parametrize("letter", sorted(LETTERS))
def test_letter_from_random_layouts(letter, variant):
    """From five seeded random layouts with as many blocks as needed or more."""
    n = LETTERS[letter]
    for seed in range(5):
        lay = layout({"name": "random", "generator": {"kind": "random", "count": n + seed,
                                                      "seed": seed}})
        agent, recs, world = episode(lay, letter_goal(letter), variant=variant)
        final_checks(agent, recs, world, letter)
        assert agent.moves <= n - 1
        if variant == "optimal":
            assert agent.moves == predicted(lay, letter)
