"""The friction grasp lowers a block with its double jaw's fingertips past the neighbours in
line with it (robot.actions._past_neighbours): a neighbour standing out of the gripped
face's plane had its top edge under a fingertip, which came down on it, and the block slipped
out of the jaws (letter T, random layout 2: 4.5 mm off, not built); and a release's last
descent the IK holds a fraction of a millimetre off, at the torso's pitch limit, lets go
there (letter U from scattered: 0.5 mm short of 0.3, then a cascade of failed grasps)."""

from __future__ import annotations

import math
import random

import mujoco
import numpy as np
import pytest

from domains.blocks.layout import BlockSpec, Layout
from experiments.letter_episode import knowledge, letter_concept, random_layout, run, scattered
from robot import actions
from robot.fingers import DOUBLE_SPAN, MARGIN
from robot.world import MujocoConfig, MujocoWorld

W = 0.05
FRICTION = MujocoConfig(grasp="friction")


def _robot(blocks):
    """A friction robot with blocks at (x, y, turn [rad]); b0 far away is the one held."""
    specs = [BlockSpec("b0", 0.3, -0.2)] + [BlockSpec(f"b{i + 1}", x, y)
                                            for i, (x, y, _) in enumerate(blocks)]
    layout = Layout("cell", tuple(specs))
    robot = MujocoWorld(layout, FRICTION).robot
    m, d = robot.model, robot.data
    for i, (_, _, turn) in enumerate(blocks):
        adr = m.jnt_qposadr[m.body(f"b{i + 1}").jntadr[0]]
        d.qpos[adr + 3:adr + 7] = (math.cos(turn / 2), 0.0, 0.0, math.sin(turn / 2))
    mujoco.mj_forward(m, d)
    return robot, layout


def _sampled(blocks, yaw: float) -> float:
    """_standing_out by brute force: points along every edge of the neighbours centred within
    half a width of the jaw axis, inside the fingertips' span, furthest along the double
    jaw's side (gripper +y), less half a width; for a cube at the origin."""
    c, s = math.cos(yaw), math.sin(yaw)
    span = DOUBLE_SPAN[1] + MARGIN
    best = -math.inf
    for ox, oy, turn in blocks:
        hx, hy = ox * c + oy * s, -ox * s + oy * c
        if abs(hy) >= W / 2 or abs(hx) >= span + W:
            continue
        rel = turn - yaw
        for t in np.linspace(-W / 2, W / 2, 801):
            for a, b in ((W / 2, t), (-W / 2, t), (t, W / 2), (t, -W / 2)):
                px = hx + a * math.cos(rel) - b * math.sin(rel)
                py = hy + a * math.sin(rel) + b * math.cos(rel)
                if abs(px) <= span:
                    best = max(best, py - W / 2)
    return best


def test_standing_out_is_the_neighbours_reach_past_the_gripped_face():
    """Flush neighbours in line reach the plane exactly; one moved or turned reaches past it
    by as much as its outline does inside the fingertips' span (brute force, 62 um steps,
    random cases);
    blocks along the jaw axis, or beyond the span, do not count."""
    z = Layout("x", ()).block_z()
    robot, _ = _robot([(W, 0.0, 0.0), (-W, 0.0, 0.0)])
    for yaw in (0.0, math.pi):
        assert actions._standing_out(robot, "b0", 0.0, 0.0, z, yaw, W) == pytest.approx(0.0)
    robot, _ = _robot([(0.0, W + 0.006, 0.0), (0.0, -W, 0.0), (W + DOUBLE_SPAN[1] + 0.01,
                                                                0.0, 0.0)])
    assert actions._standing_out(robot, "b0", 0.0, 0.0, z, 0.0, W) == -math.inf
    rng = random.Random(3)
    for _ in range(12):
        blocks = [(W * rng.choice((-1, 1)) + rng.uniform(0, 0.002), rng.uniform(-0.002, 0.002),
                   math.radians(rng.uniform(-4, 4)))]
        robot, _ = _robot(blocks)
        for yaw in (0.0, math.pi / 2, math.pi):
            got = actions._standing_out(robot, "b0", 0.0, 0.0, z, yaw, W)
            sampled = _sampled(blocks, yaw)  # the exact maximum is at most a step past it
            assert sampled - 1e-9 <= got <= sampled + 1e-5, (blocks, yaw)


def test_the_fingertips_span_follows_the_hand_off_the_blocks_centre():
    """A block held off-centre (a shifted grasp, or crept in the jaws): the double jaw's span
    is about the hand, so a neighbour in line beyond it counts only once the hand is shifted
    towards it."""
    robot, layout = _robot([(W + 0.04, 0.001, 0.0)])
    z = layout.block_z()
    assert actions._standing_out(robot, "b0", 0.0, 0.0, z, 0.0, W) == -math.inf
    assert actions._standing_out(robot, "b0", 0.0, 0.0, z, 0.0, W, 0.03) == pytest.approx(0.001)


