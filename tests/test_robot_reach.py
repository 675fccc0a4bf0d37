"""Hand yaws and release heights the robot can carry out (held-out random layouts in MuJoCo
with the weld grasp (the default then) once fell short of the kinematic world's move counts: a hand
turned half around stalled on the arm's joint limits, a turn after walking around the table
went the arm's long way, a block dropped a block's height into a cell rested 3.8 mm off),
and how the jaws open and drop a block beside neighbours they would touch."""

from __future__ import annotations

import math
import random
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from domains.blocks.layout import BlockSpec, Layout
from experiments.letter_episode import knowledge, letter_concept, random_layout, run
from icarus.env import Status
from robot import actions
from robot.fingers import clear_yaw, hits
from robot.primitives import MoveHand, _turn, _wrap, hand_yaw, point
from robot.scene import SceneConfig
from robot.world import MujocoConfig, MujocoWorld

W = 0.05
GAP = actions.pregrasp_gap(W)
WELD = MujocoConfig(grasp="weld")  # these tests are of the weld's planning (collisions on)
WELD_OFF = MujocoConfig(grasp="weld", scene=SceneConfig(collisions=False))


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
    yaw = actions.jaw_plan(robot, 0.0, 0.0, z, math.pi / 2, "b1", W)[0]
    return actions._release_gap(robot, "b1", 0.0, 0.0, z, yaw, W)


def test_release_height_follows_the_robot_collisions():
    """Fingertips that touch blocks (the default) let go above the neighbours' tops; a robot
    without collisions lowers the block into the cell as far as any other."""
    assert _gap(WELD_OFF) == actions.RELEASE_GAP
    assert _gap(WELD) == _gap(MujocoConfig(grasp="weld", scene=SceneConfig(collisions=True))) \
        > W / 2


@pytest.mark.slow
def test_letter_h_random6_reaches_the_kinematic_moves():
    """letter-h on random6 in MuJoCo (weld): b9 once dropped into its cell between b2 and b11,
    rested 3.8 mm off (a failed release, one move short, 2.96 mm letter error)."""
    k = knowledge()
    layout = random_layout(len(letter_concept(k, "h").head.args), 6)
    kinematic = run("h", layout, "kinematic", k=k)
    episode = run("h", layout, "mujoco", k=k, mujoco_config=WELD)
    assert episode.ok() and not episode.failed_actions, episode.failed_actions
    assert episode.moves == kinematic.moves


def _robot(blocks, collisions=True):
    layout = Layout("cell", tuple(BlockSpec(f"b{i + 1}", x, y) for i, (x, y) in enumerate(blocks)))
    return MujocoWorld(layout, MujocoConfig(grasp="weld",
                                            scene=SceneConfig(collisions=collisions))).robot, \
        layout.block_z()


def test_jaws_open_less_beside_a_neighbour_they_would_touch():
    """b1 at the origin, a neighbour 30 mm off its +x face and one touching its +y face
    (letter-t, random8: the grasp of b5 stopped 3.4 mm short, a fingertip on b4): opened
    6 mm either side, every reachable yaw puts a fingertip on one of them; opened 2.5 mm,
    the yaw with the jaws along x clears both. Without robot collisions the jaws open as
    wide as ever."""
    robot, z = _robot([(0.0, 0.0), (W + 0.030, 0.0), (0.0, W), (0.4, -0.2)])
    others = [(W + 0.030, 0.0), (0.0, W), (0.4, -0.2)]
    assert all(hits(k * math.pi / 2, 0.0, 0.0, GAP, others, W) for k in (0, 1, -1))
    yaw, gap, shift = actions.jaw_plan(robot, 0.0, 0.0, z, math.pi / 2, "b1", W)
    assert gap == pytest.approx(W + 2 * actions.PREGRASP_CLEARS[-1]) and shift == 0.0
    assert not hits(yaw, 0.0, 0.0, gap, others, W)
    loose, _ = _robot([(0.0, 0.0), (W + 0.030, 0.0), (0.0, W), (0.4, -0.2)], collisions=False)
    assert actions.jaw_plan(loose, 0.0, 0.0, z, math.pi / 2, "b1", W)[1] == GAP


def test_drop_target_keeps_off_a_turned_neighbour():
    """A target touching a neighbour turned 3 degrees (whose corners stand 1.3 mm out of its
    cell) is moved clear of the square bounding it; a dropped block's target to DROP_GAP."""
    robot, z = _robot([(0.0, 0.0), (0.3, -0.2)])
    m, d = robot.model, robot.data
    adr = m.jnt_qposadr[m.body("b1").jntadr[0]]
    turn = math.radians(3.0)
    d.qpos[adr + 3:adr + 7] = (math.cos(turn / 2), 0.0, 0.0, math.sin(turn / 2))
    mujoco.mj_forward(m, d)
    reach = W / 2 * (1 + math.cos(turn) + math.sin(turn))
    x, y = actions._beside(robot, "b2", W + 1e-4, 0.0, z, W)
    assert x == pytest.approx(reach + actions.TOUCH_GAP) and y == 0.0
    x, _ = actions._beside(robot, "b2", W + 1e-4, 0.0, z, W, actions.DROP_GAP,
                           -actions.DROP_GAP)
    assert x == pytest.approx(reach + actions.DROP_GAP)
    # a block the turned neighbour's corners do not reach is left where it was asked, and
    # so is one diagonal to it (its bounding square overlaps that cell by 1.3 mm, it does not)
    assert actions._beside(robot, "b2", reach + 0.002, 0.0, z, W) == (reach + 0.002, 0.0)
    assert actions._beside(robot, "b2", W, W, z, W) == (W, W)
    assert not actions._overlaps(robot, "b2", W, W, z, W)


