"""Motion primitives: controllers that run over many control ticks, each with a status.

A primitive's :meth:`tick` is called once per control tick (``dt`` [s]) with the
:class:`robot.control.Robot`; it updates the commands and returns ``(Status, reason)``:
ONGOING while it runs, SUCCEEDED, or FAILED with a reason (then the robot holds still).
Primitives: :class:`Approach` (base), :class:`MoveHand` (reach, lift, carry, place, retreat),
:class:`Grip` (close + weld / open + release) and :class:`Settle`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from icarus.env import Status

from .control import GRIPPER_CLOSED, GRIPPER_OPEN, Robot
from .ik import yaw_rotation

Result = tuple[Status, str]
ONGOING: Result = (Status.ONGOING, "")
DONE: Result = (Status.SUCCEEDED, "")
BIAS_MAX = 0.01  # [m] largest integral correction of the hand target
STALL = 0.05  # [rad/s] the gripper joint has stopped (on a block, or closed)


class Primitive:
    """Base: a named controller with a time limit [s]."""

    name = "primitive"
    timeout = 10.0  # [s]

    def __init__(self) -> None:
        self.elapsed = 0.0  # [s]

    def tick(self, robot: Robot, dt: float) -> Result:
        self.elapsed += dt
        if self.elapsed > self.timeout:
            return Status.FAILED, f"{self.name}: timed out after {self.timeout:.1f} s"
        return self.step(robot, dt)

    def step(self, robot: Robot, dt: float) -> Result:
        raise NotImplementedError


class Approach(Primitive):
    """Drive the base through waypoints (x [m], y [m], yaw [rad]) at ``speed`` [m/s] and
    ``yaw_rate`` [rad/s]; with ``accel`` [m/s^2], speeding up from and slowing down to rest at
    each waypoint (the yaw at the same fraction of its rate), so a block held by friction is
    not shaken out of the jaws by a step change of the base's speed."""

    name = "approach"
    timeout = 30.0

    def __init__(self, waypoints: Sequence[tuple[float, float, float]], speed: float = 0.8,
                 yaw_rate: float = 1.5, tol: float = 1e-3, accel: float | None = None):
        super().__init__()
        self.waypoints = list(waypoints)
        self.speed, self.yaw_rate, self.tol, self.accel = speed, yaw_rate, tol, accel
        self.fraction = 0.0  # of speed and yaw_rate, ramped at accel

    def step(self, robot: Robot, dt: float) -> Result:
        cmd = robot.base_cmd
        if self.waypoints:
            goal = np.array(self.waypoints[0])
            delta = goal - cmd
            dist = float(np.linalg.norm(delta[:2]))
            frac = self._fraction(dist, abs(float(delta[2])), dt)
            # the same fraction of the way for translation and yaw, each within its rate
            n = max(dist / (frac * self.speed * dt), abs(delta[2]) / (frac * self.yaw_rate * dt),
                    1.0)
            robot.base_cmd = cmd + delta / n
            if n <= 1.0:
                self.waypoints.pop(0)
                self.fraction = 0.0
            robot.hand_cmd = robot.ik.grasp_pose(robot.q_cmd, tuple(robot.base_cmd))
            return ONGOING
        err = np.abs(np.array(robot.base()) - cmd)
        if err[:2].max() < self.tol and err[2] < self.tol and robot.robot_speed() < 0.02:
            return DONE
        return ONGOING

    def _fraction(self, dist: float, turn: float, dt: float) -> float:
        """This tick's fraction of the top speed and yaw rate (1 without ``accel``)."""
        if self.accel is None:
            return 1.0
        alpha = self.accel * self.yaw_rate / self.speed  # [rad/s^2]
        stop = max(math.sqrt(2 * self.accel * dist) / self.speed,
                   math.sqrt(2 * alpha * turn) / self.yaw_rate)
        self.fraction = min(1.0, self.fraction + self.accel * dt / self.speed, stop)
        return max(self.fraction, 1e-6)