def test_a_neighbour_off_line_sends_the_double_jaw_to_its_far_side():
    """A neighbour in line 1 mm off it: towards the double jaw, the hand is turned half round
    (the double jaw on the side where the neighbour is behind the gripped face's plane), the
    target unchanged; away from it, nothing changes. Turned 2 degrees (its near corner 0.87
    mm out on one side, its face at the plane where it leaves the fingertips' span on the
    other), the target moves PAST_CLEAR past it on the side needing the lesser move."""
    gap = actions.pregrasp_gap(W)
    robot, layout = _robot([(W, 0.001, 0.0)])
    z = layout.block_z()
    assert actions._past_neighbours(robot, layout, "b0", 0.0, 0.0, z, 0.0, W, gap) == \
        (0.0, 0.0, math.pi)
    robot, layout = _robot([(W, -0.001, 0.0)])
    assert actions._past_neighbours(robot, layout, "b0", 0.0, 0.0, z, 0.0, W, gap) == \
        (0.0, 0.0, 0.0)
    for turn in (2.0, -2.0):
        robot, layout = _robot([(W, 0.0, math.radians(turn))])
        out = {yaw: actions._standing_out(robot, "b0", 0.0, 0.0, z, yaw, W)
               for yaw in (0.0, math.pi)}
        assert max(out.values()) == pytest.approx(W / 2 * math.sin(math.radians(2)), abs=2e-5)
        assert min(out.values()) == pytest.approx(0.0, abs=2e-5)
        x, y, yaw = actions._past_neighbours(robot, layout, "b0", 0.0, 0.0, z, 0.0, W, gap)
        assert yaw == min(out, key=out.get) and x == pytest.approx(0.0, abs=1e-12)
        assert abs(y) == pytest.approx(out[yaw] + actions.PAST_CLEAR)
        assert actions._standing_out(robot, "b0", x, y, z, yaw, W) == pytest.approx(
            -actions.PAST_CLEAR)


def test_neighbours_standing_out_both_ways_move_the_target_the_lesser_way():
    """Neighbours in line on both sides of the cube, moved off line opposite ways (0.4 mm
    towards the double jaw at yaw 0, 0.2 mm towards it at yaw pi): the target moves PAST_CLEAR
    past the nearer, the double jaw on that side, and leaves the fingertips past both."""
    robot, layout = _robot([(W, 0.0004, 0.0), (-W, -0.0002, 0.0)])
    z = layout.block_z()
    x, y, yaw = actions._past_neighbours(robot, layout, "b0", 0.0, 0.0, z, 0.0, W,
                                         actions.pregrasp_gap(W))
    assert yaw == pytest.approx(math.pi)
    assert x == pytest.approx(0.0, abs=1e-12)
    assert y == pytest.approx(-(0.0002 + actions.PAST_CLEAR))
    assert actions._standing_out(robot, "b0", x, y, z, yaw, W) == pytest.approx(
        -actions.PAST_CLEAR)
    # a move past PAST_MAX is not made: the target stays
    robot, layout = _robot([(W, 0.003, 0.0), (-W, -0.003, 0.0)])
    assert actions._past_neighbours(robot, layout, "b0", 0.0, 0.0, z, 0.0, W,
                                    actions.pregrasp_gap(W)) == (0.0, 0.0, 0.0)


def test_ties_alternate_the_side_cell_by_cell():
    """A flush neighbour in line needs the same move either way: the double jaw takes the
    +y side in an even cell along x and the -y side in an odd one, so a row of blocks, each
    asked against the last one's place, zigzags by PAST_CLEAR instead of drifting by it per
    block."""
    gap = actions.pregrasp_gap(W)
    robot, layout = _robot([(W, 0.0, 0.0)])
    z = layout.block_z()
    x, y, yaw = actions._past_neighbours(robot, layout, "b0", 0.0, 0.0, z, 0.0, W, gap)
    assert (x, yaw) == (0.0, 0.0) and y == pytest.approx(actions.PAST_CLEAR)
    robot, layout = _robot([(0.0, y, 0.0)])
    x, y, yaw = actions._past_neighbours(robot, layout, "b0", W, y, z, 0.0, W, gap)
    assert x == W and yaw == pytest.approx(math.pi) and y == pytest.approx(0.0, abs=1e-12)


