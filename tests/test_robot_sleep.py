"""MuJoCo's sleeping (``SceneConfig.sleep``, on by default): blocks at rest stop being simulated
until something wakes them, and nothing the agent or a fault does is lost to it.

What a sleeping block must still do: wake when the hand touches it or a weld takes it, wake
when a fault writes its position (the percepts and the contacts follow), and be where the
recording says after a state restore. The robot, actuated, never sleeps."""

from __future__ import annotations

import numpy as np
import pytest

from experiments import letter_episode as le
from icarus.env import Action
from robot.benchmark import DEFAULT_LAYOUT, load_layout, run_action
from robot.scene import SceneConfig
from robot.world import MujocoConfig, MujocoWorld, mujoco

pytestmark = pytest.mark.slow


def _block_trees(world):
    m = world.model
    return {b: int(m.body_treeid[m.body(b).id]) for b in world.robot.blocks}


def _asleep(world, block):
    return int(world.data.tree_asleep[_block_trees(world)[block]]) >= 0


def _robot_tree(world):
    m = world.model
    return int(m.body_treeid[m.site_bodyid[world.robot.site]])


def _percept_xy(world, name):
    p = next(p for p in world.percepts() if p.type == "block" and p.name == name)
    return p.get("x"), p.get("y")


def test_blocks_at_rest_sleep_and_the_robot_never_does():
    world = MujocoWorld(load_layout(DEFAULT_LAYOUT))
    assert all(_asleep(world, b) for b in world.robot.blocks)
    robot = _robot_tree(world)
    assert world.data.tree_asleep[robot] < 0
    assert world.model.tree_sleep_policy[robot] == int(mujoco.mjtSleepPolicy.mjSLEEP_AUTO_NEVER)
    for _ in range(20):
        world._tick()
    assert world.data.tree_asleep[robot] < 0
    assert world.data.ncon == 0  # asleep on the static table: no contact to solve

    off = MujocoWorld(load_layout(DEFAULT_LAYOUT),
                      MujocoConfig(scene=SceneConfig(sleep=False)))
    assert off.data.ntree_awake == off.model.ntree
    assert off.data.ncon >= 4 * len(off.robot.blocks)


def test_a_displaced_sleeping_block_wakes_and_is_perceived_where_it_is():
    """The ``push`` fault writes a sleeping block's qpos: MuJoCo wakes it, so its geometry
    (contacts, renders) moves with it, and it falls asleep again where it came to rest."""
    world = MujocoWorld(load_layout(DEFAULT_LAYOUT))
    name = "b5"  # to a free spot: (0.2, -0.2), 10 cm from the nearest block
    assert _asleep(world, name)
    x, y, _ = world.robot.block(name)
    world.displace_block(name, x - 0.1, y - 0.05)
    body = world.model.body(name).id
    assert np.allclose(world.data.xpos[body][:2], (x - 0.1, y - 0.05))
    assert not _asleep(world, name)
    assert world.data.ncon >= 1  # its contacts with the table are solved again
    world.advance()
    px, py = _percept_xy(world, name)
    assert abs(px - (x - 0.1)) < 1e-3 and abs(py - (y - 0.05)) < 1e-3
    for _ in range(3):
        world.advance()
    assert _asleep(world, name)


def test_a_grasp_wakes_the_block_and_carries_it():
    world = MujocoWorld(load_layout(DEFAULT_LAYOUT))
    assert _asleep(world, "b5")
    before = world.robot.block("b5").copy()
    status = run_action(world, Action("*grasp", ("b5", "g-right", "cube")))
    assert status.status.name == "SUCCEEDED", status.reason
    assert world.robot.held() == "b5" and not _asleep(world, "b5")
    assert world.robot.block("b5")[2] > before[2] + 0.02  # lifted
    others = [b for b in world.robot.blocks if b != "b5"]
    assert all(_asleep(world, b) for b in others)  # the hand touched none of them


