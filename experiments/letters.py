"""Agent-driven letter episodes in MuJoCo, measured against the kinematic world.

    python -m experiments.letters [LETTER ...]        # default: every shipped letter

For each letter: the extended solver from ``scattered`` with as many blocks as the letter
needs, in the kinematic world and in MuJoCo. Prints success, moves (both worlds), cycles, sim
time [s], wall time [s] and the geometry of the result: the largest error of a block from its
ideal spot in the letter [mm], the largest drift of a block the agent never moved [mm], and
the blocks off the table. Exit 1 if any MuJoCo episode fails a check of :meth:`Episode.ok`.

The ideal spots follow the letter's relations (``next-on-x-axis a b``: a = b + (w, 0);
``next-on-y-axis a b``: a = b + (0, w)), as offsets from the letter's first block (its
anchor) in the final binding: the letter's belief inferred (typed) from the final percepts.
The episode is run through the public runner (:func:`icarus.runner.run_episode`) on the world
behind a :class:`Watched` view that times its ``advance`` and keeps the actions started.
"""

from __future__ import annotations

import argparse
import statistics
import sys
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

    @property
    def rtf(self) -> float:
        """Real-time factor: sim time / wall time."""
        return self.sim_time / self.wall if self.wall > 0 else float("inf")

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
    watched = Watched(env)
    failed: list[str] = []
    t1 = time.perf_counter()
    for rec in run_episode(agent, watched, max_cycles):
        failed.extend(f"{e.action} {e.reason}" for e in rec.events
                      if e.kind is EventKind.ACTION_FAILED)
    wall = time.perf_counter() - t1
    end = _positions(env)
    binding = binding_of(agent, env, concept.head.pred)
    error = placement_error(binding, concept, layout.block_width, end) if binding else float("inf")
    released = {str(a.args[0]) for a in watched.started if a.name in BLOCKS.moves}
    drift = max((max(abs(end[b][0] - start[b][0]), abs(end[b][1] - start[b][1]))
                 for b in start if b not in released), default=0.0)
    return Episode(
        letter, layout.name, world, bool(agent.success), agent.failure_reason, agent.moves,
        agent.cycle, agent.problem_solving_cycles, env.sim_time, wall, build,
        getattr(env, "physics_time", 0.0), getattr(getattr(env, "robot", None), "ik_time", 0.0),
        wall - watched.advance_time, binding, error, drift, off_table(layout, end), tuple(failed))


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


def table(rows: list[Episode], kinematic: dict[str, int] | None = None) -> str:
    """A fixed-width table of MuJoCo episodes (with the kinematic move count if given)."""
    head = (f"{'letter':6} {'layout':10} {'ok':3} {'moves':>5} {'kin':>4} {'cycles':>6} "
            f"{'ps':>3} {'sim s':>7} {'wall s':>7} {'RTF':>6} {'err mm':>7} {'drift mm':>8}")
    lines = [head, "-" * len(head)]
    for e in rows:
        kin = "" if kinematic is None else str(kinematic.get(e.letter, ""))
        lines.append(
            f"{e.letter:6} {e.layout:10} {'yes' if e.ok() else 'NO':3} {e.moves:5d} {kin:>4} "
            f"{e.cycles:6d} {e.problem_solving_cycles:3d} {e.sim_time:7.1f} {e.wall:7.2f} "
            f"{e.rtf:6.1f} {1000 * e.placement_error:7.2f} {1000 * e.drift:8.2f}")
        for f in e.failed_actions:
            lines.append(f"    FAILED {f}")
        if not e.success:
            lines.append(f"    not built: {e.failure_reason}")
        if e.off_table:
            lines.append(f"    off the table: {' '.join(e.off_table)}")
    return "\n".join(lines)


EPISODE_FIELDS = ("wall_s", "sim_s", "rtf", "physics_s", "ik_s", "cognition_s", "other_s",
                  "build_s")


