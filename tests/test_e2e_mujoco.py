"""End-to-end agent episodes in MuJoCo (slow): the letters the kinematic world builds, built
by the humanoid with the same move counts, every block on its spot, nothing knocked."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from experiments import letters
from experiments.letters import TOL, partial_l, run, scattered
from icarus.agent import SolverConfig
from icarus.env import Action
from robot.config import MujocoConfig, SceneConfig

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def knowledge():
    return letters.knowledge()


@pytest.fixture(scope="module")
def partial_t(knowledge):
    """The paper's Fig. 4 task: a T from the partial L, extended solver, in both worlds."""
    return (run("t", partial_l(), "mujoco", k=knowledge),
            run("t", partial_l(), "kinematic", k=knowledge))


def test_partial_l_t_in_three_moves(partial_t):
    """The T is built in exactly 3 moves, as in the kinematic world, with no failed action."""
    mj, kin = partial_t
    assert mj.success, mj.failure_reason
    assert mj.moves == 3 == kin.moves
    assert mj.failed_actions == ()


def test_partial_l_t_blocks_on_ideal_grid(partial_t, knowledge):
    """Every block of the final T binding is within 3 mm of its grid spot off the anchor."""
    mj, _ = partial_t
    assert sorted(mj.binding) == [f"b{i}" for i in range(1, 8)]
    assert mj.placement_error < TOL, f"{mj.placement_error * 1000:.2f} mm"


def test_partial_l_t_nothing_knocked_or_off_table(partial_t):
    """Blocks the agent never moved stay within 3 mm of their start; none leaves the table."""
    mj, _ = partial_t
    assert mj.drift < TOL, f"{mj.drift * 1000:.2f} mm"
    assert mj.off_table == ()


KNOCK_TOL = 0.001  # [m] how far a block may be moved by an action that is not about it


def watch_knocks(world, agent, knocked: dict[str, float]) -> None:
    """Record in ``knocked`` the largest (x, y) displacement [m] of each block, at any control
    tick, from where it rested when it was last the block of an action (or at the start),
    while it is neither held nor the block of the running action: what a neighbour's grasp,
    carry or placement did to it."""
    robot = world.robot
    rest = {b: robot.block(b)[:2].copy() for b in robot.blocks}

    def on_tick(t, state, ctrl):
        status = world.status()
        busy = str(status.action.args[0]) if status.status.name == "ONGOING" else None
        for b in robot.blocks:
            xy = robot.block(b)[:2]
            if b == busy or b == robot.held():
                rest[b] = xy.copy()
            else:
                knocked[b] = max(knocked.get(b, 0.0), float(np.linalg.norm(xy - rest[b])))

    world.on_tick = on_tick


# The original solver unstacks the L: its corner block b2 has b1 touching it on -x and b3 on
# -y, so every hand yaw puts a fingertip between face-touching cubes, which no gripper of
# this shape fits. The regression tests below are of the arm and the weld (the weld turning
# a block, the lift swinging it), so they run with the robot passing through blocks;
# test_original_solver_partial_l_with_collisions_ends_with_a_reason runs it solid.
NO_COLLISIONS = MujocoConfig(grasp="weld", scene=SceneConfig(collisions=False))


@pytest.fixture(scope="module")
def original_partial_t(knowledge):
    """The original solver, grounding by name, on the partial L: a long chain of moves along
    the stem of face-touching blocks at x = 0 (9 moves in the kinematic world)."""
    solver = SolverConfig("original", "name")
    knocked: dict[str, float] = {}
    mj = run("t", partial_l(), "mujoco", k=knowledge, solver=solver, max_cycles=400,
             on_world=lambda world, agent: watch_knocks(world, agent, knocked),
             mujoco_config=NO_COLLISIONS)
    kin = run("t", partial_l(), "kinematic", k=knowledge, solver=solver, max_cycles=400)
    return mj, kin, knocked


