"""Teleoreactive execution and the cognitive cycle (no problem solving needed)."""

import pytest

from domains.blocks import DOMAIN as BLOCKS
from domains.blocks.world import KinematicWorld
from icarus.agent import Agent, AgentConfig
from icarus.env import ActionStatus, Status
from icarus.errors import ActionError
from icarus.knowledge import parse_goal
from icarus.runner import run_episode
from tests.core_helpers import blocks, episode, events, knowledge

# A T missing its +x bar block; b1 waits elsewhere on the table.
T_MINUS_ONE = [(0.3, -0.15), (0.0, 0.1), (-0.05, 0.1), (0.0, 0.05), (0.0, 0.0), (0.0, -0.05),
               (0.0, -0.1)]


def test_single_relation_by_execution_alone():
    """(next-on-x-axis b1 b2) is achieved in one move with no problem solving."""
    agent, recs, world = episode(blocks(*T_MINUS_ONE), "(next-on-x-axis b1 b2)")
    assert agent.success and agent.moves == 1
    assert agent.problem_solving_cycles == 0 and not events(recs, "impasse")
    assert "(next-on-x-axis b1 b2)" in recs[-1].beliefs
    x, y, _ = world.block_positions()["b1"]
    assert (x, y) == pytest.approx((0.05, 0.1))


def test_execution_moves_the_free_argument_either_way():
    """Whichever argument is the free block is the one moved (skills for both directions)."""
    lay = blocks((0.3, -0.15), (0.0, 0.0))
    agent, recs, world = episode(lay, "(next-on-y-axis b1 b2)")
    assert agent.success and agent.moves == 1
    agent, recs, world = episode(lay, "(next-on-y-axis b2 b1)")
    assert agent.success and agent.moves == 1


def test_goal_with_variables_bound_by_execution():
    """(next-on-x-axis ?a b2): execution binds ?a to a block and achieves it."""
    agent, recs, _ = episode(blocks(*T_MINUS_ONE), "(next-on-x-axis ?a b2)")
    assert agent.success and agent.moves == 1 and agent.problem_solving_cycles == 0


def test_records_are_deterministic_and_immutable():
    """Two runs give the same records; a record cannot be changed."""
    a = [r.to_json() for r in episode(blocks(*T_MINUS_ONE), "(next-on-x-axis b1 b2)")[1]]
    b = [r.to_json() for r in episode(blocks(*T_MINUS_ONE), "(next-on-x-axis b1 b2)")[1]]
    assert a == b and len(a) == 3
    rec = episode(blocks(*T_MINUS_ONE), "(next-on-x-axis b1 b2)")[1][0]
    with pytest.raises(AttributeError):
        rec.moves = 5
    assert rec.skill_path[0].skill == "(next-on-x-axis b1 b2)"
    assert rec.actions == ("(*grasp b1 g-right cube)",)


def test_satisfied_goal_takes_no_action():
    """A goal that already holds ends the run at once with 0 moves."""
    agent, recs, _ = episode(blocks(*T_MINUS_ONE), "(next-on-x-axis b2 b3)")
    assert agent.success and agent.moves == 0 and len(recs) == 1


class SlowWorld(KinematicWorld):
    """Actions take three cycles; the second release fails."""

    def __init__(self, layout):
        super().__init__(layout)
        self.pending, self.left, self.started = None, 0, []

    def start(self, action):
        self.started.append(action)
        self.pending, self.left = action, 3

    def status(self):
        if self.pending is None:
            return super().status()
        if self.left > 0:
            return ActionStatus(self.pending, Status.ONGOING)
        return super().status()

    def advance(self):
        super().advance()
        if self.pending is not None and self.left > 0:
            self.left -= 1
            if self.left == 0:
                super().start(self.pending)


def test_long_actions_span_cycles():
    """While an action is ongoing the agent issues nothing new; it then carries on."""
    world = SlowWorld(blocks(*T_MINUS_ONE))
    agent = Agent(knowledge(), parse_goal("(next-on-x-axis b1 b2)"), AgentConfig(), BLOCKS)
    recs = list(run_episode(agent, world, 50))
    assert agent.success and agent.moves == 1
    assert len(world.started) == 2 and len(recs) == 7
    assert [bool(r.actions) for r in recs] == [True, False, False, True, False, False, False]
    assert recs[1].action_status.status == "ongoing"


def test_failed_action_is_a_status_not_an_exception():
    """A release onto an occupied spot fails; the agent sees it and ends with a reason."""

    class Blocked(KinematicWorld):
        def _release(self, args):
            return "gripper jammed"

    world = Blocked(blocks(*T_MINUS_ONE))
    agent = Agent(knowledge(), parse_goal("(next-on-x-axis b1 b2)"), AgentConfig(), BLOCKS)
    recs = list(run_episode(agent, world, 40))
    assert [e["reason"] for e in events(recs, "action-failed")][:1] == ["gripper jammed"]
    assert recs[-1].done


def test_unknown_action_name_lists_registered():
    """An action no world knows is an ActionError listing the registered ones."""
    from icarus.env import Action

    with pytest.raises(ActionError) as e:
        KinematicWorld(blocks((0, 0))).start(Action("*fly", ()))
    assert "*grasp" in str(e.value) and "*release" in str(e.value)


def test_every_shipped_action_is_registered_in_the_kinematic_world():
    """Each action named in the shipped knowledge is known to the kinematic world."""
    names = {a.fn for s in knowledge().skills for a in s.actions}
    assert names <= set(KinematicWorld(blocks((0, 0))).actions)


def test_requires_hold_throughout_start_only_at_selection():
    """After the grasp the pick-and-place skill's start (an empty hand) no longer holds, yet
    its path goes on; when the held block is lost, :requires fails and the agent re-grasps."""

    class Drops(KinematicWorld):
        dropped = False

        def advance(self):
            super().advance()
            held = self.grippers["g-right"]
            if held and not self.dropped:  # the block slips back onto the table once
                self.dropped = True
                self.grippers["g-right"] = None
                x, y, _ = self.blocks[held]
                self.blocks[held] = (x, y, self.z0)

    world = Drops(blocks(*T_MINUS_ONE))
    agent = Agent(knowledge(), parse_goal("(next-on-x-axis b1 b2)"), AgentConfig(), BLOCKS)
    recs = list(run_episode(agent, world, 40))
    grasps = [a for r in recs for a in r.actions if a.startswith("(*grasp")]
    assert agent.success and agent.moves == 1 and len(grasps) == 2
    assert agent.problem_solving_cycles == 0