def test_grasp_beside_the_double_jaw_shifts_the_hand():
    """b1 70 mm from a column of blocks along y (letter-f, random6: the grasp of b7 beside
    the F's stem pushed a stem block 3 mm): with the jaws along y the fingertips reach the
    column, with the jaws along x the 96 mm wide double jaw's corners do, at any opening;
    shifted 6 mm along the column the hand clears it."""
    others = [(0.0701, 0.0799), (0.0702, 0.0296), (0.07, -0.0207), (0.07, -0.0712)]
    robot, z = _robot([(0.0, 0.0), *others])
    for clear in actions.PREGRASP_CLEARS:
        assert all(hits(k * math.pi / 2, 0.0, 0.0, W + 2 * clear, others, W)
                   for k in (0, 1, -1))
    yaw, gap, shift = actions.jaw_plan(robot, 0.0, 0.0, z, math.pi / 2, "b1", W,
                                       actions.GRASP_SHIFTS)
    assert abs(shift) == actions.SMALL_SHIFT and gap == GAP
    assert not hits(yaw, 0.0, 0.0, gap, others, W, shift)


def test_grasp_beside_a_neighbour_off_a_side_shifts_the_hand_far():
    """h/u random5: b4's neighbour 10 mm off its side and 30 mm along it. The jaws across it
    leave 10 mm; along it, the 96 mm wide double jaw's corner overlaps it at every opening
    and small shift, and the half turn that would put the single fingertip there is out of
    the arm's reach: only the hand 15 mm off-centre, away from it, clears it (the block held
    by the weld where the jaws closed on it). Small shifts come first at every opening."""
    others = [(-0.06, -0.03)]
    robot, z = _robot([(0.0, 0.0), *others])
    yaw, gap, shift = actions.jaw_plan(robot, 0.0, 0.0, z, -math.pi / 2, "b1", W,
                                       actions.GRASP_SHIFTS)
    assert abs(shift) == 0.015 and not hits(yaw, 0.0, 0.0, gap, others, W, shift)
    assert gap == GAP
    order = actions._jaw_options(actions.GRASP_SHIFTS)
    small = [p for p in order if abs(p[1]) <= actions.SMALL_SHIFT]
    assert order[:len(small)] == small and order[0] == (actions.PREGRASP_CLEAR, 0.0)
    assert actions.jaw_plan(robot, 0.0, 0.0, z, math.pi / 2, "b1", W)[2] == 0.0


@pytest.mark.slow
def test_letter_f_random6_with_collisions_reaches_the_kinematic_moves():
    """letter-f on random6 with robot collisions (weld): b4, dropped into its cell beside the
    stem (every yaw put a fingertip on a neighbour), was let go with its bottom edge against
    a neighbour, spun 7 degrees as it fell and rested 4.5 mm off (a failed release, the
    letter 6.6 mm off); b7's grasp beside the stem pushed a stem block 3 mm."""
    k = knowledge()
    layout = random_layout(len(letter_concept(k, "f").head.args), 6)
    kinematic = run("f", layout, "kinematic", k=k)
    episode = run("f", layout, "mujoco", k=k,
                  mujoco_config=WELD)
    assert episode.ok() and not episode.failed_actions, episode.failed_actions
    assert episode.moves == kinematic.moves
    assert episode.placement_error < 0.002 and episode.drift < 0.001


def test_drop_target_between_opposite_neighbours_overlaps_neither():
    """A cell between neighbours exactly a width away on either side (a letter's grid): kept
    DROP_GAP off the one, the target would overlap the other; it keeps the touching target.
    With room to spare it is DROP_GAP off the one it was asked against."""
    robot, z = _robot([(-W, 0.0), (W, 0.0), (0.3, -0.2)])
    layout = Layout("cell", (BlockSpec("b1", -W, 0.0), BlockSpec("b2", W, 0.0),
                             BlockSpec("b3", 0.3, -0.2)))
    x, y = actions._drop_target(robot, layout, "b3", (0.0, 0.0), (0.0, 0.0), z)
    assert (x, y) == (0.0, 0.0) and not actions._overlaps(robot, "b3", x, y, z, W)
    assert actions._overlaps(robot, "b3", 0.0005, 0.0, z, W)
    wide, z = _robot([(-W, 0.0), (W + 0.003, 0.0), (0.3, -0.2)])
    x, _ = actions._drop_target(wide, layout, "b3", (0.0, 0.0), (0.0, 0.0), z)
    assert x == pytest.approx(actions.DROP_GAP)


