"""The action registry: ICARUS action name → controller factory.

A factory takes the robot, the layout and the action arguments and returns either a
:class:`robot.primitives.Primitive` (the action's controller) or a string: the reason the
action fails at once (bad arguments, unreachable target, nothing held, ...). An unregistered
name raises :class:`icarus.errors.ActionError` listing the registered ones.

Where the base stands (world frame, metres): on the −y side of the table facing +y (yaw
pi/2) with the grasp point ``FORWARD`` ahead and ``LATERAL`` to the robot's right, at least
``EDGE`` from the table edge; targets further than ``MAX_FORWARD`` from the −y side are
approached from the +y side, walking around the nearer end of the table.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from domains.blocks.layout import REST_SLACK, TABLE_SLACK, Layout, off_table, out_of_reach
from icarus.env import Status, Value
from icarus.errors import ActionError

from .control import GRIPPER_OPEN, Robot
from .fingers import (
    DOUBLE_SPAN,
    FINGER_BELOW,
    FRICTION_TURNS,
    MARGIN,
    REACHABLE_TURNS,
    angle_for,
    clear_yaw,
    hits,
)
from .primitives import (
    DONE,
    Approach,
    Chain,
    Grip,
    MoveHand,
    Primitive,
    SetGripper,
    Settle,
    hand_yaw,
    placing,
    point,
)

FORWARD = 0.45  # [m] grasp point ahead of the base
LATERAL = 0.20  # [m] grasp point to the right of the base
EDGE = 0.15  # [m] least distance from the base to the table edge
MAX_FORWARD = 0.60  # [m] furthest grasp point ahead of the base
AROUND = 0.7  # [m] clearance beyond the table's end when walking around it
PRE = 0.08  # [m] approach height of the block centre above its final height
CARRY = 0.12  # [m] carry height of the block centre above the table top
SLOW = 0.06  # [m] last part of a descent, at SLOW_SPEED (starts above neighbours' tops)
SLOW_SPEED = 0.04  # [m/s]
GRASP_SLOW = 0.01  # [m] last part of a grasp descent at SLOW_SPEED (the fingers collide with
#                    nothing, so only the block's own contact matters)
CLEAR = 0.055  # [m] a block lifted this far has its bottom above its neighbours' tops
LIFT_SPEED = 0.05  # [m/s] of a grasped block while it is still beside its neighbours
SLOW_ACCEL = 0.25  # [m/s^2] of moves beside neighbours (a jerk swings the block into them)
RELEASE_GAP = 0.0015  # [m] the block is let go this far above its resting height
DROP_CLEAR = 0.002  # [m] between a dropped block's bottom and its neighbours' tops when let go
FRICTION_CLEAR = 0.003  # [m] between the fingertips and the neighbours' tops (friction drop)
# [m] the friction grasp's grasp point above the block's centre: closing on the centre, the
# jaws' inner links came down on the cube's top edges (0.9-1.2 N each, four times the
# fingertips' own force: tests/test_robot_grasp_contacts.py), so the block was held by its
# edges, crept up to 11 mm in the jaws on a walk round the table, leaned 0.8 degrees and was
# kicked as they opened (dropped into a cell between neighbours: 2.3 mm off, median); 4 mm
# up, the links still pressed on it; 6 mm up, only the fingertips touch it
FRICTION_RAISE = 0.006
# [m] a target overlapping a neighbour by less is moved against it (a target computed from
# percepts within the default 5 mm tolerance, e.g. noisy ones); more is an occupied target
OCCUPIED_SLACK = 0.005
CLEAR_SLACK = 0.001  # [m] overlap below this is touching faces
STILL = 0.005  # [rad/s] the arm is at rest when it lets go (a moving hand throws the block)
TOUCH_GAP = 1e-4  # [m] between a neighbour and a target moved out of it
# [m] between a neighbour and the target of a block dropped into its cell: falling past a
# neighbour's edge 0.2 mm away, a block brushed it and spun by degrees (3-7 deg, 2-5 mm off)
DROP_GAP = 0.0004
# [m] the same for the friction grasp: let go, a block held by friction turns and tips a
# little as it leaves the pads (up to 0.3 rad/s; a block creeps up to 4 mm off-centre in the
# jaws on a walk round the table, and its fingertips let go unevenly), and a corner 0.4 mm
# from a neighbour's struck it as it fell (T random6: a diagonal neighbour's corner, the
# block landed 1.6 mm off, turned 2 degrees; 12 test letters: 11 built with 0.4 mm, 12 with
# 0.6 or 0.8 mm, worst error 1.86 and 1.91 mm)
FRICTION_DROP_GAP = 0.0006
PREGRASP_CLEAR = 0.006  # [m] between an open jaw and the cube it closes on or lets go
# [m] the openings tried, widest first, where the fingertips would touch a neighbour (the last
# descent ends within 0.5 mm, and the fingertips' footprint is checked with a 2 mm margin)
PREGRASP_CLEARS = (PREGRASP_CLEAR, 0.004, 0.0025)
# [m] shifts of the hand across the jaw axis tried for a grasp beside a neighbour, least first:
# the single fingertip (32 mm wide) stays on a 50 mm cube's face up to 9 mm off-centre, and
# half on it at 20 mm; the 96 mm wide double jaw clears a neighbour 10 mm off the cube's side
# only 15 mm off-centre. The weld holds the block where the jaws closed on it
# (robot.control.Robot.weld), so the block does not slide onto the grasp point.
SMALL_SHIFT = 0.006  # [m] shifts up to this are tried at each opening before larger ones
GRASP_SHIFTS = (0.0, 0.003, -0.003, 0.006, -0.006, 0.01, -0.01, 0.015, -0.015, 0.02, -0.02)
GRIP_TOL = 0.004  # [m] block centre off where the grasp point is meant to be, for a weld
PLACE_TOL = 0.003  # [m] a placement further than this from its target fails
# [m] a release's last descent at rest this near its goal when the IK's joint limits hold the
# hand off it (MoveHand's ``near``) lets go there: well within PLACE_TOL
PLACE_NEAR = 0.001
# [m] the friction grasp's double jaw, lowered with the block beside a neighbour in line with
# the block across the jaw axis, slides its fingertips down that neighbour's face, which lies
# in the plane of the gripped face; a neighbour standing out of that plane towards them
# (turned by a degree or two, pushed, or off line) had its top edge under a fingertip, which
# came down on it (2-4 N): the block slipped out of the jaws and fell 3 cm (letter T, random
# layout 2: 4.5 mm off, not built). Unless a neighbour is FLUSH behind that plane (the pads
# are compliant: a fingertip sits inside it), the block is placed PAST_CLEAR past the
# neighbours' outlines, by the lesser move of the two with the hand turned half round or not
# (_past_neighbours), up to PAST_MAX; and LOWER_GAP off every neighbour's outline (a turned
# one's corner stands into the cell: the block lowered against it shoved it; without a gap,
# an earlier variant built 72 of the 77 letters, with 0.4 mm all 77)
FLUSH = -2.5e-4
PAST_CLEAR = 2.5e-4
PAST_MAX = 0.002
LOWER_GAP = 2e-4
PAST_TIE = 1e-4  # [m] moves this close are a tie (_alternate)
# the base's motion while the jaws hold a block by friction: slower, and speeding up and
# slowing down gently (the full 0.8 m/s and 1.5 rad/s, started and stopped in a tick, shook a
# block out of the jaws on the walk round the table)
CARRY_BASE = {"speed": 0.5, "yaw_rate": 1.0, "accel": 0.5}

Factory = Callable[[Robot, Layout, tuple[Value, ...]], "Primitive | str"]


def stand_pose(layout: Layout, x: float, y: float) -> tuple[float, float, float]:
    """Base pose (x [m], y [m], yaw [rad]) from which the right hand works at (x, y)."""
    t = layout.table
    by = min(y - FORWARD, t.ymin - EDGE)
    if y - by <= MAX_FORWARD:
        return x - LATERAL, by, math.pi / 2
    return x + LATERAL, max(y + FORWARD, t.ymax + EDGE), -math.pi / 2


def route(layout: Layout, start: tuple[float, float, float], goal: tuple[float, float, float]):
    """Waypoints from ``start`` to ``goal``, around the table's end if the side changes."""
    t = layout.table
    mid_y = (t.ymin + t.ymax) / 2
    if (start[1] < mid_y) == (goal[1] < mid_y):
        return [goal]
    right = (start[0] + goal[0]) / 2 >= (t.xmin + t.xmax) / 2
    xe = t.xmax + AROUND if right else t.xmin - AROUND
    turn = 0.0 if right else math.pi
    y0 = start[1]
    return [(xe, y0, start[2]), (xe, mid_y, turn), (xe, goal[1], goal[2]), goal]


