"""Hand yaws and release heights the robot can carry out (held-out random layouts in MuJoCo
with the default weld grasp once fell short of the kinematic world's move counts: a hand
turned half around stalled on the arm's joint limits, a turn after walking around the table
went the arm's long way, a block dropped a block's height into a cell rested 3.8 mm off)."""

from __future__ import annotations

import math
import random
from types import SimpleNamespace

import numpy as np
import pytest

from domains.blocks.layout import BlockSpec, Layout
from experiments.letter_episode import knowledge, letter_concept, random_layout, run
from robot import actions
from robot.fingers import clear_yaw, hits
from robot.primitives import _turn, _wrap, hand_yaw
from robot.scene import SceneConfig
from robot.world import MujocoConfig, MujocoWorld

W = 0.05
GAP = actions.pregrasp_gap(W)


def test_clear_yaw_never_turns_the_hand_half_around():
    """Whatever the neighbours, the chosen yaw is at most a quarter turn from the default,
    even where the half turn would touch fewest of them (letter-h, random4: b8 between
    blocks on its -x side, every reachable yaw touches two, the half turn one)."""
    b8 = (-0.2945, 0.0551)
    h4 = [(x - b8[0], y - b8[1]) for x, y in (
        (-0.4449, 0.135), (-0.4451, 0.0849), (-0.4447, 0.0348), (-0.3458, 0.0329),
        (-0.3448, 0.0848), (-0.3951, 0.085), (-0.345, 0.1852), (-0.3449, 0.135))]
    assert hits(math.pi, 0.0, 0.0, GAP, h4, W) < min(
        hits(k * math.pi / 2, 0.0, 0.0, GAP, h4, W) for k in (0, 1, -1))
    rng = random.Random(7)
    cases = [h4] + [[(rng.choice((-1, 0, 1)) * W * rng.uniform(1.0, 1.1),
                      rng.choice((-1, 0, 1)) * W * rng.uniform(1.0, 1.1)) for _ in range(3)]
                    for _ in range(300)]
    for others in cases:
        for first in (0.0, -math.pi, math.pi / 2):
            yaw = clear_yaw(first, 0.0, 0.0, GAP, others, W)
            assert abs(_wrap(yaw - first)) <= math.pi / 2 + 1e-9, (others, first)


def _relative_path(base_yaw: float, yaw: float, goal: float) -> np.ndarray:
    """The hand yaw relative to its default for the base along a turn from yaw to goal."""
    turn = _turn(SimpleNamespace(base_cmd=np.array([0.0, 0.0, base_yaw])), yaw, goal)
    ref = hand_yaw(base_yaw)
    return _wrap(yaw - ref) + np.linspace(0.0, turn, 50)


def test_turn_never_passes_behind_the_arm():
    """After walking to the +y side (base yaw -pi/2, default hand yaw -pi) with the arm's
    posture of the -y side, a goal just over half a turn away the shorter way in the world
    (letter-e, random7: b3 released at y 0.19) is turned the arm's way, through its default;
    a short turn within the arm's range stays the shorter way."""
    path = _relative_path(-math.pi / 2, -1.515, -3 * math.pi / 2)
    assert np.all(np.abs(path) < math.pi)
    assert path[-1] == pytest.approx(-math.pi / 2)
    assert _turn(SimpleNamespace(base_cmd=np.array([0.0, 0.0, math.pi / 2])), 0.1, -0.2) \
        == pytest.approx(-0.3)


def _gap(config: MujocoConfig) -> float:
    """Release height over a cell between two neighbours along x (the fingertips can clear
    neither) with diagonal neighbours on both jaws' sides."""
    layout = Layout("cell", (BlockSpec("b1", 0.3, -0.2), BlockSpec("b2", -0.05, 0.0),
                             BlockSpec("b3", 0.05, 0.0), BlockSpec("b4", -0.05, 0.05),
                             BlockSpec("b5", -0.05, -0.05)))
    robot = MujocoWorld(layout, config).robot
    z = layout.block_z()
    yaw = actions.jaw_yaw(robot, 0.0, 0.0, z, math.pi / 2, "b1", W)
    return actions._release_gap(robot, "b1", 0.0, 0.0, z, yaw, W)


def test_release_height_follows_the_robot_collisions():
    """Fingertips that touch blocks let go above the neighbours' tops; a robot without
    collisions (the default weld grasp) lowers the block into the cell as far as any other."""
    assert _gap(MujocoConfig()) == actions.RELEASE_GAP
    high = _gap(MujocoConfig(scene=SceneConfig(collisions=True)))
    assert high > W / 2


@pytest.mark.slow
def test_letter_h_random6_reaches_the_kinematic_moves():
    """letter-h on random6 in MuJoCo (weld): b9 once dropped into its cell between b2 and b11,
    rested 3.8 mm off (a failed release, one move short, 2.96 mm letter error)."""
    k = knowledge()
    layout = random_layout(len(letter_concept(k, "h").head.args), 6)
    kinematic = run("h", layout, "kinematic", k=k)
    episode = run("h", layout, "mujoco", k=k)
    assert episode.ok() and not episode.failed_actions, episode.failed_actions
    assert episode.moves == kinematic.moves
