"""The one module that knows both joint layouts: MuJoCo ``qpos`` and Pinocchio ``q``.

Frames: world, z up, metres. The robot's active joints (see :data:`robot.assets.ACTIVE_JOINTS`)
are all 1-DoF (prismatic [m] or revolute [rad]), so they map one to one, by name, between
MuJoCo's ``qpos`` addresses and Pinocchio's ``idx_q``. Blocks are MuJoCo free joints:
position [m] then a unit quaternion in MuJoCo's **wxyz** order; Pinocchio (``pin.Quaternion``,
``XYZQUATToSE3``) uses **xyzw**: use :func:`wxyz_to_xyzw` / :func:`xyzw_to_wxyz`, never index
by hand.

``GRASP_FRAME`` is the point between the right gripper's fingertips, fixed to the
``gripper_right_base_link`` frame by :data:`GRASP_OFFSET`; it exists as a Pinocchio frame and
as a MuJoCo site of the same name, both placed from the Pinocchio model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .assets import ACTIVE_JOINTS, BASE_JOINTS, GRIPPER_JOINT, talos_urdf
from .render import mujoco  # GL backend deferred to the first render: see robot.render

GRIPPER_FRAME = "gripper_right_base_link"
GRASP_FRAME = "grasp_right"
GRASP_OFFSET = np.array([0.0, 0.0, -0.150])  # [m] in the gripper base frame: the closed
# fingertips (their arc drops them 19 mm below this point on a 5 cm cube) end above the table


def wxyz_to_xyzw(quat: np.ndarray) -> np.ndarray:
    """MuJoCo quaternion (w, x, y, z) → Pinocchio order (x, y, z, w)."""
    return np.array([quat[1], quat[2], quat[3], quat[0]])


def xyzw_to_wxyz(quat: np.ndarray) -> np.ndarray:
    """Pinocchio quaternion (x, y, z, w) → MuJoCo order (w, x, y, z)."""
    return np.array([quat[3], quat[0], quat[1], quat[2]])


def pin_model() -> pin.Model:
    """The full Pinocchio model from the prepared URDF, with the grasp frame added."""
    model = pin.buildModelFromXML(talos_urdf())
    parent = model.frames[model.getFrameId(GRIPPER_FRAME)]
    placement = parent.placement * pin.SE3(np.eye(3), GRASP_OFFSET)
    model.addFrame(
        pin.Frame(GRASP_FRAME, parent.parentJoint, model.getFrameId(GRIPPER_FRAME), placement,
                  pin.FrameType.OP_FRAME)
    )
    return model


def grasp_site_placement(model: pin.Model) -> tuple[np.ndarray, np.ndarray]:
    """(pos [m], quat wxyz) of the grasp frame in its parent joint's body frame.

    MuJoCo bodies coincide with URDF link frames at their joints, so this places the MuJoCo
    site on the body of the same joint (fixed child links are fused into it)."""
    frame = model.frames[model.getFrameId(GRASP_FRAME)]
    quat = pin.Quaternion(frame.placement.rotation).coeffs()  # xyzw
    return frame.placement.translation.copy(), xyzw_to_wxyz(quat)


def ik_model(full: pin.Model) -> pin.Model:
    """The full model with the base and gripper joints locked at zero (torso + right arm).

    IK runs in the robot base frame: the world target is moved into it with :func:`base_se3`."""
    locked = [full.getJointId(n) for n in (*BASE_JOINTS, GRIPPER_JOINT)]
    return pin.buildReducedModel(full, locked, pin.neutral(full))


def base_se3(x: float, y: float, yaw: float) -> pin.SE3:
    """World pose of the planar base frame (at the floor, under ``base_link``) [m, rad]."""
    return pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw), np.array([x, y, 0.0]))


@dataclass(frozen=True)
class JointMap:
    """Named accessors between a compiled MuJoCo model and the Pinocchio models."""

    mj_qpos: tuple[int, ...]  # qpos address of each ACTIVE_JOINTS entry
    mj_dof: tuple[int, ...]  # dof address of each ACTIVE_JOINTS entry
    pin_q: tuple[int, ...]  # idx_q in the full Pinocchio model of each ACTIVE_JOINTS entry
    ik_names: tuple[str, ...]  # joint names of the IK model, in its q order
    ik_mj_qpos: tuple[int, ...]  # MuJoCo qpos address of each IK joint
    block_qpos: dict[str, int]  # block name -> qpos address of its free joint

    @classmethod
    def build(cls, mj: mujoco.MjModel, full: pin.Model, ik: pin.Model, blocks) -> JointMap:
        def qadr(name: str) -> int:
            return int(mj.jnt_qposadr[mj.joint(name).id])

        ik_names = tuple(ik.names[i] for i in range(1, ik.njoints))
        return cls(
            mj_qpos=tuple(qadr(n) for n in ACTIVE_JOINTS),
            mj_dof=tuple(int(mj.jnt_dofadr[mj.joint(n).id]) for n in ACTIVE_JOINTS),
            pin_q=tuple(full.joints[full.getJointId(n)].idx_q for n in ACTIVE_JOINTS),
            ik_names=ik_names,
            ik_mj_qpos=tuple(qadr(n) for n in ik_names),
            block_qpos={b: qadr(f"{b}_joint") for b in blocks},
        )

    def index(self, name: str) -> int:
        return ACTIVE_JOINTS.index(name)

    def mj_to_pin(self, qpos: np.ndarray, full: pin.Model) -> np.ndarray:
        """Full Pinocchio configuration from a MuJoCo ``qpos``."""
        q = pin.neutral(full)
        q[list(self.pin_q)] = qpos[list(self.mj_qpos)]
        return q

    def pin_to_mj(self, q: np.ndarray, qpos: np.ndarray) -> None:
        """Write a full Pinocchio configuration into a MuJoCo ``qpos`` (robot joints only)."""
        qpos[list(self.mj_qpos)] = q[list(self.pin_q)]

    def ik_q(self, qpos: np.ndarray) -> np.ndarray:
        """IK-model configuration (torso + right arm) from a MuJoCo ``qpos``."""
        return qpos[list(self.ik_mj_qpos)].copy()

    def set_ik_q(self, qpos: np.ndarray, q: np.ndarray) -> None:
        """Write an IK-model configuration into a MuJoCo ``qpos``."""
        qpos[list(self.ik_mj_qpos)] = q

    def base(self, qpos: np.ndarray) -> tuple[float, float, float]:
        """(x [m], y [m], yaw [rad]) of the planar base."""
        return tuple(float(qpos[self.mj_qpos[i]]) for i in range(3))

    def block_pos(self, qpos: np.ndarray, name: str) -> np.ndarray:
        adr = self.block_qpos[name]
        return qpos[adr : adr + 3].copy()

    def block_quat_xyzw(self, qpos: np.ndarray, name: str) -> np.ndarray:
        adr = self.block_qpos[name]
        return wxyz_to_xyzw(qpos[adr + 3 : adr + 7])