def jaw_plan(robot: Robot, x: float, y: float, z: float, base_yaw: float, ignore: str,
             width: float, shifts: tuple[float, ...] = (0.0,),
             turn: float = 0.0, held: float | None = None,
             grasping: bool = False) -> tuple[float, float, float]:
    """(hand yaw [rad], jaw opening [m], shift [m]) for work on a block centred at
    (x, y, z): the widest opening of PREGRASP_CLEARS, then the least of ``shifts`` (the hand
    moved across the jaw axis, the block off-centre between the fingertips; shifts over
    SMALL_SHIFT only after every opening: :func:`_jaw_options`), at which one of
    the yaws the arm reaches keeps the open fingertips off every block beside it (that yaw:
    robot.fingers.clear_yaw), or, if none does, the yaw touching the fewest at the widest
    opening, unshifted. A neighbour 27-33 mm off a gripped face leaves room for a 25 mm deep
    fingertip only with the jaws barely open; one beside the 96 mm wide double jaw, only
    with the hand shifted away from it. Without robot collisions the fingertips touch
    nothing: the widest opening, unshifted. The friction grasp plans its grasps
    (``grasping``) so too, with its own four yaws (FRICTION_TURNS; a grasp with no clear yaw
    at the widest opening, unshifted, used to come down on the neighbour: after partial_L's
    push fault the blocks beside the stem were not grasped and the run gave up), not its
    releases: the widest opening, unshifted (jaws opened 2.5 mm stayed on a cube turned in
    them, measured before FRICTION_RAISE: 18 of 77 letters built, 38 without). The yaws are
    square to a block turned ``turn`` [rad] (:func:`square_to`), as the hand will be.
    ``held`` [m]: the shift is not a choice but the block's offset in the hand (a release:
    the weld holds a block where the jaws closed on it, up to GRASP_SHIFTS off-centre), and
    the fallback's yaw is chosen with it too."""
    if held is not None:
        shifts = (held,)
    others = _level(robot, ignore, z, width)
    first = hand_yaw(base_yaw)
    turns = REACHABLE_TURNS if robot.jaws is None else FRICTION_TURNS
    options = [square_to(first + k * math.pi / 2, turn) for k in turns]
    if robot.solid and (robot.jaws is None or grasping):
        for clear, shift in _jaw_options(shifts):
            gap = width + 2 * clear
            for yaw in options:
                if not hits(yaw, x, y, gap, others, width, shift):
                    return yaw, gap, shift
    gap = pregrasp_gap(width)
    shift = 0.0 if held is None else held
    return clear_yaw(first, x, y, gap, others, width, turns, shift), gap, shift


