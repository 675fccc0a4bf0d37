"""One agent letter episode in MuJoCo or the kinematic world, and the geometry of its result.

The episode is run through the public runner (:func:`icarus.runner.run_episode`) on the world
behind a :class:`Watched` view that times its ``advance`` and keeps the actions started; in
MuJoCo a control-tick hook counts the contacts (``mjData.ncon`` after each tick's last physics
step). The ideal spots follow the letter's relations (``next-on-x-axis a b``: a = b + (w, 0);
``next-on-y-axis a b``: a = b + (0, w)), as offsets from the letter's first block (its anchor)
in the final binding: the letter's belief inferred (typed) from the final percepts.

The command line and the tables are in :mod:`experiments.letters`.
"""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass

from domains.blocks import DOMAIN as BLOCKS
from domains.blocks import knowledge_paths, letter_goal
from domains.blocks.geometry import shape
from domains.blocks.layout import Layout, from_mapping
from domains.blocks.world import KinematicWorld
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.env import Action, ActionStatus, Environment, Percept
from icarus.events import EventKind
from icarus.knowledge import load_knowledge, parse_goal
from icarus.runner import run_episode
from icarus.terms import Concept, Knowledge
from robot.benchmark import DEFAULT_LAYOUT, load_layout
from robot.world import MujocoConfig, MujocoWorld

MAX_CYCLES = 1500
TOL = 0.003  # [m] placement and drift tolerance of the checks


@dataclass(frozen=True)
class Episode:
    """The outcome of one agent episode (times [s], distances [m])."""

    letter: str
    layout: str
    world: str  # mujoco | kinematic
    success: bool
    failure_reason: str
    moves: int
    cycles: int
    problem_solving_cycles: int
    sim_time: float
    wall: float  # episode only (world construction excluded)
    build: float  # world construction
    physics: float  # mj_step
    ik: float  # pink + daqp
    cognition: float  # Agent.step (perceive, infer, decide, start actions)
    binding: tuple[str, ...]  # the letter's blocks in argument order (empty: not built)
    placement_error: float  # largest distance of a block from its ideal spot
    drift: float  # largest (x, y) displacement of a block the agent never released
    off_table: tuple[str, ...]
    failed_actions: tuple[str, ...]  # "(action) reason" of every FAILED status
    setup: str = ""  # the world and how it holds blocks (:func:`setup_label`)
    steps: int = 0  # physics steps of the episode (MuJoCo)
    contacts_mean: float = 0.0  # contacts per control tick (after its last physics step)
    contacts_max: int = 0
    cpu: float = 0.0  # [s] CPU time of this process in the episode (less load-dependent)

    @property
    def rtf(self) -> float:
        """Real-time factor: sim time / wall time."""
        return self.sim_time / self.wall if self.wall > 0 else float("inf")

    @property
    def cpu_rtf(self) -> float:
        """Real-time factor by CPU time: sim time / the episode's CPU time."""
        return self.sim_time / self.cpu if self.cpu > 0 else float("inf")

    @property
    def physics_per_step(self) -> float:
        """[s] of ``mj_step`` per physics step (MuJoCo's own step timer), 0 without steps."""
        return self.physics / self.steps if self.steps else 0.0

    def ok(self) -> bool:
        """Built, every block within TOL of its spot, no drift past TOL, none off the table."""
        return (self.success and bool(self.binding) and self.placement_error <= TOL
                and self.drift <= TOL and not self.off_table)


def knowledge() -> Knowledge:
    return load_knowledge([str(p) for p in knowledge_paths()])


def letter_concept(k: Knowledge, letter: str) -> Concept:
    """The concept ``letter-<letter>``; unknown letters list the shipped ones."""
    for c in k.concepts:
        if c.head.pred == f"letter-{letter}":
            return c
    raise KeyError(f"no concept letter-{letter}; shipped: {', '.join(shipped_letters(k))}")