def test_friction_grasp_keeps_the_half_turn_and_turns_the_arm_back():
    """The friction grasp chooses among all four yaws (as measured: with the weld's three,
    letters it had built from random layouts were not built again) and turns the way that
    leaves the arm least twisted (robot.primitives._untwisting); the weld keeps the three
    yaws the arm reaches. Here, on the +y side with the hand turned a quarter past its
    default, a goal a quarter the other side is turned back through the default (the shorter
    way in the world, taken before, would have twisted the arm three quarters)."""
    b8 = (-0.2945, 0.0551)
    h4 = [(x - b8[0], y - b8[1]) for x, y in (
        (-0.4449, 0.135), (-0.4451, 0.0849), (-0.4447, 0.0348), (-0.3458, 0.0329),
        (-0.3448, 0.0848), (-0.3951, 0.085), (-0.345, 0.1852), (-0.3449, 0.135))]
    layout = Layout("h4", tuple(BlockSpec(f"b{i + 1}", x, y)
                                for i, (x, y) in enumerate([(0.0, 0.0), *h4])))
    z = layout.block_z()
    friction = MujocoWorld(layout, MujocoConfig(grasp="friction")).robot
    weld = MujocoWorld(layout, WELD).robot
    yaw = actions.jaw_plan(friction, 0.0, 0.0, z, math.pi / 2, "b1", W)[0]
    assert abs(_wrap(yaw - math.pi)) < 1e-9  # the half turn touches the fewest
    yaw = actions.jaw_plan(weld, 0.0, 0.0, z, math.pi / 2, "b1", W, actions.GRASP_SHIFTS)[0]
    assert abs(_wrap(yaw)) <= math.pi / 2 + 1e-9
    held = SimpleNamespace(base_cmd=np.array([0.0, 0.0, -math.pi / 2]), jaws=object(),
                           twist=None)
    assert _turn(held, -1.515, -3 * math.pi / 2) == pytest.approx(-math.pi / 2 - (math.pi - 1.515))


@pytest.mark.parametrize("twist", [math.pi, -math.pi])
def test_a_half_turned_hand_turns_back_the_way_it_came(twist):
    """E random8 (friction): the hand half turned for a release (its yaw read 180 or
    -179.99 degrees), sent back to its default yaw by the shorter way in the world, turned
    on; shoulder, elbow and wrist ended on their joint limits and every action after failed 6
    cm short. The arm's twist is kept unwrapped, and the hand turns back the way it came,
    whichever way the yaw reads."""
    base = np.array([0.0, 0.0, math.pi / 2])  # default hand yaw 0
    for reading in (math.pi - 1e-9, -math.pi + 1e-9):
        held = SimpleNamespace(base_cmd=base, jaws=object(), twist=twist)
        assert _turn(held, reading, 0.0) == pytest.approx(-twist, abs=1e-6)
    fresh = SimpleNamespace(base_cmd=base, jaws=object(), twist=None)
    for noise in (0.0, 1e-4, -1e-4):  # a goal square to a block: a half turn give or take
        assert _turn(fresh, 0.0, math.pi + noise) == pytest.approx(math.pi + noise)  # the
        # way the arm reaches, whichever side of pi the goal falls
        half = SimpleNamespace(base_cmd=base, jaws=object(), twist=math.pi)
        assert _turn(half, math.pi, math.pi + noise) == pytest.approx(noise)  # not round
    quarter = SimpleNamespace(base_cmd=base, jaws=object(), twist=math.pi / 2)
    assert _turn(quarter, math.pi / 2, math.pi) == pytest.approx(math.pi / 2)  # on, not back
    assert _turn(quarter, math.pi / 2, -math.pi / 2) == pytest.approx(-math.pi)  # through 0


def test_the_arm_twist_follows_the_hand_turns():
    """In the friction world the hand turned half round and back: the twist the robot keeps
    (robot.Robot.twist) goes to a half turn and back to none, and the hand reaches both."""
    world = MujocoWorld(Layout("twist", (BlockSpec("b1", 0.3, 0.2),)), MujocoConfig(grasp="friction"))
    robot, dt = world.robot, world.config.control_dt
    p = robot.hand_cmd.translation.copy()
    for yaw, twist in ((math.pi, math.pi), (0.0, 0.0)):
        move, result = MoveHand("turn", point(*p), yaw=yaw), None
        for _ in range(2000):
            result = move.tick(robot, dt)
            robot.apply()
            world._tick()
            if result[0] is not Status.ONGOING:
                break
        assert result[0] is Status.SUCCEEDED, result
        assert robot.twist == pytest.approx(twist, abs=1e-9)
        assert abs(_wrap(robot.hand_yaw() - yaw)) < 0.02
