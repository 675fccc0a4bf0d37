"""The MuJoCo humanoid world: an :class:`icarus.env.Environment` over physics.

Time: physics steps of ``timestep`` [s]; a control tick every ``control_decimation`` steps
(IK + actuator targets); a cognitive cycle (:meth:`MujocoWorld.advance`) every
``ticks_per_cycle`` ticks. Single-threaded and fixed-step, so the same layout and config give
the same ``mj_getState(mjSTATE_INTEGRATION)`` at every tick, in any process.
"""

from __future__ import annotations

import math
import sys
from collections import deque
from collections.abc import Callable

import numpy as np

from domains.blocks.layout import Layout
from icarus.env import Action, ActionStatus, Percept, Status
from icarus.errors import IcarusError

from . import actions
from .config import GRASPS, IKConfig, MujocoConfig, SceneConfig  # noqa: F401 - re-exported
from .control import GRIPPER_OPEN, Robot, span
from .fingers import Jaws
from .ik import IKError
from .primitives import Primitive
from .render import mujoco  # GL backend deferred to the first render: see robot.render
from .scene import compile_scene, home_qpos

STATE = mujoco.mjtState.mjSTATE_INTEGRATION
# warnings after which MuJoCo resets the simulation: the physics has diverged
UNSTABLE = [int(getattr(mujoco.mjtWarning, f"mjWARN_BAD{w}")) for w in ("QPOS", "QVEL", "QACC")]
UNSTABLE_SPAN = span(UNSTABLE)  # a slice: MuJoCo numbers them in a row
STEP_TIMER = int(mujoco.mjtTimer.mjTIMER_STEP)
SETTLE_DRIFT = 0.01  # [m] a block further than this from its layout spot after settling
WARNINGS: deque[str] = deque(maxlen=8)  # MuJoCo's latest warning texts (see _quiet_mujoco)


class SimulationError(IcarusError):
    """The physics diverged (a timestep too large, a bad model): the run cannot go on."""


def _quiet_mujoco() -> None:
    """MuJoCo prints warnings and appends them to MUJOCO_LOG.TXT in the working directory:
    collect them in WARNINGS instead (a world raises SimulationError on the ones that mean
    divergence), so nothing is written outside the output folder. Process-wide, as MuJoCo's
    log settings are."""
    cfg = mujoco.MjLogConfig.get()
    cfg.logto_file = False
    cfg.set()
    mujoco.set_mju_user_warning(WARNINGS.append)


_quiet_mujoco()


def _ik_failure(exc: BaseException) -> bool:
    """An IK step that found no solution: the lean IK's IKError, or pink's PinkError (pink
    is imported only on its path, so an exception of it needs it loaded)."""
    pink_errors = sys.modules.get("pink.exceptions")
    return isinstance(exc, IKError) or (
        pink_errors is not None and isinstance(exc, pink_errors.PinkError))


