"""The robot's state object, passed to every motion primitive: sensing and commands.

Frames: world, z up, metres, radians. Commands are position targets for MuJoCo's position
actuators: the planar base (x, y, yaw), the torso + right arm (from the IK), the gripper.
Reading the state goes through :class:`robot.joints.JointMap`; nothing here indexes qpos raw.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pinocchio as pin

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .assets import BASE_JOINTS, GRIPPER_JOINT
from .ik import ArmIK, IKConfig
from .joints import GRASP_FRAME, JointMap, pin_model
from .render import mujoco  # GL backend deferred to the first render: see robot.render
from .scene import QUARTERS, ROBOT, weld_name

GRIPPER_OPEN = 0.0  # [rad]
GRIPPER_CLOSED = -0.6  # [rad] closed on a 0.05 m cube (visual; the weld holds the block)


def span(indices) -> slice | np.ndarray:
    """Indices as a slice if they run in a row (reading or writing a slice is a view, cheaper
    than a fancy index), else as an index array; either selects the same elements."""
    idx = np.asarray(indices, dtype=int)
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + idx.size)
    return idx


def wake(model, data, body: int) -> None:
    """Wake the tree of ``body`` if MuJoCo's sleeping has put it to sleep (SceneConfig.sleep):
    its sleep policy "never" for one ``mj_forward``, which wakes it, then as it was. A weld
    switched on to a sleeping block 30 cm from the hand diverged within 30 steps (NaN
    accelerations; MuJoCo wakes a tree an active weld ties to an awake one, but that was not
    enough: tests/test_robot_contact.py, the weld test)."""
    tree = int(model.body_treeid[body])
    if tree < 0 or data.tree_asleep[tree] < 0:
        return
    policy = int(model.tree_sleep_policy[tree])
    model.tree_sleep_policy[tree] = int(mujoco.mjtSleepPolicy.mjSLEEP_NEVER)
    try:
        mujoco.mj_forward(model, data)
    finally:
        model.tree_sleep_policy[tree] = policy


class Robot:
    """Sensing and commanding the humanoid inside one MuJoCo model/data pair."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, blocks, ik_cfg: IKConfig):
        self.model = model
        self.data = data
        self.full = pin_model()
        self.ik = ArmIK(self.full, ik_cfg)
        self.jmap = JointMap.build(model, self.full, self.ik.model, blocks)
        self.blocks = tuple(sorted(blocks))
        self.site = model.site(GRASP_FRAME).id
        self.welds = {b: tuple(model.equality(weld_name(b, k)).id for k in range(QUARTERS))
                      for b in self.blocks}
        # every weld's equality id, block by block, and the block of each (held(): one read)
        self._weld_eqs = np.array([eq for b in self.blocks for eq in self.welds[b]], dtype=int)
        self._weld_block = [b for b in self.blocks for _ in self.welds[b]]
        self._block_dof = {b: int(model.jnt_dofadr[model.joint(f"{b}_joint").id])
                           for b in self.blocks}
        self.act = {model.actuator(i).name: i for i in range(model.nu)}
        self.ik_act = tuple(self.act[n] for n in self.ik.names)
        # actuator indices built once (slices where they run in a row, as in the shipped
        # model): apply() writes them every control tick
        self._arm_idx = span(self.ik_act)
        self._base_idx = span([self.act[n] for n in BASE_JOINTS])
        self._grip_idx = self.act[GRIPPER_JOINT]
        # [s] damping over stiffness of each arm actuator: a position servo lags a moving
        # target by lead * speed, and joints with different leads bend a straight hand path
        ik_act = list(self.ik_act)
        self.lead = -model.actuator_biasprm[ik_act, 2] / model.actuator_gainprm[ik_act, 0]
        self.ik_time = 0.0  # [s] wall time spent in IK (benchmark only, never fed back)
        self.jaws = None  # robot.fingers.Jaws with the friction grasp (sim.grasp)
        # the robot's hulls touch table and blocks (sim.scene.collisions): else its fingers
        # pass through a neighbour as the arm does
        self.solid = bool(np.any(model.geom_contype & ROBOT))
        grip = self.jmap.index(GRIPPER_JOINT)
        self._grip_dof = self.jmap.mj_dof[grip]
        self.body_dofs = span([d for i, d in enumerate(self.jmap.mj_dof) if i != grip])
        self._still = np.zeros(len(self.ik_act))  # the arm rate of a tick without an IK step
        self.sync_commands()
        # [rad] the hand's yaw off its ready yaw for the base, as the arm has turned it (not
        # wrapped: robot.primitives._twist), kept by the friction grasp's hand turns; None:
        # taken from the hand's yaw, wrapped, at the next turn (so, after a restored state)
        self.twist: float | None = None

    # -- sensing -------------------------------------------------------------------------
    def base(self) -> tuple[float, float, float]:
        """Measured base (x [m], y [m], yaw [rad])."""
        return self.jmap.base(self.data.qpos)

    def hand(self) -> np.ndarray:
        """Measured grasp-site position [m] (world)."""
        return self.data.site_xpos[self.site].copy()

    def block(self, name: str) -> np.ndarray:
        return self.jmap.block_pos(self.data.qpos, name)

    def block_yaw(self, name: str) -> float:
        """Yaw [rad] of a (resting, upright) block about world z."""
        r = self.data.xmat[self.model.body(name).id]
        return math.atan2(r[3], r[0])

    def hand_yaw(self) -> float:
        """Measured yaw [rad] of the grasp site about world z (hand down)."""
        r = self.data.site_xmat[self.site]
        return math.atan2(r[3], r[0])

    def grip_twist(self, name: str) -> tuple[int, float]:
        """The weld quarter for holding ``name`` as it is now, and the residual [rad]: the
        turn about z the weld would still give the block (the hand's yaw off the block's
        nearest face-aligned yaw)."""
        rel = self.hand_yaw() - self.block_yaw(name)
        k = round(rel / (math.pi / 2))
        return k % QUARTERS, rel - k * math.pi / 2

    def block_speed(self, name: str) -> float:
        """Linear speed [m/s] of a block's free joint."""
        adr = self._block_dof[name]
        return float(np.linalg.norm(self.data.qvel[adr : adr + 3]))

    def held(self) -> str | None:
        on = np.flatnonzero(self.data.eq_active[self._weld_eqs])
        if on.size:
            return self._weld_block[on[0]]
        return self.jaws.pinched(self.data) if self.jaws is not None else None  # friction

    def robot_speed(self) -> float:
        """Largest speed of the robot's active joints but the gripper [m/s or rad/s] (jaws
        squeezing a block by friction never quite rest: contact chatter)."""
        return float(np.max(np.abs(self.data.qvel[self.body_dofs])))

    def gripper_angle(self) -> float:
        """Measured gripper joint angle [rad] (GRIPPER_OPEN wide open, lower closing)."""
        return float(self.data.qpos[self.jmap.mj_qpos[self.jmap.index(GRIPPER_JOINT)]])

    def gripper_speed(self) -> float:
        """Speed of the gripper joint [rad/s]."""
        return abs(float(self.data.qvel[self._grip_dof]))

    # -- commands ------------------------------------------------------------------------
    def sync_commands(self) -> None:
        """Commanded targets := the measured configuration (hold still)."""
        qpos = self.data.qpos
        self.q_cmd = self.jmap.ik_q(qpos)
        self.base_cmd = np.array(self.base())
        self.gripper_cmd = self.gripper_angle()
        self.hand_cmd = self.ik.grasp_pose(self.q_cmd, tuple(self.base_cmd))
        self.hand_bias = np.zeros(3)  # [m] integral correction of the IK target (MoveHand)
        self.qd_cmd = np.zeros(len(self.q_cmd))  # [rad/s] arm command rate of the last IK step
        self._ik_rate = self.qd_cmd
        self._ik_wait = 0  # control ticks until the next IK solve

    def ik_step(self, target: pin.SE3, dt: float) -> None:
        """One IK step toward a world target (:meth:`robot.ik.ArmIK.advance`)."""
        if self._ik_wait > 0:  # between solves: on along the last solve's rate
            self._ik_wait -= 1
            self.qd_cmd = self._ik_rate
            self.q_cmd = self.q_cmd + self._ik_rate * dt
            return
        start = time.perf_counter()
        k = self.ik.cfg.every
        q = self.ik.advance(self.q_cmd, tuple(self.base_cmd), target, k * dt)
        self._ik_rate = self.qd_cmd = (q - self.q_cmd) / (k * dt)
        self.q_cmd = self.q_cmd + self._ik_rate * dt if k > 1 else q
        self._ik_wait = k - 1
        self.ik_time += time.perf_counter() - start

    def weld(self, block: str | None) -> None:
        """Attach ``block`` to the grasp site as it is held now (None: release every weld).

        Of the block's quarter-turn welds, the one whose frame is nearest the hand's, so the
        weld does not turn the block (a 90 degree snap would swing its corners into
        neighbours)."""
        quarter = self.grip_twist(block)[0] if block is not None else -1
        if block is not None:
            wake(self.model, self.data, self.model.body(block).id)
            self.hold_as_is(self.welds[block][quarter])
        for b, eqs in self.welds.items():
            for k, eq in enumerate(eqs):
                self.data.eq_active[eq] = 1 if b == block and k == quarter else 0

    def active_welds(self) -> np.ndarray:
        """The ids of the weld equalities switched on (at most one: :meth:`weld`)."""
        return self._weld_eqs[self.data.eq_active[self._weld_eqs] != 0]

    def hold_as_is(self, eq: int) -> None:
        """Move weld ``eq``'s block site onto the grasp point as they are now, so the weld
        holds the block where the jaws closed on it instead of drawing it onto the grasp
        point: a pull of a few millimetres jerked the cube between the fingertips and threw
        the force-limited jaws open (from 50 to 85 mm), into the neighbours. The site keeps its
        quarter-turn orientation: the weld still squares the block to the hand (at most
        ``Grip.twist``, 0.03 rad), so a block dropped between two neighbours fits (turned, it
        landed on their edges, 3.2 mm off)."""
        site = int(self.model.eq_obj2id[eq])
        body = int(self.model.site_bodyid[site])
        rot = self.data.xmat[body].reshape(3, 3)
        self.model.site_sameframe[site] = 0  # else MuJoCo puts it at the body's frame
        self.model.site_pos[site] = rot.T @ (self.data.site_xpos[self.site] - self.data.xpos[body])

    def apply(self) -> None:
        """Write the commanded targets to ``data.ctrl``.

        The arm's targets lead the IK configuration by ``lead * qd_cmd`` (velocity feedforward:
        the servo's force becomes kp (q_cmd - q) + kv (qd_cmd - qd)), so every joint tracks a
        moving target without lag and the hand keeps to the commanded straight line; the rate
        is used once (a tick without an IK step commands a still arm)."""
        ctrl = self.data.ctrl
        ctrl[self._base_idx] = self.base_cmd
        ctrl[self._arm_idx] = self.q_cmd + self.lead * self.qd_cmd
        self.qd_cmd = self._still  # never written in place: every writer assigns a new array
        ctrl[self._grip_idx] = self.gripper_cmd
