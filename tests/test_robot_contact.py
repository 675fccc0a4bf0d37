"""Robot collisions on (slow): accidents are physical and perceived honestly.

A block grasped from between face-touching neighbours cannot be reached without the
fingertips (25 mm deep, the double jaw 96 mm wide) pressing on a neighbour: with collisions
on, the neighbour moves, and the next percepts report where it is, not where it was. An
episode on such a tight layout ends with the letter built or with a stated reason, and every
cycle's percepts are the physical positions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from domains.blocks.layout import BlockSpec, Layout
from experiments import letters
from icarus.env import Action
from robot import actions
from robot.benchmark import run_action
from robot.world import MujocoConfig, MujocoWorld

pytestmark = pytest.mark.slow
CFG = MujocoConfig()  # the default: the friction grasp, robot collisions on
WELD = MujocoConfig(grasp="weld")  # the weld's own tests
# b2 in a row of three touching blocks along x, b4 touching it along y: no hand yaw keeps the
# open fingers out of b1, b3 and b4
TIGHT = Layout("tight", (BlockSpec("b1", -0.05, 0.0), BlockSpec("b2", 0.0, 0.0),
                         BlockSpec("b3", 0.05, 0.0), BlockSpec("b4", 0.0, 0.05),
                         BlockSpec("b5", 0.3, -0.15), BlockSpec("b6", -0.3, -0.15),
                         BlockSpec("b7", 0.35, 0.15)))


def _percept_xy(world, name):
    p = next(p for p in world.percepts() if p.type == "block" and p.name == name)
    return p.get("x"), p.get("y")


def test_a_knocked_neighbour_is_perceived_where_it_is():
    world = MujocoWorld(TIGHT, CFG)
    before = world.block_positions()
    run_action(world, Action("*grasp", ("b2", "g-right", "cube")))
    after = world.block_positions()
    moved = {b: math.dist(after[b][:2], before[b][:2]) for b in ("b1", "b3", "b4")}
    assert max(moved.values()) > 5e-4, moved  # the fingers pressed on a neighbour
    for b in ("b1", "b3", "b4"):
        assert _percept_xy(world, b) == pytest.approx(after[b][:2], abs=5.1e-5)


def test_tight_layout_episode_ends_built_or_with_a_reason():
    k = letters.knowledge()
    lies = []

    def watch(world, agent):
        step = agent.step

        def checked(env):
            for b in world.robot.blocks:
                x, y = _percept_xy(world, b)
                if math.dist((x, y), world.robot.block(b)[:2]) > 7.1e-5:  # rounded to 0.1 mm per axis
                    lies.append((world.sim_time, b))
            return step(env)
        agent.step = checked

    e = letters.run("t", TIGHT, "mujoco", k=k, on_world=watch, mujoco_config=CFG, max_cycles=300)
    assert not lies
    assert e.success or e.failure_reason, e
    if e.success:
        assert e.placement_error < letters.TOL


def test_grasp_benchmark_trial_figures():
    """experiments/bench_grasp: a friction trial succeeds with its figures measured."""
    from experiments.bench_grasp import bench

    r = bench(2, seed=3, grasp="friction")
    assert r["trials"] == 2 and r["collisions"] and r["grasp"] == "friction"
    assert r["success_rate"] == 1.0 and r["slips"] == 0, r["failures"]
    assert 0 <= r["error_p95_mm"] < 3 and r["contacts_per_tick"] > 4  # the held block's
    assert r["base_table_contact_ticks"] == 0


def _in_hand(world, block):
    """[m] the block's centre from the grasp point, in the hand's frame."""
    robot = world.robot
    rot = robot.data.site_xmat[robot.site].reshape(3, 3)
    return rot.T @ (robot.block(block) - robot.hand())


def test_friction_grip_holds_the_block_still_in_the_jaws():
    """Held by friction, a cube stays where the jaws took it, its centre FRICTION_RAISE under
    the grasp point: within 2.5 mm of that after the lift (measured 0.5 mm; 1.5 mm when the
    jaws closed on its centre and their inner links held its top edges), and it creeps less
    than 1.2 mm in the jaws in 2 s of holding still (0.08 mm; 0.8 mm on the inner links).
    Before that: the fingertips' hulls touched it on a 6 mm
    band near its top, the gripper bounced open as it closed, and soft friction let it creep
    down at about 1 mm/s: 5-6 mm by the end of the lift, 1.9 mm in the 2 s, and on a long
    carry out of the jaws."""
    from robot.benchmark import DEFAULT_LAYOUT, load_layout

    world = MujocoWorld(load_layout(DEFAULT_LAYOUT), MujocoConfig(grasp="friction"))
    status = run_action(world, Action("*grasp", ("b5", "g-right", "cube")))
    assert status.status.name == "SUCCEEDED", status.reason
    lifted = _in_hand(world, "b5")
    assert np.linalg.norm(lifted - (0.0, 0.0, -actions.FRICTION_RAISE)) < 2.5e-3, lifted
    for _ in range(4):
        world.advance()  # 2 s, the commands held
    assert world.robot.held() == "b5"
    assert np.linalg.norm(_in_hand(world, "b5") - lifted) < 1.2e-3


def test_the_weld_holds_a_block_where_it_is():
    """The weld attaches a block as it is to the grasp frame: switched on with the block
    30 cm from the hand, neither moves (before: the weld drew the block onto the grasp point;
    a snap of 3-6 mm between closed jaws threw the force-limited jaws open, from 50 to 85 mm,
    into the neighbours). Released and welded again elsewhere, it holds there too."""
    from robot.benchmark import DEFAULT_LAYOUT, load_layout

    world = MujocoWorld(load_layout(DEFAULT_LAYOUT), WELD)
    robot = world.robot
    for block in ("b1", "b5"):
        before, hand = robot.block(block).copy(), robot.hand().copy()
        assert np.linalg.norm(before - hand) > 0.3
        robot.weld(block)
        for _ in range(50):
            world._tick()
        assert robot.held() == block
        assert np.linalg.norm(robot.block(block) - before) < 1e-4
        assert np.linalg.norm(robot.hand() - hand) < 1e-3
        robot.weld(None)
        for _ in range(10):
            world._tick()


def test_a_restored_state_keeps_the_weld_holding_the_block_where_it_was():
    """A state recorded with a weld on, restored into a fresh world (replay's ``--render``, or
    a script simulating on from it): the weld holds the block where the state has it, 30 cm
    from the hand here, instead of drawing it onto the grasp point (the fresh world's weld
    site is the model's, at the block's centre)."""
    from robot.benchmark import DEFAULT_LAYOUT, load_layout

    a = MujocoWorld(load_layout(DEFAULT_LAYOUT), WELD)
    a.robot.weld("b1")
    for _ in range(10):
        a._tick()
    state, block, hand = a.state(), a.robot.block("b1").copy(), a.robot.hand().copy()
    b = MujocoWorld(load_layout(DEFAULT_LAYOUT), WELD)
    b.restore_state(state)
    assert b.robot.held() == "b1" and len(b.robot.active_welds()) == 1
    for _ in range(50):
        b._tick()
    assert np.linalg.norm(b.robot.block("b1") - block) < 1e-3
    assert np.linalg.norm(b.robot.hand() - hand) < 5e-3