def _jaw_options(shifts: tuple[float, ...]) -> list[tuple[float, float]]:
    """(jaw clearance, shift) pairs in the order jaw_plan tries them: the shifts up to
    SMALL_SHIFT at each opening, widest first, least shift first; then the larger shifts, the
    same way (a hand far off-centre is the last resort, after the narrowest opening)."""
    pairs = [(clear, shift) for clear in PREGRASP_CLEARS for shift in shifts]
    return sorted(pairs, key=lambda p: (abs(p[1]) > SMALL_SHIFT + 1e-9,
                                        PREGRASP_CLEARS.index(p[0]), abs(p[1])))


def _level(robot: Robot, ignore: str, z: float, width: float) -> list[tuple[float, float]]:
    """(x, y) [m] of the blocks other than ``ignore`` beside height ``z`` (within a width)."""
    return [(ox, oy) for ox, oy, _ in _neighbours(robot, ignore, z, width)]


def _neighbours(robot: Robot, ignore: str, z: float, width: float):
    """(x [m], y [m], yaw [rad]) of each block other than ``ignore`` beside height ``z``."""
    for b in robot.blocks:
        if b != ignore:
            p = robot.block(b)
            if abs(float(p[2]) - z) < width:
                yield float(p[0]), float(p[1]), robot.block_yaw(b)


def pregrasp_gap(width: float) -> float:
    """[m] between the open jaws around a cube of ``width`` [m]."""
    return width + 2 * PREGRASP_CLEAR


def square_to(yaw: float, block_yaw: float) -> float:
    """The hand yaw [rad] nearest ``yaw`` that is square to a block turned ``block_yaw`` [rad]
    (differs from it by a multiple of pi/2), so closing and welding do not turn the block."""
    quarter = math.pi / 2
    return block_yaw + round((yaw - block_yaw) / quarter) * quarter


