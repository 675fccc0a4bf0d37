"""Where the right gripper's fingers are, seen from above: choosing a hand yaw that keeps them
clear of a block's neighbours.

Talos's gripper (robot.scene.FINGER_MIMIC) has two fingertips on one jaw (the *double* side,
gripper +y) and one on the other (gripper −y); each jaw is a four-bar linkage that keeps its
fingertips parallel. Seen from above in the hand frame (x, y [m], jaw axis y, the grasp point
at the origin), a jaw opened to ``gap`` (the distance between the fingertips' inner faces)
covers the rectangles :func:`footprint` returns: the double jaw is wider than a 5 cm cube
(its fingertips sit 16-48 mm either side of the jaw axis), the single jaw narrower. The figures
are the fingertips' collision hulls measured in the compiled model (tests/test_robot_model.py
checks them against it).
"""

from __future__ import annotations

import math

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

FINGER_DEPTH = 0.025  # [m] of a fingertip along the jaw axis (inner face to outer face)
DOUBLE_SPAN = (0.016, 0.048)  # [m] |x| range of the double jaw's two fingertips
SINGLE_HALF = 0.016  # [m] half width (|x|) of the single jaw's fingertip
FINGER_BELOW = 0.019  # [m] the closed fingertips' lowest point below the grasp point
MARGIN = 0.002  # [m] clearance wanted between a fingertip and a neighbour

Rect = tuple[float, float, float, float]  # xmin, xmax, ymin, ymax [m], hand frame


def footprint(gap: float) -> list[Rect]:
    """The fingertips' rectangles (hand frame, jaw axis y) with the jaws ``gap`` [m] apart."""
    h = gap / 2
    lo, hi = DOUBLE_SPAN
    double = [(lo, hi, h, h + FINGER_DEPTH), (-hi, -lo, h, h + FINGER_DEPTH)]
    return [*double, (-SINGLE_HALF, SINGLE_HALF, -h - FINGER_DEPTH, -h)]


def hits(yaw: float, x: float, y: float, gap: float, others, width: float,
         shift: float = 0.0) -> int:
    """How many of ``others`` ((x, y) centres [m] of cubes of ``width`` [m]) the fingertips
    of a hand at (x, y) turned ``yaw`` [rad] (gripper y along (−sin yaw, cos yaw)) would
    touch (within MARGIN; a cube is taken as the square that bounds it when turned); with
    ``shift`` [m], the hand ``shift`` along its x (across the jaw axis) from (x, y)."""
    c, s = math.cos(yaw), math.sin(yaw)
    n = 0
    for ox, oy in others:
        dx, dy = ox - x, oy - y
        hx, hy = dx * c + dy * s - shift, -dx * s + dy * c  # the neighbour in the hand frame
        half = width / 2 * (abs(c) + abs(s)) + MARGIN  # bounds a square turned by yaw
        n += any(hx + half > r[0] and hx - half < r[1] and hy + half > r[2] and hy - half < r[3]
                 for r in footprint(gap))
    return n


# quarter turns of the hand from its default yaw (primitives.hand_yaw) the right arm reaches:
# turned half around, the shoulder, the forearm and the wrist sit on their joint limits (the
# hand stalls centimetres short of the target or never comes to rest)
REACHABLE_TURNS = (0, 1, -1)
# the friction grasp's: the half turn too, as measured (letters from random layouts: without
# it 0 of 4 episodes that had built were built again, with it all 4); the arm reaches it the
# positive way, and is turned back the way it came (robot.primitives._untwisting: sent back
# the shorter way in the world, it wound onto its joint limits)
FRICTION_TURNS = (0, 1, -1, 2)


def clear_yaw(first: float, x: float, y: float, gap: float, others, width: float,
              turns: tuple[int, ...] = REACHABLE_TURNS, shift: float = 0.0) -> float:
    """Of the hand yaws the arm reaches from its default ``first`` [rad] (``turns`` quarter
    turns), the one whose fingertips touch the fewest neighbours (``first`` first, then a
    quarter turn one way, then the other), the hand ``shift`` [m] along its x (hits)."""
    options = [first + k * math.pi / 2 for k in turns]
    return min(options, key=lambda yaw: hits(yaw, x, y, gap, others, width, shift))


# the jaw's four-bar: fingertip joint LINK [m] from the inner link's hinge, at PHASE [rad] from
# the gripper's z axis when gripper_right_joint is 0; the inner face sits FACE [m] off it
HINGE_Y, LINK, PHASE, FACE = 0.00525, 0.0801, 0.611, -0.0051


def gap_of(q: float) -> float:
    """Distance [m] between the jaws' inner faces at gripper_right_joint = ``q`` [rad]."""
    return 2 * (HINGE_Y + FACE + LINK * math.sin(PHASE + q))


def angle_for(gap: float) -> float:
    """gripper_right_joint [rad] that opens the jaws ``gap`` [m] apart (inverse of gap_of)."""
    s = (gap / 2 - HINGE_Y - FACE) / LINK
    return math.asin(max(-1.0, min(1.0, s))) - PHASE


# the bodies of each jaw (robot.scene.FINGER_MIMIC): the double side and the single side
JAW_DOUBLE = ("gripper_right_motor_double_link", "gripper_right_inner_double_link",
              "gripper_right_fingertip_1_link", "gripper_right_fingertip_2_link")
JAW_SINGLE = ("gripper_right_motor_single_link", "gripper_right_inner_single_link",
              "gripper_right_fingertip_3_link")


class Jaws:
    """Which block the two jaws pinch, from MuJoCo's contacts (a friction grasp holds what
    touches both jaws; robot collisions must be on)."""

    def __init__(self, model, blocks):
        self.model = model
        self.double = {model.body(n).id for n in JAW_DOUBLE}
        self.single = {model.body(n).id for n in JAW_SINGLE}
        self.blocks = {model.body(b).id: b for b in blocks}

    def pinched(self, data) -> str | None:
        """The block touching both jaws now, or None."""
        touch: dict[int, int] = {}
        body = self.model.geom_bodyid
        for i in range(data.ncon):
            c = data.contact[i]
            for a, b in ((body[c.geom1], body[c.geom2]), (body[c.geom2], body[c.geom1])):
                if b in self.blocks:
                    touch[b] = touch.get(b, 0) | (1 if a in self.double else 0) | (
                        2 if a in self.single else 0)
        for b in sorted(touch):
            if touch[b] == 3:
                return self.blocks[b]
        return None