class MoveHand(Primitive):
    """Move the grasp frame in a straight line to a goal at ``speed`` [m/s], hand down, and
    turn it about world z to ``yaw`` [rad] at ``yaw_rate`` [rad/s] (a step change of the
    hand yaw would whip the arm and the held block).

    The target point speeds up and slows down at ``accel`` [m/s^2] (a trapezoidal profile): a
    step change of speed makes the arm's joints, each with its own servo time constant, swing
    the hand millimetres off the line, into the neighbours of a block lifted from between them.

    ``goal`` is called every tick (closed loop: a placement goal follows the held block's
    measured offset). Succeeds when the measured site is within ``tol`` [m] of the goal and
    the arm has come to rest (joint speeds below ``still`` [rad/s or m/s]), or, with ``near``
    [m], within ``near`` of it and at rest ``settle`` after the target arrived: a goal the IK
    holds the hand a fraction of a millimetre off, at a joint limit (the torso's pitch, on a
    quarter-turned hand's release at the table's near edge: 0.5 mm short of a 0.3 mm
    tolerance), is as near as the arm gets and as near as the step needs."""

    ki = 3.0  # [1/s] integral gain on the measured hand error
    settle = 2.0  # [s] after the target arrives, a hand still off the goal is out of reach
    yaw_rate = 1.0  # [rad/s] turning rate of the hand target
    accel = 1.0  # [m/s^2] of the target point, speeding up and slowing down

    def __init__(self, name: str, goal: Callable[[Robot], np.ndarray], yaw: float,
                 speed: float = 0.35, tol: float = 1e-3, timeout: float = 15.0,
                 accel: float | None = None, still: float = 0.05, near: float | None = None):
        super().__init__()
        self.name, self.goal, self.yaw, self.near = name, goal, yaw, near
        self.speed, self.tol, self.timeout, self.still = speed, tol, timeout, still
        if accel is not None:
            self.accel = accel
        self.point: np.ndarray | None = None
        self.point_yaw = yaw  # [rad] the turning target's yaw
        self.point_speed = 0.0  # [m/s] of the target point along the line
        self.arrived: float | None = None  # [s] when the moving target reached the goal

    def step(self, robot: Robot, dt: float) -> Result:
        goal = self.goal(robot)
        if self.point is None:
            self.point = robot.hand_cmd.translation.copy()
            r = robot.hand_cmd.rotation
            now = math.atan2(r[1, 0], r[0, 0])
            self.point_yaw = self.yaw - _turn(robot, now, self.yaw)
            self._twist0, self._yaw0 = _twist(robot, now), self.point_yaw
        # integral action on the measured tracking error (actuator sag, weld compliance): the
        # hand measured now answers the point commanded last tick
        hand = robot.hand()
        robot.hand_bias = np.minimum(np.maximum(  # np.clip, without its Python wrappers
            robot.hand_bias + self.ki * dt * (self.point - hand), -BIAS_MAX), BIAS_MAX)
        delta = goal - self.point
        dist = _norm(delta)
        self.point_speed = min(self.speed, self.point_speed + self.accel * dt,
                               math.sqrt(2 * self.accel * dist))
        if dist <= self.point_speed * dt:
            self.point, self.point_speed = goal.copy(), 0.0
        else:
            self.point = self.point + delta * (self.point_speed * dt / dist)
        turn = self.yaw - self.point_yaw
        self.point_yaw += max(-self.yaw_rate * dt, min(turn, self.yaw_rate * dt))
        if getattr(robot, "jaws", None) is not None:  # the arm's twist, as turned (_twist)
            robot.twist = self._twist0 + self.point_yaw - self._yaw0
        rotation = yaw_rotation(self.point_yaw)  # hand down (down_pose), shared by both poses
        robot.hand_cmd = pin.SE3(rotation, self.point)
        robot.ik_step(pin.SE3(rotation, self.point + robot.hand_bias), dt)
        if (dist > 1e-9 and _norm(goal - self.point) > 1e-9) or abs(turn) > 1e-9:
            self.arrived = None
            return ONGOING
        if self.arrived is None:
            self.arrived = self.elapsed
        err = _norm(hand - goal)  # no physics since the read: the same hand
        if err < self.tol and robot.robot_speed() < self.still:
            return DONE
        if self.elapsed - self.arrived > self.settle:
            if self.near is not None and err < self.near and robot.robot_speed() < self.still:
                return DONE
            return Status.FAILED, (
                f"{self.name}: target ({goal[0]:.3f}, {goal[1]:.3f}, {goal[2]:.3f}) out of reach"
                f" (residual {err * 1000:.1f} mm)")
        return ONGOING


