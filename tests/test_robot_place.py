"""End-to-end pick and place under physics (slow): accuracy, neighbours, clean failures."""

from __future__ import annotations

import numpy as np
import pytest

from domains.blocks.layout import BlockSpec, Layout
from icarus.env import Action, Status
from robot.benchmark import run_action
from robot.primitives import MoveHand, point
from robot.world import MujocoWorld

pytestmark = pytest.mark.slow

Z = 0.775  # [m] resting centre height on the 0.75 m table


@pytest.fixture(scope="module")
def placed():
    """b1 carried from (0.30, -0.15) next to b2 (touching faces at 0.05 m), then b3 between."""
    layout = Layout("place", (
        BlockSpec("b1", 0.30, -0.15), BlockSpec("b2", 0.0, 0.0), BlockSpec("b3", -0.25, 0.1),
        BlockSpec("b4", 0.10, 0.0)))
    world = MujocoWorld(layout)
    before = world.block_positions()
    statuses = [
        run_action(world, Action("*grasp", ("b1", "g-right", "cube"))),
        run_action(world, Action("*release", ("b1", 0.05, 0.0, Z, "table"))),
        run_action(world, Action("*grasp", ("b3", "g-right", "cube"))),
        run_action(world, Action("*release", ("b3", 0.05, 0.05, Z, "table"))),
    ]
    return world, before, statuses


def test_grasp_then_release_succeed(placed):
    """Both actions of both moves succeed; the gripper is empty at the end."""
    world, _, statuses = placed
    assert [s.status for s in statuses] == [Status.SUCCEEDED] * 4, statuses
    assert world.percepts()[len(world.robot.blocks)].get("status") == "empty"


def test_block_placed_within_3mm(placed):
    """The released blocks rest within 3 mm (in x, y) of their targets, upright on the table."""
    world, _, _ = placed
    pos = world.block_positions()
    for name, target in (("b1", (0.05, 0.0)), ("b3", (0.05, 0.05))):
        err = np.hypot(pos[name][0] - target[0], pos[name][1] - target[1])
        assert err < 0.003, f"{name} {err * 1000:.2f} mm off"
        assert abs(pos[name][2] - Z) < 1e-3


def test_neighbours_not_disturbed(placed):
    """Blocks that were not moved (b2, b4 touch the placed ones) stay within 3 mm."""
    world, before, _ = placed
    after = world.block_positions()
    for name in ("b2", "b4"):
        assert np.max(np.abs(np.subtract(after[name], before[name]))) < 0.003, name


def test_gripper_status_while_holding():
    """After *grasp the gripper percept names the held block; *release out of reach or onto
    another block fails with a reason and the block stays held."""
    world = MujocoWorld(Layout("hold", (BlockSpec("b1", -0.1, -0.1), BlockSpec("b2", -0.3, 0.2))))
    assert run_action(world, Action("*grasp", ("b1", "g-right", "cube"))).status is Status.SUCCEEDED
    gripper = [p for p in world.percepts() if p.type == "gripper"][0]
    assert gripper.get("status") == "b1"
    assert world.block_positions()["b1"][2] > Z + 0.05  # lifted
    status = run_action(world, Action("*release", ("b1", 0.9, 0.0, Z, "table")))
    assert status.status is Status.FAILED and "out of reach" in status.reason
    occupied = run_action(world, Action("*release", ("b1", -0.3, 0.2, Z, "table")))
    assert occupied.status is Status.FAILED and "occupied by block b2" in occupied.reason
    again = run_action(world, Action("*grasp", ("b1", "g-right", "cube")))
    assert again.status is Status.FAILED and "already holds" in again.reason


def test_unreachable_hand_target_fails_cleanly():
    """A MoveHand goal beyond the arm fails with the residual and the robot ends at rest."""
    world = MujocoWorld(Layout("far", (BlockSpec("b1", 0.0, 0.0),)))
    robot, dt = world.robot, world.config.control_dt
    move = MoveHand("reach", point(0.0, 1.2, 0.9), yaw=0.0)
    result = None
    for _ in range(2000):
        result = move.tick(robot, dt)
        robot.apply()
        world.advance()  # no action running: only physics with the commands above
        if result[0] is not Status.ONGOING:
            break
    assert result[0] is Status.FAILED and "out of reach" in result[1]
    robot.sync_commands()
    for _ in range(20):
        world.advance()
    assert robot.robot_speed() < 0.05
    assert world.block_positions()["b1"] == pytest.approx((0.0, 0.0, Z), abs=1e-3)


def test_grasp_of_block_not_on_table_fails():
    """Grasping a block lying off its resting height fails at once with a reason."""
    world = MujocoWorld(Layout("lifted", (BlockSpec("b1", 0.0, 0.0), BlockSpec("b2", 0.3, 0.0))))
    adr = world.robot.jmap.block_qpos["b2"]
    world.data.qpos[adr + 2] += 0.2  # held in the air for this check (no physics step)
    world.start(Action("*grasp", ("b2", "g-right", "cube")))
    status = world.status()
    assert status.status is Status.FAILED and "not on the table" in status.reason


def test_move_hand_turns_at_yaw_rate():
    """MoveHand's yaw target turns by at most yaw_rate * dt per tick, then reaches the goal
    (a step change of yaw whipped the arm and knocked neighbours: letter-i from scattered)."""
    world = MujocoWorld(Layout("yaw", (BlockSpec("b1", 0.3, 0.2),)))
    robot, dt = world.robot, world.config.control_dt
    p = robot.hand_cmd.translation.copy()
    move = MoveHand("turn", point(*p), yaw=np.pi / 2)
    yaws, result = [], None
    for _ in range(500):
        result = move.tick(robot, dt)
        yaws.append(move.point_yaw)
        robot.apply()
        world.advance()
        if result[0] is not Status.ONGOING:
            break
    assert result[0] is Status.SUCCEEDED, result
    assert np.max(np.abs(np.diff(yaws))) <= MoveHand.yaw_rate * dt + 1e-12
    assert yaws[-1] == pytest.approx(np.pi / 2)


def test_ik_error_is_a_failed_status(monkeypatch):
    """An IK exception inside a running action ends it FAILED with the reason, the robot
    holding still; it does not escape advance()."""
    from pink.exceptions import PinkError

    from robot import actions
    from robot.primitives import Primitive

    class Infeasible(Primitive):
        def step(self, robot, dt):
            raise PinkError("QP infeasible")

    monkeypatch.setitem(actions.REGISTRY, "*grasp", lambda robot, layout, args: Infeasible())
    world = MujocoWorld(Layout("ik", (BlockSpec("b1", 0.0, 0.0),)))
    world.start(Action("*grasp", ("b1", "g-right", "cube")))
    world.advance()
    status = world.status()
    assert status.status is Status.FAILED and "IK failed (QP infeasible)" in status.reason
