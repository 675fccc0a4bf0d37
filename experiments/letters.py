"""Agent-driven letter episodes in MuJoCo, measured against the kinematic world.

    python -m experiments.letters [LETTER ...]        # default: every shipped letter
    python -m experiments.letters --random 10 --jobs 2 [--grasp weld [--no-collisions]]
                                                      # [--no-sleep]
    python -m experiments.letters --times --compare   # partial_L: weld, +collisions, friction,
                                                      # the last two again without sleeping

For each letter and layout (``scattered`` with as many blocks as the letter needs, unless
``--no-scattered``, and ``--random N`` layouts of the ``random`` generator, seeds 0..N-1, as
many blocks): the extended solver in the kinematic world and in MuJoCo. Prints success, moves
(both worlds), cycles, sim time [s], wall time [s], real-time factor, the geometry of the
result (the largest error of a block from its ideal spot in the letter [mm], the largest drift
of a block the agent never moved [mm], the blocks off the table), physics time per step [µs]
(MuJoCo's own ``mj_step`` timer) and contacts per control tick (mean, max), then a summary row.
Progress goes to stderr. Exit 1 if any MuJoCo episode fails a check of :meth:`Episode.ok` or
makes another number of moves than the kinematic world.

``--times``: ``--runs`` episodes of one letter on ``--layout`` (default partial_L) and the split
of their wall time; ``--compare`` interleaves five setups in each round (weld, weld with robot
collisions, friction grasp; the last two again without MuJoCo's sleeping), so their ratios are
measured under the same load.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
from concurrent.futures import ProcessPoolExecutor

from experiments.letter_episode import (
    MAX_CYCLES,
    TOL,
    Contacts,
    Episode,
    Watched,
    binding_of,
    goal_text,
    ideal_offsets,
    knowledge,
    letter_concept,
    off_table,
    partial_l,
    placement_error,
    random_layout,
    run,
    scattered,
    setup_label,
    shipped_letters,
)
from robot.benchmark import DEFAULT_LAYOUT, load_layout
from robot.world import GRASPS, MujocoConfig

__all__ = ["MAX_CYCLES", "TOL", "Contacts", "Episode", "Watched", "binding_of", "goal_text",
           "ideal_offsets", "knowledge", "letter_concept", "off_table", "partial_l",
           "placement_error", "random_layout", "run", "scattered", "setup_label",
           "shipped_letters", "table", "summary", "episode_row", "episode_table", "cli"]

HEAD = (f"{'letter':6} {'layout':10} {'ok':3} {'moves':>5} {'kin':>4} {'cycles':>6} "
        f"{'ps':>3} {'sim s':>7} {'wall s':>7} {'RTF':>6} {'err mm':>7} {'drift mm':>8} "
        f"{'phys us':>7} {'con':>5} {'max':>4}")


def _row(e: Episode, kin: str) -> str:
    return (f"{e.letter:6} {e.layout:10} {'yes' if e.ok() else 'NO':3} {e.moves:5d} {kin:>4} "
            f"{e.cycles:6d} {e.problem_solving_cycles:3d} {e.sim_time:7.1f} {e.wall:7.2f} "
            f"{e.rtf:6.1f} {1000 * e.placement_error:7.2f} {1000 * e.drift:8.2f} "
            f"{1e6 * e.physics_per_step:7.1f} {e.contacts_mean:5.1f} {e.contacts_max:4d}")


def table(rows: list[Episode], kinematic: dict | None = None) -> str:
    """A fixed-width table of MuJoCo episodes; ``kinematic``: the kinematic world's move
    count by letter or by (letter, layout)."""
    lines = [HEAD, "-" * len(HEAD)]
    for e in rows:
        kin = "" if kinematic is None else str(
            kinematic.get((e.letter, e.layout), kinematic.get(e.letter, "")))
        lines.append(_row(e, kin))
        for f in e.failed_actions:
            lines.append(f"    FAILED {f}")
        if not e.success:
            lines.append(f"    not built: {e.failure_reason}")
        if e.off_table:
            lines.append(f"    off the table: {' '.join(e.off_table)}")
    return "\n".join(lines)


def summary(rows: list[Episode], kinematic: dict) -> str:
    """One row over ``rows``: episodes ok of all, episodes with the kinematic move count, total
    moves, cycles, sim and wall time (summed over the processes), their RTF, the worst error
    (of the letters built) and drift, physics per step over all steps, contacts per tick
    weighted by ticks, the most contacts."""
    steps = sum(e.steps for e in rows)
    ticks = [e.steps for e in rows] if steps else [1] * len(rows)
    same = sum(e.moves == kinematic.get((e.letter, e.layout)) for e in rows)
    sim, wall, cpu = (sum(e.sim_time for e in rows), sum(e.wall for e in rows),
                      sum(e.cpu for e in rows))
    contacts = sum(e.contacts_mean * n for e, n in zip(rows, ticks, strict=True)) / sum(ticks)
    built = [e.placement_error for e in rows if e.binding]  # an unbuilt letter has none
    err = f"{1000 * max(built):.2f} mm" if built else "-"
    drift = max(e.drift for e in rows)
    physics = sum(e.physics for e in rows) / steps if steps else 0.0
    return (f"all    {len(rows):3d} runs   {sum(e.ok() for e in rows):3d} ok, {same} with the "
            f"kinematic moves; moves {sum(e.moves for e in rows)} / "
            f"{sum(kinematic.get((e.letter, e.layout), 0) for e in rows)}, cycles "
            f"{sum(e.cycles for e in rows)}, sim {sim:.1f} s, wall {wall:.1f} s, RTF "
            f"{sim / wall if wall else 0.0:.1f} (CPU {sim / cpu if cpu else 0.0:.1f}), worst "
            f"error {err} (of {len(built)} built), worst drift "
            f"{1000 * drift:.2f} mm, physics {1e6 * physics:.1f} us/step, contacts/tick "
            f"{contacts:.1f} (max {max(e.contacts_max for e in rows)})")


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


def mujoco_config(grasp: str = MujocoConfig.grasp, collisions: bool = True,
                  sleep: bool = True) -> MujocoConfig:
    """The default MuJoCo world with this grasp, robot collisions on or off and MuJoCo's
    sleeping on or off."""
    base = MujocoConfig()
    return dataclasses.replace(base, grasp=grasp, scene=dataclasses.replace(
        base.scene, collisions=collisions, sleep=sleep))


SETUPS = (("weld", False, True), ("weld", True, True), ("friction", True, True),  # --compare
          ("weld", True, False), ("friction", True, False))


def compare_table(rounds: list[list[Episode]]) -> str:
    """``--compare``: per setup, the median RTF (by wall and by CPU time), physics per step
    and contacts per tick, the most contacts."""
    head = (f"{'setup':26} {'RTF':>6} {'CPU RTF':>8} {'phys us/step':>13} {'contacts/tick':>14} "
            f"{'max':>4}")
    lines = [head, "-" * len(head)]
    for k in range(len(rounds[0])):
        runs = [r[k] for r in rounds]
        lines.append(
            f"{runs[0].setup:26} {statistics.median(e.rtf for e in runs):6.1f} "
            f"{statistics.median(e.cpu_rtf for e in runs):8.1f} "
            f"{1e6 * statistics.median(e.physics_per_step for e in runs):13.1f} "
            f"{statistics.median(e.contacts_mean for e in runs):14.1f} "
            f"{max(e.contacts_max for e in runs):4d}")
    return "\n".join(lines)


def main_times(layout, runs: int, letter: str, configs: list[MujocoConfig]) -> int:
    """``--times``: ``runs`` rounds of MuJoCo episodes of ``letter`` on ``layout``, one per
    config in each round; their table and the split of their wall time; exit 1 if one did
    not build the letter."""
    rounds = []
    for r in range(runs):
        rounds.append([run(letter, layout, "mujoco", mujoco_config=c) for c in configs])
        print(f"round {r + 1}/{runs} done", file=sys.stderr, flush=True)
    episodes = [e for r in rounds for e in r]
    print(table(episodes))
    for k in range(len(configs)):
        print(f"\n{rounds[0][k].setup}:")
        print(episode_table([r[k] for r in rounds]))
    if len(configs) > 1:
        print()
        print(compare_table(rounds))
    return 0 if all(e.success for e in episodes) else 1


def _job(job: tuple[str, str, int, int, MujocoConfig]) -> tuple[int, Episode]:
    """One letter on one layout: (the kinematic world's moves, the MuJoCo episode)."""
    letter, kind, n, seed, config = job
    layout = scattered(n) if kind == "scattered" else random_layout(n, seed)
    k = knowledge()
    return run(letter, layout, "kinematic", k=k).moves, run(
        letter, layout, "mujoco", k=k, mujoco_config=config)


def jobs_of(letters: list[str], with_scattered: bool, randoms: int, config: MujocoConfig):
    """The (letter, layout kind, blocks, seed, config) of every episode, letter by letter."""
    k = knowledge()
    out = []
    for letter in letters:
        n = len(letter_concept(k, letter).head.args)
        kinds = [("scattered", 0)] * with_scattered + [("random", s) for s in range(randoms)]
        out += [(letter, kind, n, seed, config) for kind, seed in kinds]
    return out


def main(letters: list[str], with_scattered: bool = True, randoms: int = 0,
         config: MujocoConfig | None = None, workers: int = 1) -> int:
    """Every (letter, layout) episode, ``workers`` at a time; the table and the summary."""
    todo = jobs_of(letters, with_scattered, randoms, config or MujocoConfig())
    rows, kin = [], {}
    with ProcessPoolExecutor(workers) if workers > 1 else _Serial() as pool:
        for i, (moves, e) in enumerate(pool.map(_job, todo)):
            kin[(e.letter, e.layout)] = moves
            rows.append(e)
            print(f"[{i + 1}/{len(todo)}] {_row(e, str(moves))}", file=sys.stderr, flush=True)
    print(f"setup: {rows[0].setup if rows else setup_label('mujoco', config)}")
    print(table(rows, kin))
    if rows:
        print(summary(rows, kin))
    bad = [f"{e.letter}/{e.layout}" for e in rows
           if not e.ok() or e.moves != kin[(e.letter, e.layout)]]
    if bad:
        print(f"FAILED: {' '.join(bad)}")
    return 1 if bad else 0


class _Serial:
    """``ProcessPoolExecutor``'s ``map`` in this process (one worker: nothing to fork)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        return None

    @staticmethod
    def map(fn, items):
        return map(fn, items)


def cli(argv: list[str] | None = None) -> int:
    """``python -m experiments.letters [LETTER ...]``: the letters checked against the shipped ones
    (an unknown one is a usage error, not a traceback)."""
    ap = argparse.ArgumentParser(prog="python -m experiments.letters", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("letters", nargs="*", metavar="LETTER",
                    help="a letter concept suffix (t, i, l, ...); default: every shipped letter")
    ap.add_argument("--scattered", action=argparse.BooleanOptionalAction, default=True,
                    help="each letter from the scattered layout (default: yes)")
    ap.add_argument("--random", type=int, default=0, metavar="N",
                    help="each letter from N random layouts too (seeds 0..N-1)")
    ap.add_argument("--grasp", choices=GRASPS, default=MujocoConfig.grasp,
                    help="how MuJoCo holds a block (friction, the default, needs robot "
                         "collisions)")
    ap.add_argument("--collisions", action=argparse.BooleanOptionalAction, default=True,
                    help="the robot's collision hulls touch table and blocks "
                         "(sim.scene.collisions; default: yes)")
    ap.add_argument("--sleep", action=argparse.BooleanOptionalAction, default=True,
                    help="MuJoCo's sleeping: blocks at rest are not simulated until woken "
                         "(sim.scene.sleep; default: yes)")
    ap.add_argument("--jobs", type=int, default=1, metavar="J",
                    help="episodes in J processes at once (default 1)")
    ap.add_argument("--times", action="store_true",
                    help="time --runs MuJoCo episodes of the first letter (default t) on "
                    "--layout: physics, IK, the cognitive cycle and the rest")
    ap.add_argument("--compare", action="store_true",
                    help="--times: weld, weld with collisions and friction, the last two "
                         "again without sleeping, interleaved")
    ap.add_argument("--runs", type=int, default=3, help="--times: episodes to take the median of")
    ap.add_argument("--layout", default=str(DEFAULT_LAYOUT), help="--times: layout YAML")
    a = ap.parse_args(argv)
    shipped = shipped_letters(knowledge())
    unknown = [x for x in a.letters if x not in shipped]
    if unknown:
        ap.error(f"no letter {', '.join(unknown)}; shipped: {', '.join(shipped)}")
    if a.random < 0 or a.jobs < 1 or a.runs < 1:
        ap.error("--random must be >= 0, --jobs and --runs >= 1")
    if not a.collisions and a.grasp == "friction":
        ap.error("--no-collisions needs --grasp weld (the friction grasp, the default, holds "
                 "a block by the fingers' contacts)")
    config = mujoco_config(a.grasp, a.collisions, a.sleep)
    if a.times:
        configs = [mujoco_config(*s) for s in SETUPS] if a.compare else [config]
        return main_times(load_layout(a.layout), a.runs, (a.letters or ["t"])[0], configs)
    return main(a.letters or list(shipped), a.scattered, a.random, config, a.jobs)


if __name__ == "__main__":
    sys.exit(cli())