class Grip(Primitive):
    """Close on ``block`` and weld it (``close=True``), or release the weld and open.

    The weld is switched on only when the fingers have closed with the block centred between
    them (grasp site within ``tol`` [m] of the block centre) and square to its faces (hand yaw
    within ``twist`` [rad] of a face-aligned yaw): the weld squares the block to the hand (it
    holds it where it is otherwise: robot.control.Robot.weld), so
    any offset or turn it has to remove would shove the block into its neighbours."""

    def __init__(self, block: str, close: bool, duration: float = 0.4, tol: float = 0.004,
                 twist: float = 0.03, open_to: float = GRIPPER_OPEN,
                 offset: tuple[float, float] = (0.0, 0.0)):
        super().__init__()
        self.block, self.close, self.duration, self.tol = block, close, duration, tol
        # [m] where the grasp point is meant to be from the block's centre (x, y): a hand
        # shifted across the jaw axis (robot.actions.jaw_plan)
        self.offset = np.array([offset[0], offset[1], 0.0])
        self.open_to = open_to  # [rad] opening of a release (just wider than the block)
        self.twist = twist
        self.name = "grasp" if close else "release"
        self.timeout = duration + 1.0
        self.let_go = False  # a release's squeeze has been let go (friction)

    def step(self, robot: Robot, dt: float) -> Result:
        target = GRIPPER_CLOSED if self.close else self.open_to
        if not self.close and not self.let_go and robot.jaws is not None:
            # friction: the squeeze goes at once (the command, run on past the block to
            # squeeze it, back to the jaws' angle), then the jaws open at the usual rate;
            # ramped back from the squeeze (160 ms) the pads let go gradually and unevenly,
            # the block turned and tipped as it slid out, and dropped ones landed up to
            # 1.5 mm off, turned (30 seeded corner drops: p90 1.07 mm, from 1.92)
            robot.gripper_cmd = max(robot.gripper_cmd, robot.gripper_angle())
            self.let_go = True
        rate = abs(GRIPPER_CLOSED - GRIPPER_OPEN) / self.duration * dt
        robot.gripper_cmd += float(np.clip(target - robot.gripper_cmd, -rate, rate))
        if robot.jaws is not None:
            return self._friction(robot)
        if self.elapsed < self.duration:
            return ONGOING
        if not self.close and robot.held() is not None:  # the jaws are off the block: the
            robot.weld(None)  # weld goes, and the block drops straight (no finger drags it)
        if self.close:
            off = float(np.linalg.norm(robot.hand() - robot.block(self.block) - self.offset))
            if off > self.tol:
                return Status.FAILED, (
                    f"grasp: {self.block} not between the fingers ({off * 1000:.1f} mm off)")
            twist = robot.grip_twist(self.block)[1]
            if abs(twist) > self.twist:
                return Status.FAILED, (
                    f"grasp: fingers not square to {self.block} ({math.degrees(twist):.1f} deg)")
            robot.weld(self.block)
        return DONE

    def _friction(self, robot: Robot) -> Result:
        """Friction grasp: the command runs on to GRIPPER_CLOSED (the actuator's force limit,
        robot.scene.SceneConfig.grip_torque, sets the squeeze); closed once the jaws have
        stalled on the block, both touching it; open once neither does."""
        if self.elapsed < self.duration / 2 or robot.gripper_speed() > STALL:
            return ONGOING
        held = robot.held()
        if not self.close:
            return DONE if held is None else ONGOING
        if held == self.block:
            return DONE
        if robot.gripper_cmd == GRIPPER_CLOSED:
            return Status.FAILED, f"grasp: the fingers closed without pinching {self.block}"
        return ONGOING