class MujocoWorld:
    """Talos at a table of cubes; implements :class:`icarus.env.Environment`."""

    def __init__(self, layout: Layout, config: MujocoConfig = MujocoConfig()):
        self.layout = layout
        self.config = config
        friction = config.grasp == "friction"
        scene = config.scene_config()
        self.model, self.spec = compile_scene(layout, scene)
        self.data = mujoco.MjData(self.model)
        self.data.qpos[:] = home_qpos(self.model, scene)
        self.robot = Robot(self.model, self.data, [b.name for b in layout.blocks], config.ik)
        if friction:
            self.robot.jaws = Jaws(self.model, self.robot.blocks)
        self.robot.jmap.set_ik_q(self.data.qpos, self.robot.ik.ready)
        mujoco.mj_forward(self.model, self.data)
        self.robot.sync_commands()
        self.on_tick: Callable[[float, np.ndarray, np.ndarray], None] | None = None
        self._controller: Primitive | None = None
        self._status = ActionStatus(None, Status.IDLE)
        self._action_start = 0.0
        self._physics_zero = 0.0  # [s] MuJoCo's mj_step timer when physics_time was zeroed
        self.ticks = 0
        # read every tick: MuJoCo's warning counters (a view into mjData, not a copy), the
        # control period, and each block's qpos address as one index array (percepts)
        self._warnings = self.data.warning.number
        self._state_size = mujoco.mj_stateSize(self.model, STATE)  # state(): every tick, recorded
        self._dt = config.control_dt
        self._sleep_policy = self.model.tree_sleep_policy.copy()  # as compiled (_keep_awake)
        self._block_tree = {b: int(self.model.body_treeid[self.model.body(b).id])
                            for b in self.robot.blocks}
        self._block_xyz = np.array([[self.robot.jmap.block_qpos[b] + i for i in range(3)]
                                    for b in self.robot.blocks], dtype=int).reshape(-1, 3)
        for _ in range(round(config.settle_time / config.control_dt)):
            self._tick()
        self._check_settled()
        self.data.time = 0.0

    @property
    def physics_time(self) -> float:
        """[s] wall time in ``mj_step`` (benchmark only): MuJoCo's own step timer, so the
        control loop times nothing itself; assigning sets the origin (``= 0.0``: from now)."""
        return self.data.timer[STEP_TIMER].duration - self._physics_zero

    @physics_time.setter
    def physics_time(self, value: float) -> None:
        self._physics_zero = self.data.timer[STEP_TIMER].duration - value

    @classmethod
    def action_names(cls) -> tuple[str, ...]:
        """The actions this world accepts (robot.actions.REGISTRY), known without building
        one (checked against the knowledge before a run: icarus.execute.check_actions)."""
        return tuple(actions.REGISTRY)

    # -- Environment -----------------------------------------------------------------------
    @property
    def sim_time(self) -> float:
        """[s] since the episode began (after the initial settling)."""
        return float(self.data.time)

    def percepts(self) -> tuple[Percept, ...]:
        w = self.layout.block_width
        out = []
        xyz = self.data.qpos[self._block_xyz].tolist()  # every block's centre in one read
        for name, pos in zip(self.robot.blocks, xyz, strict=True):
            x, y, z = (round(v, 4) + 0.0 for v in pos)  # no -0.0
            out.append(Percept("block", name, (
                ("x", x), ("y", y), ("z", z), ("width", w), ("shape", "cube"))))
        held = self.robot.held()
        out.append(Percept("gripper", self.layout.grippers[0], (("status", held or "empty"),)))
        t, r = self.layout.table, self.layout.reach
        out.append(Percept("table", "t1", (
            ("xmin", t.xmin), ("xmax", t.xmax), ("ymin", t.ymin), ("ymax", t.ymax),
            ("height", t.height))))
        out.append(Percept("robot", "mahru", (
            ("reach-xmin", r.xmin), ("reach-xmax", r.xmax), ("reach-ymin", r.ymin),
            ("reach-ymax", r.ymax))))
        return tuple(out)

    def start(self, action: Action) -> None:
        """Begin an action (unknown name: :class:`icarus.errors.ActionError`)."""
        made = actions.make(action.name, self.robot, self.layout, tuple(action.args))
        self._action_start = self.sim_time
        self._keep_awake(str(action.args[0]) if action.args else None)
        if isinstance(made, str):
            self._controller = None
            self._status = ActionStatus(action, Status.FAILED, made)
        else:
            self._controller = made
            self._status = ActionStatus(action, Status.ONGOING)

    def status(self) -> ActionStatus:
        return self._status

    def _keep_awake(self, block: str | None) -> None:
        """MuJoCo may not put ``block`` (the one an action names) to sleep until the next
        action starts; every other block may sleep again (``SceneConfig.sleep``).

        Else a block held still for 20 ms (``mjMINAWAKE`` steps under MuJoCo's sleep
        tolerance) fell asleep the very step the weld let it go, or the jaws did, a few mm
        above the table, and stayed there, floating (measured: 20 of the first 48 letter
        episodes unbuilt). Held, released and settling, it stays awake, and so does any
        neighbour it touches (an island sleeps as one)."""
        policy = self.model.tree_sleep_policy
        policy[:] = self._sleep_policy
        tree = self._block_tree.get(block) if block is not None else None
        if tree is not None:
            policy[tree] = int(mujoco.mjtSleepPolicy.mjSLEEP_NEVER)

    def advance(self) -> None:
        """Run ``ticks_per_cycle`` control ticks."""
        for _ in range(self.config.ticks_per_cycle):
            self._tick()

    # -- physics ---------------------------------------------------------------------------
    def _tick(self) -> None:
        if self._controller is not None:
            action = self._status.action
            try:
                result, reason = self._controller.tick(self.robot, self._dt)
            except Exception as exc:  # an infeasible IK step fails the action, not the run
                if not _ik_failure(exc):
                    raise
                result, reason = Status.FAILED, f"{action.name}: IK failed ({exc})"
                self.robot.sync_commands()
            if result is Status.ONGOING and (
                    self.sim_time - self._action_start > self.config.max_action_time):
                result = Status.FAILED
                reason = f"{action.name}: took longer than {self.config.max_action_time} s"
                self.robot.sync_commands()
            if result is not Status.ONGOING:
                self._controller = None
                self._status = ActionStatus(action, result, reason)
        self.robot.apply()
        mujoco.mj_step(self.model, self.data, nstep=self.config.control_decimation)
        self._check_stable()
        self.ticks += 1
        if self.on_tick is not None:
            self.on_tick(self.sim_time, self.state(), self.data.ctrl.copy())

    def _check_stable(self) -> None:
        """Raise SimulationError if MuJoCo found the state diverged (it then resets it)."""
        if not any(self._warnings[UNSTABLE_SPAN].tolist()):
            return
        text = WARNINGS[-1] if WARNINGS else "bad position, velocity or acceleration"
        raise SimulationError(
            f"MuJoCo simulation unstable: {text.strip()} (sim.timestep = "
            f"{self.config.timestep} s; the shipped 0.002 s is stable)")

    def _check_settled(self) -> None:
        """After settling every block rests where the layout put it (a diverged simulation
        drops blocks through the table without a warning)."""
        z = self.layout.block_z()
        for b in self.layout.blocks:
            p = [float(v) for v in self.robot.block(b.name)]
            if not all(map(math.isfinite, p)) or math.dist(p, (b.x, b.y, z)) > SETTLE_DRIFT:
                raise SimulationError(
                    f"MuJoCo simulation unstable while settling: block {b.name} ended at "
                    f"({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, not on the table at "
                    f"({b.x}, {b.y}) (sim.timestep = {self.config.timestep} s; the shipped "
                    "0.002 s is stable)")

    def state(self) -> np.ndarray:
        """``mj_getState(mjSTATE_INTEGRATION)``: time, qpos, qvel, act, ctrl, eq_active, ..."""
        out = np.empty(self._state_size)
        mujoco.mj_getState(self.model, self.data, out, STATE)
        return out

    def restore_state(self, state: np.ndarray) -> None:
        """Set the integration state and recompute derived quantities (``mj_forward``).

        Controller and command state are not part of it: the robot holds still afterwards.
        Nor is MuJoCo's sleep state: a block asleep here whose position or velocity the state
        changes is woken by ``mj_forward``; one the state leaves where it is, at rest, may stay
        asleep, at the same position. A weld active in the state
        holds its block where the state has it in the hand (``Robot.weld`` moved the block's
        weld site onto the grasp point when it switched on; this world's site is where the
        model or its own last weld put it, so it is moved again, from the restored poses)."""
        mujoco.mj_setState(self.model, self.data, np.asarray(state, dtype=float), STATE)
        mujoco.mj_forward(self.model, self.data)
        active = [int(eq) for eq in self.robot.active_welds()]
        for eq in active:
            self.robot.hold_as_is(eq)
        if active:
            mujoco.mj_forward(self.model, self.data)
        self._controller = None
        self.robot.sync_commands()
        self.robot.twist = None  # the arm's twist as restored: from the hand's yaw

    def displace_block(self, name: str, x: float, y: float) -> None:
        """Move block ``name`` to (x, y) at its height, at rest (a push; domains.blocks.faults)."""
        j = self.model.joint(f"{name}_joint")
        a, d = int(j.qposadr[0]), int(j.dofadr[0])
        self.data.qpos[a : a + 2] = (x, y)
        self.data.qvel[d : d + 6] = 0.0
        mujoco.mj_forward(self.model, self.data)

    def drop_held(self, x: float | None = None, y: float | None = None) -> None:
        """Switch the grasp weld off: the held block falls where it is (a slip; domains.blocks.faults;
        ``x``, ``y`` are ignored, physics decides where it lands, so None is returned)."""
        held = self.robot.held()
        self._keep_awake(held)  # falling, it must not sleep (a fault needs no action to run)
        self.robot.weld(None)
        if self.robot.jaws is not None or self.robot.solid:  # the jaws spring open (else,
            # robot collisions on, the closed jaws would go on holding the block by friction)
            self.robot.gripper_cmd = GRIPPER_OPEN
            self.robot.apply()
        mujoco.mj_forward(self.model, self.data)

    def block_positions(self) -> dict[str, tuple[float, float, float]]:
        """Block centres [m], world frame, unrounded."""
        return {b: tuple(float(v) for v in self.robot.block(b)) for b in self.robot.blocks}

    def render(self, path: str, width: int = 640, height: int = 480,
               camera="overview") -> None:
        """Offscreen PNG of the scene (set ``MUJOCO_GL=osmesa`` before importing mujoco)."""
        # deferred: robot.render (OpenGL probe), only when a render is asked for
        from .render import render_png

        render_png(self.model, self.data, path, width, height, camera)
