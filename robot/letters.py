"""Agent-driven letter episodes in MuJoCo, measured against the kinematic world.

    python -m robot.letters [LETTER ...]        # default: every shipped letter

For each letter: the extended solver from ``scattered`` with as many blocks as the letter
needs, in the kinematic world and in MuJoCo. Prints success, moves (both worlds), cycles, sim
time [s], wall time [s] and the geometry of the result: the largest error of a block from its
ideal spot in the letter [mm], the largest drift of a block the agent never moved [mm], and
the blocks off the table. Exit 1 if any MuJoCo episode fails a check of :meth:`Episode.ok`.

The ideal spots follow the letter's relations (``next-on-x-axis a b``: a = b + (w, 0);
``next-on-y-axis a b``: a = b + (0, w)), as offsets from the letter's first block (its
anchor) in the final binding, read from the last cycle's beliefs.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from domains.blocks import DOMAIN as BLOCKS
from domains.blocks.geometry import shape
from domains.blocks.layout import Layout, from_mapping
from domains.blocks.world import KinematicWorld
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.events import EventKind
from icarus.knowledge import load_knowledge, parse_goal
from icarus.runner import run_episode
from icarus.terms import Concept, Knowledge

ROOT = Path(__file__).resolve().parents[1]
KNOWLEDGE = tuple(str(ROOT / "conf/knowledge" / f) for f in
                  ("blocks.lisp", "moves.lisp", "letters.lisp"))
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
    return load_knowledge(KNOWLEDGE)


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
    n = len(concept.head.args)
    return f"({concept.head.pred} {' '.join(f'?b{i + 1}' for i in range(n))})"


def ideal_offsets(concept: Concept, width: float) -> tuple[tuple[float, float], ...]:
    """Ideal (x, y) [m] of each head argument relative to the first, from the relations
    (the letter's shape, as the optimal solver sees it: :func:`domains.blocks.geometry.shape`)."""
    cells = shape(concept)
    if cells is None:
        raise ValueError(f"{concept.head.pred}: its relations are not one rigid shape")
    x0, y0 = cells[concept.head.args[0]]
    return tuple(((cells[a][0] - x0) * width, (cells[a][1] - y0) * width)
                 for a in concept.head.args)


def binding_from_beliefs(beliefs, pred: str) -> tuple[str, ...]:
    """The arguments of the first ``(pred ...)`` belief, or ()."""
    for b in beliefs:
        parts = b.strip("()").split()
        if parts and parts[0] == pred:
            return tuple(parts[1:])
    return ()


def scattered(n: int) -> Layout:
    return from_mapping({"name": "scattered", "generator": {"kind": "scattered", "count": n}},
                        "scattered")


def partial_l() -> Layout:
    import yaml

    return from_mapping(yaml.safe_load((ROOT / "conf/layout/partial_L.yaml").read_text()),
                        "partial_L")


def run(letter: str, layout: Layout, world: str = "mujoco", max_cycles: int = MAX_CYCLES,
        k: Knowledge | None = None, on_world=None,
        solver: SolverConfig | None = None, config=None) -> Episode:
    """One episode building ``letter`` on ``layout`` (default: the extended solver).

    ``on_world(world, agent)`` is called once the world is built (tests use it to hook in)."""
    k = k or knowledge()
    concept = letter_concept(k, letter)
    agent = Agent(k, parse_goal(goal_text(concept)),
                  AgentConfig(solver or SolverConfig("extended")), BLOCKS)
    t0 = time.perf_counter()
    if world == "mujoco":
        from .world import MujocoConfig, MujocoWorld

        env = MujocoWorld(layout, config or MujocoConfig())
        env.physics_time = env.robot.ik_time = 0.0
    elif world == "kinematic":
        env = KinematicWorld(layout)
    else:
        raise ValueError(f"unknown world {world!r}; known: mujoco, kinematic")
    build = time.perf_counter() - t0
    if on_world is not None:
        on_world(env, agent)
    start = _positions(env)
    cognition = 0.0
    step = agent.step

    def timed_step(e):
        nonlocal cognition
        s = time.perf_counter()
        try:
            return step(e)
        finally:
            cognition += time.perf_counter() - s

    agent.step = timed_step
    released: set[str] = set()
    failed: list[str] = []
    last = None
    t1 = time.perf_counter()
    for rec in run_episode(agent, env, max_cycles):
        last = rec
        released.update(a.split()[1] for a in rec.actions if a.startswith("(*release"))
        failed.extend(f"{e.action} {e.reason}" for e in rec.events
                      if e.kind is EventKind.ACTION_FAILED)
    wall = time.perf_counter() - t1
    end = _positions(env)
    binding = binding_from_beliefs(last.beliefs if last else (), concept.head.pred)
    error = placement_error(binding, concept, layout.block_width, end) if binding else float("inf")
    drift = max((max(abs(end[b][0] - start[b][0]), abs(end[b][1] - start[b][1]))
                 for b in start if b not in released), default=0.0)
    return Episode(
        letter, layout.name, world, bool(agent.success), agent.failure_reason, agent.moves,
        agent.cycle, agent.problem_solving_cycles, env.sim_time, wall, build,
        getattr(env, "physics_time", 0.0), getattr(getattr(env, "robot", None), "ik_time", 0.0),
        cognition, binding, error, drift, off_table(layout, end), tuple(failed))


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
    """``python -m robot.letters [LETTER ...]``: the letters checked against the shipped ones
    (an unknown one is a usage error, not a traceback)."""
    ap = argparse.ArgumentParser(prog="python -m robot.letters", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("letters", nargs="*", metavar="LETTER",
                    help="a letter concept suffix (t, i, l, ...); default: every shipped letter")
    letters = ap.parse_args(argv).letters
    shipped = shipped_letters(knowledge())
    unknown = [x for x in letters if x not in shipped]
    if unknown:
        ap.error(f"no letter {', '.join(unknown)}; shipped: {', '.join(shipped)}")
    return main(letters)


if __name__ == "__main__":
    sys.exit(cli())