def _number(v: Value) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        return None
    return float(v)


def _reachable(layout: Layout, x: float, y: float, slack: float = TABLE_SLACK) -> str:
    """Why a block centre at (x, y) is not in reach on the table (domains.blocks.layout), or ''."""
    why = out_of_reach(layout.reach, x, y, slack) or off_table(
        layout.table, layout.block_width, x, y, slack)
    return f"({x:.3f}, {y:.3f}) is {why}" if why else ""


def _lift_first(robot: Robot, height: float) -> Callable[[], Primitive]:
    """Straight up to ``height`` [m] if lower, keeping the hand's yaw: a held block turns only
    once it is clear of its neighbours (in the carry), never beside them."""
    def make() -> Primitive:
        p = robot.hand_cmd.translation
        r = robot.hand_cmd.rotation
        goal = point(p[0], p[1], max(p[2], height))
        return MoveHand("retreat", goal, math.atan2(r[1, 0], r[0, 0]))
    return make


def _carry_height(robot: Robot, layout: Layout, z: float, ignore: str) -> float:
    """Block-centre height [m] for moving sideways: PRE above the target and CARRY above the
    centre of a block on the table and of every other block (the held block passes over
    them, stacked or not)."""
    others = [float(robot.block(b)[2]) for b in robot.blocks if b != ignore]
    return max(max([layout.block_z(), *others]) + CARRY, z + PRE)


def grasp(robot: Robot, layout: Layout, args: tuple[Value, ...]) -> Primitive | str:
    """``(*grasp BLOCK GRIPPER SHAPE)``: approach, reach above, descend, close + weld, lift."""
    if len(args) != 3:
        return f"*grasp takes (block gripper shape), got {len(args)} arguments"
    block, gripper = str(args[0]), str(args[1])
    if block not in robot.blocks:
        return f"*grasp: unknown block {block!r}"
    if gripper not in layout.grippers[:1]:
        return f"*grasp: unknown gripper {gripper!r}; this robot has {layout.grippers[0]}"
    if robot.held() is not None:
        return f"*grasp: {gripper} already holds {robot.held()}"
    x, y, z = (float(v) for v in robot.block(block))
    if abs(z - layout.block_z()) > 0.005:
        return f"*grasp: {block} is not on the table (z {z:.3f} m)"
    why = _reachable(layout, x, y, TABLE_SLACK + REST_SLACK)  # a block at rest: see REST_SLACK
    if why:
        return f"*grasp: {block} at {why}"
    stand = stand_pose(layout, x, y)
    w = layout.block_width
    yaw, gap, shift = jaw_plan(robot, x, y, z, stand[2], block, w, GRASP_SHIFTS,
                               robot.block_yaw(block), grasping=True)
    yaw = square_to(yaw, robot.block_yaw(block))
    # the hand, shifted; the weld and a friction grasp hold the block off-centre in the jaws
    # (a release places the block by its measured offset: primitives.placing, _held_shift)
    hx, hy = x + shift * math.cos(yaw), y + shift * math.sin(yaw)
    hz = z + (FRICTION_RAISE if robot.jaws is not None else 0.0)  # the grasp point's height
    top = _carry_height(robot, layout, z, block)
    return Chain("*grasp", [
        _lift_first(robot, top),
        lambda: Approach(route(layout, robot.base(), stand)),
        lambda: MoveHand("reach", point(hx, hy, z + PRE), yaw),
        lambda: SetGripper(angle_for(gap)),
        lambda: MoveHand("descend", point(hx, hy, hz + GRASP_SLOW), yaw, speed=0.2),
        lambda: MoveHand("descend", point(hx, hy, hz), yaw, speed=SLOW_SPEED, tol=5e-4),
        lambda: Grip(block, close=True, tol=GRIP_TOL, offset=(hx - x, hy - y)),
        lambda: MoveHand("lift", point(hx, hy, hz + CLEAR), yaw, speed=LIFT_SPEED, tol=1e-3,
                         accel=SLOW_ACCEL),
        lambda: MoveHand("lift", point(hx, hy, top), yaw, speed=0.25, tol=2e-3),
    ])