def test_a_restored_state_puts_every_block_where_it_was_recorded():
    """``restore_state`` (replay's ``--render``) into a world whose blocks sleep elsewhere: the
    block the state moves is woken, and every block's geometry is at its recorded position.
    (Writing ``mjData.tree_asleep`` directly is not a way to wake: it leaves MuJoCo's derived
    awake lists stale, the trees out of the step.)"""
    a = MujocoWorld(load_layout(DEFAULT_LAYOUT))
    name = a.robot.blocks[1]
    x, y, _ = a.robot.block(name)
    a.displace_block(name, x + 0.1, y)
    for _ in range(2):
        a.advance()
    state = a.state()
    b = MujocoWorld(load_layout(DEFAULT_LAYOUT))
    assert _asleep(b, name)
    b.restore_state(state)
    assert not _asleep(b, name)
    for blk in b.robot.blocks:
        i = b.model.body(blk).id
        assert np.allclose(b.data.xpos[i], a.data.xpos[i], atol=1e-9)


def _resting(world, block):
    """[m] how far ``block`` is above (or below) its height resting flat on the table."""
    return float(world.robot.block(block)[2]) - world.layout.block_z()


def test_a_released_block_rests_on_the_table_not_asleep_in_the_air():
    """Held still in the jaws before it is let go, a block has counted down to sleep; the step
    the weld lets it go it must fall, not sleep where it is (``MujocoWorld._keep_awake``)."""
    world = MujocoWorld(load_layout(DEFAULT_LAYOUT))
    z = world.layout.block_z()
    for action in (Action("*grasp", ("b5", "g-right", "cube")),
                   Action("*release", ("b5", 0.2, -0.2, z, "table"))):
        status = run_action(world, action)
        assert status.status.name == "SUCCEEDED", status.reason
    assert abs(_resting(world, "b5")) < 5e-4, _resting(world, "b5")
    world.advance()
    assert _asleep(world, "b5") is False  # the release named it: awake until the next action
    world.start(Action("*grasp", ("b6", "g-right", "cube")))
    for _ in range(2):
        world.advance()
    assert _asleep(world, "b5") and abs(_resting(world, "b5")) < 5e-4


def test_a_weld_on_a_sleeping_block_holds_it_where_it_is():
    """``Robot.weld`` on a block asleep 30 cm from the hand (no action named it): it is woken
    first (``robot.control.wake``); else the step diverged (NaN accelerations)."""
    world = MujocoWorld(load_layout(DEFAULT_LAYOUT))
    assert _asleep(world, "b1")
    before = world.robot.block("b1").copy()
    world.robot.weld("b1")
    assert not _asleep(world, "b1")
    for _ in range(50):
        world._tick()
    assert world.robot.held() == "b1"
    assert np.linalg.norm(world.robot.block("b1") - before) < 1e-4


def test_sleep_changes_neither_the_moves_nor_the_letter():
    """partial_L with and without sleeping: the same moves, both built within 2 mm of the
    same spots, and every block at the end resting on the table (sleep stops a block's
    sub-mm/s creep; it must not change what happens, nor leave a block asleep in the air)."""
    runs, worlds = {}, {}
    for sleep in (True, False):
        cfg = MujocoConfig(scene=SceneConfig(sleep=sleep))

        def keep(env, agent, sleep=sleep):
            worlds[sleep] = env

        runs[sleep] = le.run("t", le.partial_l(), "mujoco", k=le.knowledge(), on_world=keep,
                             mujoco_config=cfg)
    for world in worlds.values():
        for b in world.robot.blocks:
            assert abs(_resting(world, b)) < 5e-4, (b, _resting(world, b))
    on, off = runs[True], runs[False]
    assert on.success and off.success, (on.failure_reason, off.failure_reason)
    assert on.moves == off.moves == 3 and on.binding == off.binding
    assert on.placement_error < 2e-3 and off.placement_error < 2e-3
    assert not on.failed_actions
    assert on.contacts_mean < off.contacts_mean  # the resting blocks' contacts are not solved