class SetGripper(Primitive):
    """Open or close the gripper to ``target`` [rad] over ``duration`` [s] (a pre-grasp)."""

    name = "pre-grasp"

    def __init__(self, target: float, duration: float = 0.3):
        super().__init__()
        self.target, self.duration = target, duration
        self.timeout = duration + 1.0

    def step(self, robot: Robot, dt: float) -> Result:
        rate = abs(GRIPPER_CLOSED - GRIPPER_OPEN) / self.duration * dt
        robot.gripper_cmd += float(np.clip(self.target - robot.gripper_cmd, -rate, rate))
        return DONE if robot.gripper_cmd == self.target and self.elapsed >= self.duration \
            else ONGOING


class Settle(Primitive):
    """Wait until ``block`` rests (speed < ``vmax`` [m/s]) for ``hold`` [s]."""

    name = "settle"
    timeout = 3.0

    def __init__(self, block: str, vmax: float = 2e-3, hold: float = 0.1):
        super().__init__()
        self.block, self.vmax, self.hold, self.still = block, vmax, hold, 0.0

    def step(self, robot: Robot, dt: float) -> Result:
        self.still = self.still + dt if robot.block_speed(self.block) < self.vmax else 0.0
        return DONE if self.still >= self.hold else ONGOING


class Chain(Primitive):
    """Run primitives one after another; fails with the first failure."""

    name = "sequence"
    timeout = math.inf

    def __init__(self, name: str, steps: Sequence[Callable[[], Primitive]]):
        super().__init__()
        self.name, self.steps, self.current = name, list(steps), None

    def step(self, robot: Robot, dt: float) -> Result:
        while True:
            if self.current is None:
                if not self.steps:
                    return DONE
                self.current = self.steps.pop(0)()
            status, reason = self.current.tick(robot, dt)
            if status is Status.FAILED:
                robot.sync_commands()
                return status, reason
            if status is Status.ONGOING:
                return ONGOING
            self.current = None
            return ONGOING


def _norm(v: np.ndarray) -> float:
    """``np.linalg.norm`` of a vector, the same bits (its sqrt of the dot), without its checks."""
    return math.sqrt(v.dot(v))


def _wrap(angle: float) -> float:
    """``angle`` [rad] wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def _turn(robot: Robot, yaw: float, goal: float) -> float:
    """The turn [rad] of the hand from ``yaw`` to ``goal`` about world z: the shorter way,
    unless that way passes behind the hand's default yaw for the base (:func:`hand_yaw`),
    where the arm cannot follow (a base that walked around the table carries the arm's
    posture with it, so the shorter way in the world can be the long way for the arm). The
    friction grasp, whose hand also turns half round: :func:`_untwisting`."""
    short = _wrap(goal - yaw)
    if getattr(robot, "jaws", None) is not None:  # the friction grasp, with its half turns
        return _untwisting(robot, yaw, goal)  # (robot.fingers.FRICTION_TURNS)
    ref = hand_yaw(float(robot.base_cmd[2]))
    arm = _wrap(goal - ref) - _wrap(yaw - ref)  # never through ref + pi
    return arm if abs(arm - short) > 1e-9 else short


def _ready_yaw(robot: Robot) -> float:
    """[rad] the hand's yaw at the ready posture for the commanded base yaw."""
    return float(robot.base_cmd[2]) - math.pi / 2


