"""Differential IK of the right arm with pink: a FrameTask on the grasp frame, a PostureTask,
configuration and velocity limits, solved as a QP by daqp.

The IK model is the torso + right arm (9 joints, base and gripper locked; see
:func:`robot.joints.ik_model`), expressed in the planar base frame at the floor. World targets
are moved into that frame with the base pose (x [m], y [m], yaw [rad]).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pink
import pinocchio as pin
from pink.limits import ConfigurationLimit, VelocityLimit
from pink.tasks import FrameTask, PostureTask

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .joints import GRASP_FRAME, base_se3, ik_model

# A comfortable posture [rad] for the torso and right arm (IK model order), hand pointing down.
POSTURE = {
    "torso_1_joint": 0.0,
    "torso_2_joint": 0.25,
    "arm_right_1_joint": 0.2,
    "arm_right_2_joint": -0.3,
    "arm_right_3_joint": 0.0,
    "arm_right_4_joint": -1.6,
    "arm_right_5_joint": 0.0,
    "arm_right_6_joint": 0.0,
    "arm_right_7_joint": 0.0,
}


READY = (0.35, -0.25, 0.95)  # [m] hand-down grasp point in the base frame at rest


@dataclass(frozen=True)
class IKConfig:
    """Weights and limits of the differential IK."""

    position_cost: float = 1.0  # [cost/m]
    orientation_cost: float = 0.3  # [cost/rad]
    posture_cost: float = 1e-3  # [cost/rad]
    frame_gain: float = 0.6  # fraction of the task error corrected per IK step
    lm_damping: float = 1e-4
    damping: float = 1e-8
    velocity_limit: float = 2.0  # [rad/s] per joint
    solver: str = "daqp"


class ArmIK:
    """One differential-IK step per call; keeps its own commanded configuration ``q``."""

    def __init__(self, full: pin.Model, cfg: IKConfig = IKConfig()):
        self.cfg = cfg
        self.model = ik_model(full)
        self.data = self.model.createData()
        self.model.velocityLimit[:] = cfg.velocity_limit
        self.names = tuple(self.model.names[i] for i in range(1, self.model.njoints))
        self.posture = np.array([POSTURE[n] for n in self.names])
        self.frame_task = FrameTask(
            GRASP_FRAME,
            position_cost=cfg.position_cost,
            orientation_cost=cfg.orientation_cost,
            lm_damping=cfg.lm_damping,
            gain=cfg.frame_gain,
        )
        self.posture_task = PostureTask(cost=cfg.posture_cost)
        self.posture_task.set_target(self.posture)
        self.limits = (ConfigurationLimit(self.model), VelocityLimit(self.model))
        self.frame_id = self.model.getFrameId(GRASP_FRAME)
        self.ready = self.solve(self.posture, (0.0, 0.0, 0.0), down_pose(*READY, -np.pi / 2))
        self.posture_task.set_target(self.ready)

    def solve(self, q: np.ndarray, base: tuple[float, float, float], target: pin.SE3,
              iterations: int = 400, dt: float = 0.02) -> np.ndarray:
        """Iterate :meth:`step` from ``q`` (offline, e.g. for the ready configuration)."""
        for _ in range(iterations):
            q, _ = self.step(q, base, target, dt)
        return q

    def local_target(self, base: tuple[float, float, float], target: pin.SE3) -> pin.SE3:
        """A world-frame target expressed in the base frame."""
        return base_se3(*base).actInv(target)

    def grasp_pose(self, q: np.ndarray, base: tuple[float, float, float]) -> pin.SE3:
        """World pose of the grasp frame for IK configuration ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return base_se3(*base) * self.data.oMf[self.frame_id]

    def step(
        self, q: np.ndarray, base: tuple[float, float, float], target: pin.SE3, dt: float
    ) -> tuple[np.ndarray, float]:
        """Integrate one IK step of ``dt`` [s] from ``q`` toward the world ``target``.

        Returns the new configuration and the remaining position error [m]."""
        config = pink.Configuration(self.model, self.data, q)
        self.frame_task.set_target(self.local_target(base, target))
        velocity = pink.solve_ik(
            config,
            (self.frame_task, self.posture_task),
            dt,
            solver=self.cfg.solver,
            damping=self.cfg.damping,
            limits=self.limits,
            safety_break=False,
        )
        q_new = config.integrate(velocity, dt)
        pin.framesForwardKinematics(self.model, self.data, q_new)
        reached = base_se3(*base) * self.data.oMf[self.frame_id]
        return q_new, float(np.linalg.norm(reached.translation - target.translation))


def down_pose(x: float, y: float, z: float, yaw: float) -> pin.SE3:
    """Grasp-frame pose at (x, y, z) [m] with the hand pointing down, rotated ``yaw`` [rad]
    about world z (yaw 0: gripper base frame axes = world axes)."""
    return pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw), np.array([x, y, z]))
