"""``robot.primitives.placing``: the goal that puts the held block's centre on its target."""

from __future__ import annotations

import numpy as np

from robot.primitives import FOLLOW_MAX, placing


class _Hand:
    """The hand at ``hand``, the block at ``block`` (world frame, [m])."""

    def __init__(self, hand, block):
        self.h, self.b = np.array(hand, float), np.array(block, float)

    def hand(self):
        return self.h

    def block(self, name):
        return self.b


def test_the_goal_follows_the_block_offset_measured_each_call():
    goal = placing("b1", 0.1, 0.2, 0.8)
    r = _Hand((0.0, 0.0, 1.0), (0.0, 0.0, 0.99))
    assert np.allclose(goal(r), (0.1, 0.2, 0.81))
    r.b = np.array((0.003, 0.0, 0.99))  # crept 3 mm in the jaws: followed
    assert np.allclose(goal(r), (0.097, 0.2, 0.81))


def test_a_block_slipping_out_of_the_hand_is_not_chased():
    """Slipping out of the jaws, the block lags behind the hand; a goal following its offset
    ran ahead of the hand, the hand after it, without end (the friction grasp: the hand 0.8 m
    up, the arm on its joint limits). Past FOLLOW_MAX the first offset is kept."""
    goal = placing("b1", 0.1, 0.2, 0.8)
    r = _Hand((0.0, 0.0, 1.0), (0.0, 0.0, 0.99))
    first = goal(r)
    for step in range(1, 30):
        r.h = r.h + (0.0, 0.0, 0.02)  # the hand rises after the goal, the block stays behind
        g = goal(r)
        if step * 0.02 > FOLLOW_MAX:
            assert np.allclose(g, first)


def test_a_frozen_goal_keeps_the_first_offset():
    goal = placing("b1", 0.1, 0.2, 0.8, frozen=True)
    r = _Hand((0.0, 0.0, 1.0), (0.0, 0.0, 0.99))
    first = goal(r)
    r.b = np.array((0.0, 0.0, 0.985))  # resting on the table, it slides up in the jaws
    assert np.allclose(goal(r), first)