def release(robot: Robot, layout: Layout, args: tuple[Value, ...]) -> Primitive | str:
    """``(*release BLOCK X Y Z TYPE)``: carry, lower slowly, let go just above, open, retreat."""
    if len(args) != 5:
        return f"*release takes (block x y z type), got {len(args)} arguments"
    block = str(args[0])
    xyz = [_number(v) for v in args[1:4]]
    if any(v is None for v in xyz):
        return f"*release: x y z must be numbers, got {args[1:4]!r}"
    x, y, z = xyz
    held = robot.held()
    if held is None:
        return f"*release: holding nothing (asked to release {block})"
    if held != block:
        return f"*release: holding {held}, not {block}"
    why = _reachable(layout, x, y)
    if why:
        return f"*release: target {why}"
    if z < layout.block_z() - 1e-3:
        return f"*release: z {z:.3f} m is below the table top"
    w = layout.block_width
    other = _occupant(robot, block, x, y, z, w, OCCUPIED_SLACK)
    asked = x, y
    if other is None:
        x, y = _beside(robot, block, x, y, z, w)
        other = _occupant(robot, block, x, y, z, w, CLEAR_SLACK)  # the corrected target
    if other is not None:
        return f"*release: ({x:.3f}, {y:.3f}) is occupied by block {other}"
    why = _reachable(layout, x, y)  # the corrected target too
    if why:
        return f"*release: target {why}"
    friction = robot.jaws is not None
    stand = stand_pose(layout, x, y)
    # the block's offset in the hand (the weld's shifted grasp; the friction grasp's, and
    # the creep of a block in its jaws): the fingertips are where the hand is
    held = _held_shift(robot, block) if robot.solid else None
    yaw, gap, shift = jaw_plan(robot, x, y, z, stand[2], block, w, held=held)
    top = _carry_height(robot, layout, z, block)
    drop = _release_gap(robot, block, x, y, z, yaw, w, gap, shift)
    if drop != RELEASE_GAP:  # dropped into its cell: off their edges
        x, y = _drop_target(robot, layout, block, asked, (x, y), z,
                            FRICTION_DROP_GAP if friction else DROP_GAP)
        if friction:
            yaw = _drop_yaw(robot, block, x, y, z, yaw, w)
    elif friction:  # lowered by friction: LOWER_GAP off the neighbours' outlines (a turned
        # one's corner), the double jaw's fingertips past those of the neighbours in line
        off = _drop_target(robot, layout, block, asked, (x, y), z, LOWER_GAP, turned=True)
        if _release_gap(robot, block, *off, z, yaw, w, gap, shift) == RELEASE_GAP:
            x, y = off  # (not where the move brings the open fingertips onto a neighbour)
        x, y, yaw = _past_neighbours(robot, layout, block, x, y, z, yaw, w, gap, shift)
    tx, ty = x, y  # the target the placement is checked against
    # let go high: the jaws open wide above the neighbours, so none drags the falling block
    opening = angle_for(gap) if drop == RELEASE_GAP else GRIPPER_OPEN
    return Chain("*release", [
        _lift_first(robot, top),
        lambda: Approach(route(layout, robot.base(), stand), **(CARRY_BASE if friction else {})),
        lambda: MoveHand("carry", placing(block, x, y, top), yaw, tol=2e-3),
        lambda: MoveHand("place", placing(block, x, y, z + SLOW), yaw, speed=0.2, tol=1e-3),
        lambda: MoveHand("align", placing(block, x, y, z + SLOW), yaw, speed=0.02, tol=2e-4),
        lambda: MoveHand("place", placing(block, x, y, z + drop, frozen=friction), yaw,
                         speed=SLOW_SPEED, tol=3e-4, accel=SLOW_ACCEL, still=STILL,
                         near=PLACE_NEAR),
        lambda: Grip(block, close=False, open_to=opening),
        lambda: Settle(block),
        lambda: _Check(block, tx, ty),
        lambda: MoveHand("retreat", point(*_above(robot, PRE)), yaw, tol=3e-3),
    ])


def _held_shift(robot: Robot, block: str) -> float:
    """[m] of the hand off the held block's centre along the hand's x (across the jaw axis):
    the weld keeps the shift of its grasp (jaw_plan), whatever the hand's yaw."""
    off = robot.hand() - robot.block(block)
    yaw = robot.hand_yaw()
    return float(off[0] * math.cos(yaw) + off[1] * math.sin(yaw))