def shipped_letters(k: Knowledge) -> tuple[str, ...]:
    return tuple(dict.fromkeys(
        c.head.pred.removeprefix("letter-") for c in k.concepts if c.head.pred.startswith("letter-")))


def goal_text(concept: Concept) -> str:
    """``(letter-x ?b1 ... ?bN)``."""
    return letter_goal(concept.head.pred.removeprefix("letter-"), len(concept.head.args))


def ideal_offsets(concept: Concept, width: float) -> tuple[tuple[float, float], ...]:
    """Ideal (x, y) [m] of each head argument relative to the first, from the relations
    (the letter's shape, as the optimal solver sees it: :func:`domains.blocks.geometry.shape`)."""
    cells = shape(concept)
    if cells is None:
        raise ValueError(f"{concept.head.pred}: its relations are not one rigid shape")
    x0, y0 = cells[concept.head.args[0]]
    return tuple(((cells[a][0] - x0) * width, (cells[a][1] - y0) * width)
                 for a in concept.head.args)


def binding_of(agent: Agent, env: Environment, pred: str) -> tuple[str, ...]:
    """The arguments of the first ``(pred ...)`` belief that holds in ``env`` now (the
    beliefs inferred by the agent's own inference, in their sorted order), or ()."""
    beliefs = agent.inference.infer(env.percepts())
    return next((tuple(str(a) for a in args) for p, args in beliefs.sorted_items()
                 if p == pred), ())


class Watched:
    """An :class:`icarus.env.Environment` seen through: the time spent in ``advance`` [s]
    and the actions started, the rest passed on to the world."""

    def __init__(self, world: Environment):
        self.world = world
        self.advance_time = 0.0
        self.started: list[Action] = []

    @property
    def sim_time(self) -> float:
        return self.world.sim_time

    def percepts(self) -> tuple[Percept, ...]:
        return self.world.percepts()

    def start(self, action: Action) -> None:
        self.started.append(action)
        self.world.start(action)

    def status(self) -> ActionStatus:
        return self.world.status()

    def advance(self) -> None:
        t = time.perf_counter()
        try:
            self.world.advance()
        finally:
            self.advance_time += time.perf_counter() - t


def scattered(n: int) -> Layout:
    return from_mapping({"name": "scattered", "generator": {"kind": "scattered", "count": n}},
                        "scattered")


def random_layout(n: int, seed: int) -> Layout:
    """``n`` blocks placed by the ``random`` generator (conf/layout/random.yaml) with ``seed``."""
    name = f"random{seed}"
    return from_mapping({"name": name, "generator": {"kind": "random", "count": n, "seed": seed}},
                        name)


def setup_label(world: str, config: MujocoConfig | None = None) -> str:
    """``kinematic``, or the MuJoCo grasp with ``+collisions`` when the robot's hulls touch
    the table and blocks without the friction grasp (which always turns them on), and
    ``, no sleep`` when MuJoCo's sleeping is off."""
    if world != "mujoco":
        return world
    config = config or MujocoConfig()
    coll = config.scene.collisions and config.grasp != "friction"
    return (config.grasp + ("+collisions" if coll else "")
            + ("" if config.scene.sleep else ", no sleep"))


class Contacts:
    """A control-tick hook (``MujocoWorld.on_tick``): the contacts after each tick, then the
    previous hook (if any)."""

    def __init__(self, world: Environment):
        self.data = world.data
        self.then = world.on_tick
        self.counts: list[int] = []

    def __call__(self, t: float, state, ctrl) -> None:
        self.counts.append(int(self.data.ncon))
        if self.then is not None:
            self.then(t, state, ctrl)

    def summary(self) -> tuple[float, int]:
        """(mean, max) contacts per tick; (0, 0) before any tick."""
        if not self.counts:
            return 0.0, 0
        return statistics.fmean(self.counts), max(self.counts)


def partial_l() -> Layout:
    return load_layout(DEFAULT_LAYOUT)


