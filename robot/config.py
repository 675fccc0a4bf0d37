"""The MuJoCo world's configuration as plain dataclasses: rates and limits
(:class:`MujocoConfig`), the scene's physics and actuators (:class:`SceneConfig`), the arm
IK's weights and limits (:class:`IKConfig`).

Light on purpose: no mujoco, pinocchio or numpy, so the experiment schema
(:mod:`experiments.schema`, which derives the ``sim`` config from these fields) and a
kinematic sweep's workers read them without importing the simulator (about half a second a
process). :mod:`robot.world`, :mod:`robot.scene` and :mod:`robot.ik` re-export them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

GRASPS = ("weld", "friction")


@dataclass(frozen=True)
class SceneConfig:
    """Physics and actuator parameters of the scene."""

    timestep: float = 0.002  # [s]
    kp_base: float = 20000.0  # [N/m], [N m/rad] for yaw
    kp_arm: float = 800.0  # [N m/rad]
    kp_gripper: float = 20.0  # [N m/rad]
    # the robot's collision hulls touch the table and the blocks (off: it passes through them,
    # faster; on, a block between face-touching neighbours cannot be picked up: docs/robot.md)
    collisions: bool = True
    # MuJoCo's sleeping (mjENBL_SLEEP): a block at rest (every speed under 1 mm/s) stops being
    # simulated until something touches it, a weld takes it or its qpos is written; the robot
    # (actuated) never sleeps. On partial_L it takes the physics time per step with collisions
    # on to about 0.6-0.85 of what it was (either grasp), the move counts and letters unchanged
    # (docs/robot.md, "Sleeping")
    sleep: bool = True
    hulls: str = "mesh"  # robot collision geometry: "mesh" (convex hulls) or "box" (fitted)
    grip_torque: float = 0.3  # [N m] most torque of the gripper motor (URDF effort limit: 1)
    # [s] time constant of the fingertip pads' contacts (MuJoCo's solref; its default 0.02 for
    # every other contact): a cube held by friction crept up to 10 mm along the pads on a walk
    # round the table at 0.02, 4 mm at 0.008; at 0.004-0.006 it crept less, but the pads
    # chattered and let blocks fall in the jaws (letters: docs/robot.md, "Friction, round 3")
    pad_timeconst: float = 0.008
    # ratio of the frictional to the normal contact impedance (elliptic cones) with collisions
    # on: at MuJoCo's default 1 a cube squeezed by the jaws crept down through them at about
    # 1 mm/s (soft friction) and turned in them on a long carry; off, MuJoCo's 1 is kept
    impratio: float = 10.0
    dampratio: float = 1.0  # position actuator damping ratio
    armature: float = 0.1  # [kg m^2] on the robot's active joints
    start_x: float = 0.0  # [m] base start, −y side of the table facing +y
    start_y: float = -0.75  # [m]
    start_yaw: float = math.pi / 2  # [rad]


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
    # the same QP as pink's, built with pinocchio and solved by daqp directly, with its
    # constant parts (posture Hessian, limits) built once (False: through pink, the old path;
    # another solver than daqp always goes through pink)
    lean: bool = True
    # control ticks per IK solve; between solves the arm goes on at the last solve's rate,
    # and a solve corrects what that many solves would (gain 1 - (1 - frame_gain)^every).
    # 1 (50 Hz): on partial_L 39.0 s simulated, 0.39 mm off the spots; 2 (25 Hz) 41.5 s,
    # 0.38 mm; 5 (10 Hz) 52 s, 0.21 mm: the hand settles later, which costs more physics
    # than the solves it saves (docs/benchmarks.md)
    every: int = 1


@dataclass(frozen=True)
class MujocoConfig:
    """Rates and limits of the MuJoCo world."""

    timestep: float = 0.002  # [s] physics step (500 Hz)
    control_decimation: int = 10  # physics steps per control tick (50 Hz IK)
    ticks_per_cycle: int = 25  # control ticks per cognitive cycle (0.5 s)
    max_action_time: float = 40.0  # [s] sim time; a longer action fails
    settle_time: float = 0.3  # [s] simulated at construction so blocks rest on the table
    scene: SceneConfig = field(default_factory=SceneConfig)  # its timestep is overridden
    ik: IKConfig = field(default_factory=IKConfig)
    # how a block is held: "friction" (the fingers squeeze it; turns scene.collisions on) or
    # "weld" (an equality switched on once the fingers have closed on it: faster, and a
    # millimetre more precise; docs/robot.md, "The friction grasp as the default")
    grasp: str = "friction"

    def __post_init__(self) -> None:
        if self.grasp not in GRASPS:
            raise ValueError(f"grasp must be one of {', '.join(GRASPS)}, got {self.grasp!r}")
        if self.grasp == "friction" and not self.scene.collisions:  # said, not ignored
            raise ValueError("scene.collisions=false needs grasp=weld: the friction grasp (the "
                             "default) holds a block by the fingers' contacts")

    @property
    def control_dt(self) -> float:
        """[s] between control ticks."""
        return self.timestep * self.control_decimation

    def scene_config(self) -> SceneConfig:
        """The scene this world compiles: ``scene`` with the physics ``timestep`` (also read by
        the recording viewers, whose qpos layout follows the scene's joints; the friction grasp
        has robot collisions on: __post_init__ refuses them off with it)."""
        return SceneConfig(**{**self.scene.__dict__, "timestep": self.timestep})
