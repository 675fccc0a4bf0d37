"""Differential IK of the right arm with pink: a FrameTask on the grasp frame, a PostureTask,
configuration and velocity limits, solved as a QP by daqp.

The IK model is the torso + right arm (9 joints, base and gripper locked; see
:func:`robot.joints.ik_model`), expressed in the planar base frame at the floor. World targets
are moved into that frame with the base pose (x [m], y [m], yaw [rad]).
"""

from __future__ import annotations

import functools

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
        # one solve stands for ``every`` ticks: it corrects what ``every`` steps of the gain
        # would have, 1 - (1 - gain)^every of the error (the same convergence per second)
        a = cfg.frame_gain
        self.frame_gain = a if cfg.every == 1 else 1.0 - (1.0 - a) ** cfg.every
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
            gain=self.frame_gain,
        )
        self.posture_task = PostureTask(cost=cfg.posture_cost)
        self.limits = (ConfigurationLimit(self.model, CONFIG_LIMIT_GAIN), VelocityLimit(self.model))

    def _lean_constants(self) -> None:
        """What the lean step needs that does not change between steps: the frame task's
        weights (and with the gain folded in), the posture task's Hessian (cost^2 I plus the
        Tikhonov damping: a scalar on the diagonal), the limits."""
        n, cfg = self.model.nv, self.cfg
        self.frame_w = np.array([cfg.position_cost] * 3 + [cfg.orientation_cost] * 3)
        self.frame_wcol = self.frame_w[:, None]
        self.frame_wgain = -self.frame_gain * self.frame_w
        self.h_diag = cfg.posture_cost ** 2 + cfg.damping
        self.posture_w = cfg.posture_cost ** 2
        self.q_max = self.model.upperPositionLimit.copy()
        self.q_min = self.model.lowerPositionLimit.copy()
        self.v_max = self.model.velocityLimit.copy()
        self.q_limits = np.stack([self.q_max, self.q_min])  # rows: upper, lower
        self.limit_gains = np.array([[CONFIG_LIMIT_GAIN], [-CONFIG_LIMIT_GAIN]])
        self._h = np.empty((n, n))  # the Hessian, rebuilt in place every step
        self._h_diag = self._h.reshape(-1)[:: n + 1]  # a view of its diagonal
        self.no_rows = np.zeros((0, n))
        self.sense = np.zeros(n, dtype=np.intc)
        self._v_step = (None, None)  # (dt, dt * v_max) of the last step: dt rarely changes
        self._base = (None, None)  # (base, its inverse pose) of the last step
        self._fk = (None, None)  # (q bytes, grasp frame pose) of the last grasp_pose

    def solve(self, q: np.ndarray, base: tuple[float, float, float], target: pin.SE3,
              iterations: int = 400, dt: float = 0.02) -> np.ndarray:
        """Iterate :meth:`step` from ``q`` (offline, e.g. for the ready configuration)."""
        for _ in range(iterations):
            q, _ = self.step(q, base, target, dt)
        return q

    def local_target(self, base: tuple[float, float, float], target: pin.SE3) -> pin.SE3:
        """A world-frame target expressed in the base frame."""
        return base_se3(*base).actInv(target)

    def _base_inverse(self, base: tuple[float, float, float]) -> pin.SE3:
        """The inverse world pose of ``base``, kept while the base command stands still (it
        changes only while the base walks)."""
        if self._base[0] != base:
            self._base = (base, base_se3(*base).inverse())
        return self._base[1]

    def _frame(self, q: np.ndarray) -> pin.SE3:
        """Base-frame pose of the grasp frame for ``q`` (forward kinematics, that frame only;
        kept for the last ``q``: while the base walks the arm command stands still)."""
        key = q.tobytes()
        if self._fk[0] != key:
            pin.forwardKinematics(self.model, self.data, q)
            self._fk = (key, pin.SE3(pin.updateFramePlacement(self.model, self.data,
                                                              self.frame_id)))
        return self._fk[1]

    def grasp_pose(self, q: np.ndarray, base: tuple[float, float, float]) -> pin.SE3:
        """World pose of the grasp frame for IK configuration ``q``."""
        return base_se3(*base) * self._frame(q)

    def step(
        self, q: np.ndarray, base: tuple[float, float, float], target: pin.SE3, dt: float
    ) -> tuple[np.ndarray, float]:
        """Integrate one IK step of ``dt`` [s] from ``q`` toward the world ``target``.

        Returns the new configuration and the remaining position error [m]."""
        q_new = self.advance(q, base, target, dt)
        reached = self.grasp_pose(q_new, base)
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
        H += p^2 I, c += p^2 (q - q_posture). Built with as few temporaries as it takes: the
        sign of J is folded into c (H does not see it), the diagonal terms are one scalar added
        in place, and the step is integrated as q + dq (revolute joints: pinocchio's
        ``integrate`` is that sum)."""
        model, data, fid = self.model, self.data, self.frame_id
        pin.computeJointJacobians(model, data, q)
        frame = pin.updateFramePlacement(model, data, fid)
        goal = self._base_inverse(base) * target
        we = self.frame_wgain * pin.log6(frame.actInv(goal)).vector
        wj = self.frame_wcol * (pin.Jlog6(goal.actInv(frame)) @ pin.getFrameJacobian(
            model, data, fid, pin.ReferenceFrame.LOCAL))
        h = np.matmul(wj.T, wj, out=self._h)
        self._h_diag += self.h_diag + self.cfg.lm_damping * we.dot(we)
        c = we @ wj
        c += self.posture_w * (q - self.posture_target)
        if self._v_step[0] != dt:
            self._v_step = (dt, dt * self.v_max)
        # both limits in one pass: min(g (q_max - q), v dt) and -min(-g (q_min - q), v dt),
        # i.e. max(g (q_min - q), -v dt), bit for bit
        bound = np.minimum(self.limit_gains * (self.q_limits - q), self._v_step[1])
        dq, _, flag, _ = daqp.solve(h, c, self.no_rows, bound[0], -bound[1], self.sense)
        if flag <= 0:
            raise IKError(f"lean IK: daqp found no solution (exit flag {flag})")
        return q + dq


def down_pose(x: float, y: float, z: float, yaw: float) -> pin.SE3:
    """Grasp-frame pose at (x, y, z) [m] with the hand pointing down, rotated ``yaw`` [rad]
    about world z (yaw 0: gripper base frame axes = world axes)."""
    return pin.SE3(yaw_rotation(yaw), np.array([x, y, z]))


@functools.lru_cache(maxsize=16)
def yaw_rotation(yaw: float) -> np.ndarray:
    """The rotation of ``yaw`` [rad] about z (read-only, shared: a hand target keeps its yaw
    for most ticks, and pin.SE3 copies it)."""
    r = pin.utils.rpyToMatrix(0.0, 0.0, yaw)
    r.flags.writeable = False
    return r