def test_original_solver_partial_l_same_moves_as_kinematic(original_partial_t):
    """Regression: grasping a block from between face-touching neighbours (the weld turning it
    a quarter turn, the lift swinging it sideways) knocked the stem and threw a block off the
    table, so the MuJoCo run failed after 11 moves where the kinematic world needs 9."""
    mj, kin, _ = original_partial_t
    assert kin.success and kin.moves == 9
    assert mj.success, mj.failure_reason
    assert mj.moves == kin.moves
    assert mj.failed_actions == ()


def test_original_solver_partial_l_nothing_knocked(original_partial_t):
    """No block leaves the table, blocks never released stay within 3 mm, and no action moves
    a block it is not about by more than 1 mm."""
    mj, _, knocked = original_partial_t
    assert mj.off_table == ()
    assert mj.drift < TOL, f"{mj.drift * 1000:.2f} mm"
    worst = max(knocked, key=knocked.get)
    assert knocked[worst] < KNOCK_TOL, f"{worst} knocked {knocked[worst] * 1000:.2f} mm"


def test_original_solver_partial_l_with_collisions_ends_with_a_reason(knowledge):
    """With the robot solid, the original solver's grasp of the corner block b2 stops on its
    neighbours: the run ends built or with a stated reason, the failure perceived (a FAILED
    status naming the action), no block off the table."""
    solver = SolverConfig("original", "name")
    mj = run("t", partial_l(), "mujoco", k=knowledge, solver=solver, max_cycles=400,
             mujoco_config=MujocoConfig(scene=SceneConfig(collisions=True)))
    assert mj.success or mj.failure_reason
    assert mj.success or any("*grasp" in f for f in mj.failed_actions), mj.failed_actions
    assert mj.off_table == ()


def test_ideal_offsets_of_t(knowledge):
    """The T's ideal spots, off ?block1: the bar to -x, the stem down from ?block2."""
    w = 0.05
    got = letters.ideal_offsets(letters.letter_concept(knowledge, "t"), w)
    want = [(0, 0), (-w, 0), (-2 * w, 0), (-w, -w), (-w, -2 * w), (-w, -3 * w), (-w, -4 * w)]
    assert np.allclose(got, want)


@pytest.mark.parametrize("letter", ["t", "i", "l", "f", "e", "h", "u"])
def test_letter_from_scattered(letter, knowledge):
    """Each shipped letter is built from scattered blocks with the kinematic move count."""
    n = len(letters.letter_concept(knowledge, letter).head.args)
    kin = run(letter, scattered(n), "kinematic", k=knowledge)
    mj = run(letter, scattered(n), "mujoco", k=knowledge)
    assert kin.success and mj.success, mj.failure_reason
    assert mj.moves == kin.moves
    assert mj.ok(), letters.table([mj])


def test_occupied_release_target_is_a_failed_status(knowledge):
    """A block dropped onto the first release target makes that *release FAILED: the agent
    sees the reason and carries on to an end (built or with a reason), no exception."""

    def hook(world, agent):
        start = world.start

        def start_and_block(action: Action) -> None:
            started.append(action)
            if action.name == "*release" and not hooked:
                hooked.append(action)
                x, y = float(action.args[1]), float(action.args[2])
                adr = world.robot.jmap.block_qpos["b7"]
                world.data.qpos[adr:adr + 3] = (x, y, world.layout.block_z())
                mujoco.mj_forward(world.model, world.data)
            start(action)

        world.start = start_and_block

    hooked: list[Action] = []
    started: list[Action] = []
    ep = run("t", partial_l(), "mujoco", k=knowledge, on_world=hook, max_cycles=400)
    assert hooked and hooked[0].args[0] != "b7"
    assert any("occupied by block b7" in f for f in ep.failed_actions), ep.failed_actions
    assert started[-1] is not hooked[0]  # the agent went on acting after the failure
    assert ep.success or ep.failure_reason