def _release_gap(robot: Robot, block: str, x: float, y: float, z: float, yaw: float,
                 w: float, gap: float | None = None, shift: float = 0.0) -> float:
    """[m] above its resting height at which the block is let go: RELEASE_GAP, or, where the
    fingertips would come down on a neighbour (a cell between blocks on two sides: no hand
    yaw keeps the 25 mm deep fingertips out of them), a block's height and DROP_CLEAR: the
    block hangs clear of its neighbours, touching none (a neighbour's face pressed on it
    when let go spun it by degrees as it fell), and drops into its cell (the fingertips,
    FINGER_BELOW under its centre, are then above the neighbours' tops too; with the friction
    grasp, the fingertips FRICTION_CLEAR above them, as measured best for it, from the height
    the jaws hold the block at when the release starts). The weld drops it DROP_GAP off its
    neighbours, the friction grasp FRICTION_DROP_GAP (_drop_target): its drops into corner
    cells, aimed touching them, landed 2.3 mm off (median of 30), 0.6 mm when aimed 0.4 mm
    off (and FRICTION_RAISE). Only where they
    can touch a neighbour: a robot without collisions lowers the block all the way, as the
    kinematic world places it, instead of dropping it a block's height into a cell."""
    gap = pregrasp_gap(w) if gap is None else gap  # the jaws' opening to let go
    if not robot.solid or not hits(yaw, x, y, gap, _level(robot, block, z, w), w, shift):
        return RELEASE_GAP
    if robot.jaws is not None:  # friction: the block slides out of the opening jaws, from
        # the fingertips' height as the block is held when the release starts (FRICTION_RAISE
        # and its sag in the jaws so far; it sags up to 0.6 mm more on a walk round the table,
        # within FRICTION_CLEAR)
        held = float(robot.hand()[2] - robot.block(block)[2])
        return w / 2 + FINGER_BELOW + FRICTION_CLEAR - held
    return w + DROP_CLEAR


def _past_neighbours(robot: Robot, layout: Layout, block: str, x: float, y: float, z: float,
                     yaw: float, w: float, gap: float,
                     shift: float = 0.0) -> tuple[float, float, float]:
    """(x [m], y [m], hand yaw [rad]) for a block lowered by the friction grasp at (x, y)
    with the hand at ``yaw``: moved along the jaw axis so the double jaw's fingertips pass
    PAST_CLEAR outside every neighbour beside them that stands out of the gripped face's
    plane by more than FLUSH (:func:`_standing_out`), the hand turned half round (the double
    jaw on the other side) where that needs the lesser move; the target unchanged where no
    neighbour stands out, or where the move would exceed PAST_MAX, overlap a neighbour (where
    the target already overlaps one, a turned one's corner, that is not held against the
    move: it runs along the face of the neighbours in line), leave the reach or bring the
    open fingertips onto a neighbour (a drop)."""
    options: list[tuple[float, float, float, float]] = []
    overlapping = _overlaps(robot, block, x, y, z, w)  # a turned neighbour's corner: as before
    for turn in (yaw, yaw + math.pi):
        out = _standing_out(robot, block, x, y, z, turn, w, shift)  # (the block's offset
        # in the hand is the same either way: the hand turns with it)
        move = 0.0 if out <= FLUSH else out + PAST_CLEAR
        if move == 0.0 and turn == yaw:
            return x, y, yaw
        ux, uy = -math.sin(turn), math.cos(turn)  # the double jaw's side (gripper +y)
        px, py = x + move * ux, y + move * uy
        if move > PAST_MAX or (_overlaps(robot, block, px, py, z, w) and not overlapping) or \
                _reachable(layout, px, py) or \
                _release_gap(robot, block, px, py, z, turn, w, gap, shift) != RELEASE_GAP:
            continue
        options.append((move, px, py, turn))
    if not options:
        return x, y, yaw
    least = min(m for m, *_ in options)
    tied = [o for o in options if o[0] <= least + PAST_TIE]
    return min(tied, key=lambda o: _alternate(x, y, o[3], w))[1:]


def _drop_yaw(robot: Robot, block: str, x: float, y: float, z: float, yaw: float,
              w: float) -> float:
    """The hand yaw [rad], ``yaw`` or turned half round, for a friction grasp's drop of a
    block into its cell at (x, y) [m]: the double jaw on the side of the jaw axis with more
    room to the nearest neighbour on that side (centred over half a width that way, and in
    line or diagonal: within a width and MARGIN of the jaw axis; ``yaw`` where they tie).
    Let go, the block tips its top towards the double jaw as it falls: against a neighbour
    0.4 mm off on that side, it struck it and landed 1-2 mm off, turned (corner cells, 30
    seeded drops: median 1.10, p90 1.92 mm; choosing the side: 0.47, 0.69 mm; T random2
    and random6 began their stems with such a drop)."""
    def room(turn: float) -> float:
        ahead = [_in_hand(ox - x, oy - y, turn) for ox, oy, _ in _neighbours(robot, block, z, w)]
        return min((hy - w for hx, hy in ahead if abs(hx) < w + MARGIN and hy > w / 2),
                   default=math.inf)
    return yaw + math.pi if room(yaw + math.pi) > room(yaw) + PAST_TIE else yaw