def episode_row(e) -> dict[str, float]:
    """Times [s] of one agent episode (:class:`Episode`) by ``EPISODE_FIELDS``;
    ``other_s`` = wall − physics − IK − cognition (primitives, bookkeeping)."""
    other = e.wall - e.physics - e.ik - e.cognition
    values = (e.wall, e.sim_time, e.rtf, e.physics, e.ik, e.cognition, other, e.build)
    return dict(zip(EPISODE_FIELDS, values, strict=True))


def episode_table(runs) -> str:
    """Per-run rows and the median row of agent episodes (:class:`Episode`)."""
    cols = ("wall s", "sim s", "RTF", "physics s", "IK s", "cognition s", "other s", "build s")
    rows = [tuple(episode_row(e).values()) for e in runs]
    lines = [f"{'run':8}" + "".join(f"{c:>12}" for c in cols)]
    for i, r in enumerate(rows):
        lines.append(f"{i + 1:<8}" + "".join(f"{v:12.2f}" for v in r))
    med = [statistics.median(col) for col in zip(*rows, strict=True)]
    lines.append(f"{'median':8}" + "".join(f"{v:12.2f}" for v in med))
    wall = med[0]
    lines.append(f"{'share':8}" + " " * 36 + "".join(
        f"{100 * v / wall:11.0f}%" for v in med[3:7]))
    return "\n".join(lines)


def main_times(layout: Layout, runs: int, letter: str) -> int:
    """``--times``: ``runs`` MuJoCo episodes of ``letter`` on ``layout``, their table and the
    split of their wall time; exit 1 if one did not build the letter."""
    episodes = [run(letter, layout, "mujoco") for _ in range(runs)]
    print(table(episodes))
    print()
    print(episode_table(episodes))
    return 0 if all(e.success for e in episodes) else 1


def main(argv: list[str]) -> int:
    k = knowledge()
    letters = argv or list(shipped_letters(k))
    rows, kin = [], {}
    for letter in letters:
        n = len(letter_concept(k, letter).head.args)
        kin[letter] = run(letter, scattered(n), "kinematic", k=k).moves
        rows.append(run(letter, scattered(n), "mujoco", k=k))
        print(table(rows[-1:], kin).splitlines()[-1] if rows[-1].ok() else table(rows[-1:], kin),
              flush=True)
    print()
    print(table(rows, kin))
    total = sum(e.wall + e.build for e in rows)
    print(f"total wall {total:.1f} s; median RTF {statistics.median(e.rtf for e in rows):.1f}; "
          f"most cycles {max(e.cycles for e in rows)}")
    bad = [e.letter for e in rows if not e.ok() or e.moves != kin[e.letter]]
    if bad:
        print(f"FAILED: {' '.join(bad)}")
    return 1 if bad else 0


def cli(argv: list[str] | None = None) -> int:
    """``python -m experiments.letters [LETTER ...]``: the letters checked against the shipped ones
    (an unknown one is a usage error, not a traceback)."""
    ap = argparse.ArgumentParser(prog="python -m experiments.letters", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("letters", nargs="*", metavar="LETTER",
                    help="a letter concept suffix (t, i, l, ...); default: every shipped letter")
    ap.add_argument("--times", action="store_true",
                    help="time --runs MuJoCo episodes of the first letter (default t) on "
                    "--layout: physics, IK, the cognitive cycle and the rest")
    ap.add_argument("--runs", type=int, default=3, help="--times: episodes to take the median of")
    ap.add_argument("--layout", default=str(DEFAULT_LAYOUT), help="--times: layout YAML")
    a = ap.parse_args(argv)
    shipped = shipped_letters(knowledge())
    unknown = [x for x in a.letters if x not in shipped]
    if unknown:
        ap.error(f"no letter {', '.join(unknown)}; shipped: {', '.join(shipped)}")
    if a.times:
        return main_times(load_layout(a.layout), a.runs, (a.letters or ["t"])[0])
    return main(a.letters)


if __name__ == "__main__":
    sys.exit(cli())