def run(letter: str, layout: Layout, world: str = "mujoco", max_cycles: int = MAX_CYCLES,
        k: Knowledge | None = None, on_world=None,
        solver: SolverConfig | None = None, mujoco_config=None) -> Episode:
    """One episode building ``letter`` on ``layout`` (default: the extended solver;
    ``mujoco_config``: a :class:`robot.world.MujocoConfig`, default its defaults).

    ``on_world(world, agent)`` is called once the world is built (tests use it to hook in)."""
    k = k or knowledge()
    concept = letter_concept(k, letter)
    agent = Agent(k, parse_goal(goal_text(concept)),
                  AgentConfig(solver or SolverConfig("extended")), BLOCKS)
    t0 = time.perf_counter()
    env = _world(world, layout, mujoco_config)
    build = time.perf_counter() - t0
    if on_world is not None:
        on_world(env, agent)
    start = _positions(env)
    contacts = None
    if isinstance(env, MujocoWorld):
        contacts = env.on_tick = Contacts(env)
    watched = Watched(env)
    failed: list[str] = []
    t1, c1 = time.perf_counter(), time.process_time()
    for rec in run_episode(agent, watched, max_cycles):
        failed.extend(f"{e.action} {e.reason}" for e in rec.events
                      if e.kind is EventKind.ACTION_FAILED)
    wall, cpu = time.perf_counter() - t1, time.process_time() - c1
    end = _positions(env)
    binding = binding_of(agent, env, concept.head.pred)
    error = placement_error(binding, concept, layout.block_width, end) if binding else float("inf")
    released = {str(a.args[0]) for a in watched.started if a.name in BLOCKS.moves}
    drift = max((max(abs(end[b][0] - start[b][0]), abs(end[b][1] - start[b][1]))
                 for b in start if b not in released), default=0.0)
    mean, most = contacts.summary() if contacts else (0.0, 0)
    steps = len(contacts.counts) * env.config.control_decimation if contacts else 0
    return Episode(
        letter, layout.name, world, bool(agent.success), agent.failure_reason, agent.moves,
        agent.cycle, agent.problem_solving_cycles, env.sim_time, wall, build,
        getattr(env, "physics_time", 0.0), getattr(getattr(env, "robot", None), "ik_time", 0.0),
        wall - watched.advance_time, binding, error, drift, off_table(layout, end), tuple(failed),
        setup_label(world, mujoco_config), steps, mean, most, cpu)


def _world(world: str, layout: Layout, mujoco_config=None) -> Environment:
    if world == "mujoco":
        env = MujocoWorld(layout, mujoco_config or MujocoConfig())
        env.physics_time = env.robot.ik_time = 0.0
        return env
    if world == "kinematic":
        return KinematicWorld(layout)
    raise ValueError(f"unknown world {world!r}; known: mujoco, kinematic")


def placement_error(binding, concept: Concept, width: float, pos) -> float:
    """Largest (x, y) distance [m] of a bound block from its ideal spot off the anchor."""
    ideal = ideal_offsets(concept, width)
    ax, ay = pos[binding[0]][0], pos[binding[0]][1]
    return max(((pos[b][0] - ax - dx) ** 2 + (pos[b][1] - ay - dy) ** 2) ** 0.5
               for b, (dx, dy) in zip(binding, ideal, strict=True))


def off_table(layout: Layout, pos) -> tuple[str, ...]:
    """Blocks whose centre is outside the table top or not resting on it (±5 mm)."""
    t, z = layout.table, layout.block_z()
    return tuple(sorted(b for b, (x, y, bz) in pos.items()
                        if not (t.xmin <= x <= t.xmax and t.ymin <= y <= t.ymax)
                        or abs(bz - z) > 0.005))


def _positions(env) -> dict[str, tuple[float, float, float]]:
    if hasattr(env, "block_positions"):
        return env.block_positions()
    return {p.name: (float(p.get("x")), float(p.get("y")), float(p.get("z")))
            for p in env.percepts() if p.type == "block"}