def _alternate(x: float, y: float, yaw: float, w: float) -> int:
    """0 for the hand yaw [rad] whose double jaw takes the side a block at (x, y) [m] moves to
    in a tie (_past_neighbours), 1 for the other: the +side of the jaw's world axis in even
    cells along the hand's x (cells ``w`` [m] wide), the -side in odd ones, so a row of
    blocks each moved past the one before zigzags by PAST_CLEAR instead of drifting by it
    per block (the next block's target is asked against the last one's place). The cells'
    edges lie a quarter width off the multiples of half a width: layouts and letters put
    blocks on those (a random layout's on a 5 mm grid), where placement noise alone would
    decide the parity."""
    c, s = math.cos(yaw), math.sin(yaw)
    along, side = (x, c) if abs(c) > abs(s) else (y, -s)  # hand x's world axis; jaw's sign
    even = math.floor(along / w + 0.25) % 2 == 0
    return 0 if (side > 0) == even else 1


def _standing_out(robot: Robot, block: str, x: float, y: float, z: float, yaw: float,
                  w: float, shift: float = 0.0) -> float:
    """[m] the furthest any neighbour beside the double jaw's fingertips (centred within
    half a width of the jaw axis, across it: a block in line, before or after the cube in
    the hand's x) reaches past the plane of the gripped face they close on, for a cube of
    width ``w`` at (x, y) held by a hand at ``yaw`` [rad]; within the fingertips' span
    (DOUBLE_SPAN, and MARGIN, about the hand: ``shift`` [m] along its x from the cube's
    centre); negative: every such neighbour is behind that plane."""
    span = DOUBLE_SPAN[1] + MARGIN
    out = -math.inf
    for ox, oy, turn in _neighbours(robot, block, z, w):
        hx, hy = _in_hand(ox - x, oy - y, yaw)  # its centre in the hand frame
        hx -= shift
        if abs(hy) >= w / 2 or abs(hx) >= span + w:
            continue
        rel = turn - yaw  # its corners in the hand frame, in order round it
        rc, rs = math.cos(rel), math.sin(rel)
        corners = [(hx + w / 2 * (a * rc - b * rs), hy + w / 2 * (a * rs + b * rc))
                   for a, b in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
        for (x0, y0), (x1, y1) in zip(corners, corners[1:] + corners[:1], strict=True):
            lo, hi = max(min(x0, x1), -span), min(max(x0, x1), span)
            if lo > hi:
                continue  # this edge is outside the fingertips' span
            for ex in (lo, hi):  # the edge's hy at the clipped ends: its extremes there
                t = 0.0 if x1 == x0 else (ex - x0) / (x1 - x0)
                out = max(out, y0 + t * (y1 - y0) - w / 2)
    return out


def _in_hand(dx: float, dy: float, yaw: float) -> tuple[float, float]:
    """(x, y) [m] in the frame of a hand at ``yaw`` [rad] (x along (cos, sin) yaw, the jaw
    axis, the double jaw's side, along (-sin, cos)) of an offset (dx, dy) [m] in the world."""
    c, s = math.cos(yaw), math.sin(yaw)
    return dx * c + dy * s, -dx * s + dy * c


def _occupant(robot: Robot, block: str, x: float, y: float, z: float, w: float,
              slack: float) -> str | None:
    """A block other than ``block`` overlapping the cell at (x, y, z) by more than ``slack``."""
    for other in robot.blocks:
        ox, oy, oz = robot.block(other)
        if other != block and abs(oz - z) < w - slack and abs(ox - x) < w - slack \
                and abs(oy - y) < w - slack:
            return other
    return None


def _beside(robot: Robot, block: str, x: float, y: float, z: float, w: float,
            gap: float = TOUCH_GAP, slack: float = TOUCH_GAP,
            turned: bool = False) -> tuple[float, float]:
    """(x, y) [m] moved out of any neighbour it overlaps (by less than OCCUPIED_SLACK: a
    target computed from rounded or noisy percepts, or a neighbour turned on the table, whose
    corners stand out of its cell), along the axis of least overlap, to ``gap`` [m] from it: a
    block lowered into a neighbour would shove it aside. An overlap up to ``slack`` [m] is
    left as it is (a negative slack: only a gap of at least -slack); a turned neighbour
    overlapping it is moved out of as the square that bounds it (with the friction grasp,
    only if ``turned``: its drops, as measured, take every neighbour as unturned)."""
    for ox, oy, turn in _neighbours(robot, block, z, w):
        if robot.jaws is not None and not turned:
            turn = 0.0  # the friction grasp: as measured
        if _apart(x - ox, y - oy, turn, w, slack):
            continue
        reach = _spread(turn, w)
        over_x, over_y = reach - abs(x - ox), reach - abs(y - oy)
        if over_x < over_y:
            x += math.copysign(over_x + gap, x - ox)
        else:
            y += math.copysign(over_y + gap, y - oy)
    return x, y


def _drop_target(robot: Robot, layout: Layout, block: str, asked: tuple[float, float],
                 touching: tuple[float, float], z: float, gap: float = DROP_GAP,
                 turned: bool = False) -> tuple[float, float]:
    """(x, y) [m] for a block dropped into its cell: the target ``asked`` kept ``gap``
    (DROP_GAP) off its neighbours, or, between neighbours on opposite sides with no room for
    the gap on both (moved off one, it would overlap the other) or out of reach, the
    ``touching`` target (TOUCH_GAP off them). ``turned``: off a turned neighbour's outline
    even with the friction grasp (_beside; a friction grasp's lowered block, LOWER_GAP)."""
    w = layout.block_width
    x, y = _beside(robot, block, *asked, z, w, gap, -gap, turned)
    if _overlaps(robot, block, x, y, z, w) or _reachable(layout, x, y):
        return touching
    return x, y


def _overlaps(robot: Robot, block: str, x: float, y: float, z: float, w: float) -> bool:
    """Whether a block at (x, y, z) would overlap another (a turned one: the square bounding
    it) by more than TOUCH_GAP."""
    return any(not _apart(x - ox, y - oy, turn, w, TOUCH_GAP)
               for ox, oy, turn in _neighbours(robot, block, z, w))


def _apart(dx: float, dy: float, turn: float, w: float, slack: float) -> bool:
    """Whether an upright cube of width ``w`` [m] and a neighbour (dx, dy) [m] from it turned
    ``turn`` [rad] overlap by at most ``slack`` [m] (a negative slack: are at least -slack
    apart) along one of their four face normals (separating axes of two squares): unturned,
    the old test along x and y; turned, a neighbour diagonal to the cube is not taken for
    one overlapping it because its bounding square is."""
    c, s = math.cos(turn), math.sin(turn)
    spread = _spread(turn, w)
    if abs(dx) >= spread - slack or abs(dy) >= spread - slack:
        return True
    for ux, uy in ((c, s), (-s, c)):  # the neighbour's face normals
        if abs(dx * ux + dy * uy) >= w / 2 * (1 + abs(ux) + abs(uy)) - slack:
            return True
    return False


def _spread(turn: float, w: float) -> float:
    """[m] the half widths of an upright cube and of one turned ``turn`` [rad], added, along x
    or y (the turned one's: of the square that bounds it)."""
    return w / 2 * (1 + abs(math.cos(turn)) + abs(math.sin(turn)))


def _above(robot: Robot, dz: float) -> tuple[float, float, float]:
    p = robot.hand()
    return float(p[0]), float(p[1]), float(p[2] + dz)


class _Check(Primitive):
    """Fail if the released block rests further than PLACE_TOL from (x, y) [m]."""

    name = "check"

    def __init__(self, block: str, x: float, y: float):
        super().__init__()
        self.block, self.x, self.y = block, x, y

    def step(self, robot: Robot, dt: float):
        p = robot.block(self.block)
        err = math.hypot(p[0] - self.x, p[1] - self.y)
        if err > PLACE_TOL:
            return Status.FAILED, f"*release: {self.block} rests {err * 1000:.1f} mm off target"
        return DONE


REGISTRY: dict[str, Factory] = {"*grasp": grasp, "*release": release}


def make(name: str, robot: Robot, layout: Layout, args: tuple[Value, ...]) -> Primitive | str:
    """The controller for an action, or the reason it fails at once."""
    factory = REGISTRY.get(name.lower())
    if factory is None:
        raise ActionError(name, tuple(REGISTRY))
    return factory(robot, layout, args)