def test_a_drop_puts_the_double_jaw_on_the_free_side():
    """Dropped into a corner cell, a block tips towards the double jaw as it leaves the pads:
    the hand is turned half round where a neighbour in line is on that side (30 seeded corner
    drops: median 1.10 mm off, p90 1.92, against 0.47 and 0.69 with the double jaw on the
    free side); between neighbours on both sides, or with more room on the double jaw's,
    the yaw is kept."""
    robot, layout = _robot([(-W, 0.0, 0.0), (0.0, W + 0.0004, 0.0)])
    z = layout.block_z()
    assert actions._drop_yaw(robot, "b0", 0.0, 0.0, z, 0.0, W) == pytest.approx(math.pi)
    assert actions._drop_yaw(robot, "b0", 0.0, 0.0, z, math.pi, W) == math.pi
    # along x, the double jaw (at yaw pi/2 on -x) goes from the -x neighbour to the free +x
    assert actions._drop_yaw(robot, "b0", 0.0, 0.0, z, math.pi / 2, W) == pytest.approx(
        3 * math.pi / 2)
    robot, layout = _robot([(0.0, W + 0.0004, 0.0), (0.0, -W - 0.0004, 0.0)])
    assert actions._drop_yaw(robot, "b0", 0.0, 0.0, z, 0.0, W) == 0.0
    robot, layout = _robot([(0.0, W + 0.002, 0.0), (0.0, -W - 0.0004, 0.0)])
    assert actions._drop_yaw(robot, "b0", 0.0, 0.0, z, 0.0, W) == 0.0  # more room on +y


def test_a_drop_counts_a_diagonal_neighbour_on_the_double_jaws_side():
    """A diagonal neighbour's corner on the double jaw's side is what T random6's first drop
    struck: it counts as a neighbour on that side, with a hair's noise either way across
    the jaw axis (centred a width off it), and one beside the cube along the hand's x never
    does."""
    for dx in (W - 1e-5, W, W + 1e-5):
        robot, layout = _robot([(dx, W + 0.0004, 0.0)])
        z = layout.block_z()
        assert actions._drop_yaw(robot, "b0", 0.0, 0.0, z, 0.0, W) == pytest.approx(math.pi)
    robot, layout = _robot([(-W, 0.0, 0.0), (W, 0.0, 0.0)])
    for yaw in (0.0, math.pi):
        assert actions._drop_yaw(robot, "b0", 0.0, 0.0, z, yaw, W) == yaw


def test_alternating_cells_do_not_fall_on_layout_grids():
    """Cells along a row alternate for blocks a width apart wherever the row starts; rows on
    a 5 mm grid (random layouts, letters anchored on their blocks) are never within 2.5 mm of
    a cell's edge, so placement noise does not decide the side."""
    for start in np.arange(-0.6, 0.6, 0.005):
        for noise in (-5e-4, 0.0, 5e-4):
            sides = [actions._alternate(start + k * W + noise, 0.0, 0.0, W) for k in range(5)]
            assert sides == [sides[0], 1 - sides[0]] * 2 + [sides[0]], (start, noise)
            same = actions._alternate(start - noise, 0.0, 0.0, W)
            assert same == sides[0], (start, noise)
    # along y (the hand turned a quarter), the same
    ys = [actions._alternate(0.0, 0.1 + k * W, math.pi / 2, W) for k in range(4)]
    assert ys[0] != ys[1] and ys[0] == ys[2] and ys[1] == ys[3]


def test_a_lowered_release_keeps_off_neighbours_outlines(monkeypatch):
    """The friction grasp's lowered release: the target asked touching a neighbour is moved
    LOWER_GAP off it, and off a turned neighbour's outline (the square that bounds it: its
    corner stands into the cell), before the double jaw's move (_past_neighbours)."""
    seen: list[tuple[float, float]] = []

    def past(robot, layout, block, x, y, z, yaw, w, gap, shift=0.0):
        seen.append((x, y))
        return x, y, yaw

    monkeypatch.setattr(actions, "_past_neighbours", past)
    monkeypatch.setattr(actions, "_held_shift", lambda robot, block: 0.0)  # held centred
    z = Layout("x", ()).block_z()
    for turn in (0.0, math.radians(2.0)):
        robot, layout = _robot([(0.1, 0.0, turn)])
        robot.held = lambda: "b0"  # as if grasped: the release is planned, not run
        seen.clear()
        chain = actions.release(robot, layout, ("b0", 0.1 - W, 0.0, z, "table"))
        assert not isinstance(chain, str), chain
        reach = W / 2 * (1 + math.cos(turn) + math.sin(turn))
        assert seen == [(pytest.approx(0.1 - reach - actions.LOWER_GAP), pytest.approx(0.0))]


@pytest.mark.slow
@pytest.mark.parametrize("letter,seed", [("t", 2), ("u", -1)])
def test_friction_letters_that_failed_are_built(letter, seed):
    """letter T on random layout 2 (a fingertip came down on a neighbour standing out of
    line) and U from scattered (a release 0.5 mm short at the torso's limit, then grasps
    stopped on neighbours) with the friction grasp: built, the kinematic move counts."""
    k = knowledge()
    n = len(letter_concept(k, letter).head.args)
    layout = random_layout(n, seed) if seed >= 0 else scattered(n)
    kinematic = run(letter, layout, "kinematic", k=k)
    episode = run(letter, layout, "mujoco", k=k, mujoco_config=FRICTION)
    assert episode.ok(), (episode.placement_error, episode.failed_actions)
    assert episode.moves == kinematic.moves
