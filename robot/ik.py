"""Differential IK of the right arm with pink: a FrameTask on the grasp frame, a PostureTask,
configuration and velocity limits, solved as a QP by daqp.

The IK model is the torso + right arm (9 joints, base and gripper locked; see
:func:`robot.joints.ik_model`), expressed in the planar base frame at the floor. World targets
are moved into that frame with the base pose (x [m], y [m], yaw [rad]).
"""

from __future__ import annotations

import daqp
import numpy as np
import pinocchio as pin

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .config import IKConfig  # noqa: F401 - re-exported (light: robot.config)
from .joints import GRASP_FRAME, base_se3, ik_model

# pink (and through it qpsolvers and scipy, half a second of imports) is imported only for
# its path (IKConfig.lean false, or another solver than daqp): see ArmIK._pink_setup.
CONFIG_LIMIT_GAIN = 0.5  # pink's ConfigurationLimit default: the share of the way to a limit


class IKError(RuntimeError):
    """The lean IK's QP has no solution (the bounds cross: far outside a joint limit)."""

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


class ArmIK:
    """One differential-IK step per call; keeps its own commanded configuration ``q``."""

    def __init__(self, full: pin.Model, cfg: IKConfig = IKConfig()):
        self.cfg = cfg
        self.model = ik_model(full)
        self.data = self.model.createData()
        self.model.velocityLimit[:] = cfg.velocity_limit
        self.names = tuple(self.model.names[i] for i in range(1, self.model.njoints))
        self.posture = np.array([POSTURE[n] for n in self.names])
        self.frame_id = self.model.getFrameId(GRASP_FRAME)
        if cfg.every < 1:
            raise ValueError(f"IKConfig.every must be at least 1, not {cfg.every}")
        self.lean = cfg.lean and cfg.solver == "daqp"
        self._lean_constants()
        if not self.lean:
            self._pink_setup()
        self._set_posture(self.posture)
        self.ready = self.solve(self.posture, (0.0, 0.0, 0.0), down_pose(*READY, -np.pi / 2))
        self._set_posture(self.ready)

    def _set_posture(self, q: np.ndarray) -> None:
        self.posture_target = q
        if not self.lean:
            self.posture_task.set_target(q)

    def _pink_setup(self) -> None:
        """pink's tasks and limits (the old path; imported here, deferred: heavy)."""
        # deferred: pink (qpsolvers, scipy: half a second), only on the pink path
        from pink.limits import ConfigurationLimit, VelocityLimit
        from pink.tasks import FrameTask, PostureTask  # deferred: as above

        cfg = self.cfg
        self.frame_task = FrameTask(
            GRASP_FRAME,
            position_cost=cfg.position_cost,
            orientation_cost=cfg.orientation_cost,
            lm_damping=cfg.lm_damping,
            gain=cfg.frame_gain,
        )
        self.posture_task = PostureTask(cost=cfg.posture_cost)
        self.limits = (ConfigurationLimit(self.model, CONFIG_LIMIT_GAIN), VelocityLimit(self.model))

    def _lean_constants(self) -> None:
        """What the lean step needs that does not change between steps: the frame task's
        weights, the posture task's Hessian (cost^2 I plus the Tikhonov damping), the limits."""
        n, cfg = self.model.nv, self.cfg
        self.frame_w = np.array([cfg.position_cost] * 3 + [cfg.orientation_cost] * 3)
        self.h_const = (cfg.posture_cost ** 2 + cfg.damping) * np.eye(n)
        self.q_max = self.model.upperPositionLimit.copy()
        self.q_min = self.model.lowerPositionLimit.copy()
        self.v_max = self.model.velocityLimit.copy()
        self.eye = np.eye(n)
        self.no_rows = np.zeros((0, n))
        self.sense = np.zeros(n, dtype=np.intc)
        self.limit_gain = CONFIG_LIMIT_GAIN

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
        q_new = self.advance(q, base, target, dt)
        pin.framesForwardKinematics(self.model, self.data, q_new)
        reached = base_se3(*base) * self.data.oMf[self.frame_id]
        return q_new, float(np.linalg.norm(reached.translation - target.translation))

    def advance(self, q: np.ndarray, base: tuple[float, float, float], target: pin.SE3,
                dt: float) -> np.ndarray:
        """:meth:`step` without the error (the control loop's call: no forward kinematics
        that nobody reads)."""
        if self.lean:
            return self._lean_step(q, base, target, dt)
        return self._pink_step(q, base, target, dt)

    def _pink_step(self, q: np.ndarray, base, target: pin.SE3, dt: float) -> np.ndarray:
        """One step through pink (tasks, limits, qpsolvers): the reference the lean step
        reproduces."""
        import pink  # deferred: pink, as in _pink_setup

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
        return config.integrate(velocity, dt)

    def _lean_step(self, q: np.ndarray, base, target: pin.SE3, dt: float) -> np.ndarray:
        """Pink's QP for (frame task, posture task, configuration and velocity limits), built
        directly: 0.5 dq' H dq + c' dq with box bounds on dq (every IK joint is revolute and
        limited, so both limits are bounds), solved by daqp.

        Frame task (weights W, gain a, LM damping l): e = log(oMf^-1 T), J = -Jlog6(T^-1 oMf)
        J_local, H += (WJ)'(WJ) + l |W a e|^2 I, c += (W a e)'(WJ); posture (cost p, gain 1):
        H += p^2 I, c += p^2 (q - q_posture)."""
        model, data, cfg = self.model, self.data, self.cfg
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        frame = data.oMf[self.frame_id]
        goal = self.local_target(base, target)
        error = pin.log(frame.actInv(goal)).vector
        jac = -pin.Jlog6(goal.actInv(frame)) @ pin.getFrameJacobian(
            model, data, self.frame_id, pin.ReferenceFrame.LOCAL)
        wj = self.frame_w[:, None] * jac
        we = self.frame_w * (-cfg.frame_gain * error)
        h = wj.T @ wj + (cfg.lm_damping * float(we @ we)) * self.eye + self.h_const
        c = -we @ wj + cfg.posture_cost ** 2 * (q - self.posture_target)
        upper = np.minimum(self.limit_gain * (self.q_max - q), dt * self.v_max)
        lower = np.maximum(self.limit_gain * (self.q_min - q), -dt * self.v_max)
        dq, _, flag, _ = daqp.solve(h, c, self.no_rows, upper, lower, self.sense)
        if flag <= 0:
            raise IKError(f"lean IK: daqp found no solution (exit flag {flag})")
        return pin.integrate(model, q, (dq / dt) * dt)


def down_pose(x: float, y: float, z: float, yaw: float) -> pin.SE3:
    """Grasp-frame pose at (x, y, z) [m] with the hand pointing down, rotated ``yaw`` [rad]
    about world z (yaw 0: gripper base frame axes = world axes)."""
    return pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw), np.array([x, y, z]))