def _twist(robot: Robot, yaw: float) -> float:
    """[rad] the hand's yaw ``yaw`` off its yaw at the ready posture for the base, as far
    as the arm has turned it: not wrapped (a half turn one way is not one the other way for
    the arm), taken nearest the twist the hand's last turn left (``robot.twist``)."""
    now = getattr(robot, "twist", None)
    off = yaw - _ready_yaw(robot)
    return _wrap(off) if now is None else now + _wrap(off - now)


HALF_SLACK = 0.1  # [rad] a twist up to half a turn and this much is one the arm can make


def _untwisting(robot: Robot, yaw: float, goal: float) -> float:
    """The turn [rad] of the hand from ``yaw`` to ``goal`` that leaves the arm twisted at
    most half a turn (and HALF_SLACK: a goal square to a block is a half turn give or take
    the block's own yaw) from its ready yaw (:func:`_twist`), the shorter of those; where the
    two half-turn ways are as short (within 2 HALF_SLACK), the one turning the twist positive,
    which the arm reaches (measured from the ready posture and six grasp poses: every +pi,
    the ready pose and two of the six failed at -pi). A half-turned hand sent back to its
    default yaw by the shorter way in the world (the two ways 180 degrees each, the yaw read
    -179.99 or 180) turned on, and the shoulder, the elbow and the wrist ended on their joint
    limits, the hand 6 cm from every target after (E random8)."""
    now = _twist(robot, yaw)
    to = _wrap(goal - _ready_yaw(robot))
    ways = sorted((t for t in (to - 2 * math.pi, to, to + 2 * math.pi)
                   if abs(t) <= math.pi + HALF_SLACK), key=lambda t: abs(t - now))
    best = ways[0]
    if len(ways) > 1 and abs(ways[1] - now) - abs(best - now) < 2 * HALF_SLACK:
        best = max(ways[:2])
    return best - now


FOLLOW_MAX = 0.01  # [m] a placement goal follows the held block's offset this far (placing)


def point(x: float, y: float, z: float) -> Callable[[Robot], np.ndarray]:
    """A fixed goal [m]."""
    goal = np.array([x, y, z])
    return lambda robot: goal


def placing(block: str, x: float, y: float, z: float,
            frozen: bool = False) -> Callable[[Robot], np.ndarray]:
    """Goal for the site such that the held block's centre goes to (x, y, z) [m]: the block's
    offset in the hand measured every call, or (``frozen``) once, at the first call. A block
    held by friction creeps in the jaws and, once it rests on the table, slides up in them as
    the hand rises: a goal following it would lift the hand after it for ever. Nor is a block
    followed once its offset is FOLLOW_MAX from the first measured: one slipping out of the
    jaws lagged behind the hand, the goal ran ahead of the hand after it, and the arm ended
    with the hand 0.8 m up, beside its joint limits, for every action after (the friction
    grasp, T random1); the hand goes where the block would have been with its first offset,
    and the release's check then reports where the block is."""
    goal = np.array([x, y, z])
    offset: list[np.ndarray] = []

    def fn(robot: Robot) -> np.ndarray:
        if frozen and offset:
            return goal + offset[0]
        now = robot.hand() - robot.block(block)
        if not offset:
            offset.append(now)
        elif _norm(now - offset[0]) > FOLLOW_MAX:
            return goal + offset[0]
        return goal + (offset[0] if frozen else now)

    return fn


def hand_yaw(base_yaw: float) -> float:
    """Hand yaw [rad] for a base yaw: a right angle from the base, snapped to a multiple of
    pi/2 so the held cube stays aligned with the world axes."""
    return round((base_yaw - math.pi / 2) / (math.pi / 2)) * (math.pi / 2)


__all__ = ["Approach", "Chain", "Grip", "MoveHand", "SetGripper", "Settle"]
