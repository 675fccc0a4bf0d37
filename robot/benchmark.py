"""Benchmark: the paper's partial_L task, scripted or driven by the ICARUS agent.

    python -m robot.benchmark [conf/layout/partial_L.yaml]

Scripted: three moves (grasp + release each): b5 → (0.05, 0.10), b6 → (0, −0.05),
b7 → (0, −0.10), no cognitive core. Prints wall time, real-time factor (sim time / wall time)
and the split between physics (``mj_step``), IK (pink + daqp) and everything else, then the
placement errors [mm].

The agent-driven episode timed the same way: ``python -m experiments.letters --times``.
"""

from __future__ import annotations

if __name__ == "__main__" and not __package__:  # run as a file: relative imports fail
    raise SystemExit("error: run this as `python -m robot.benchmark --help`")

import argparse
import sys
import time
from pathlib import Path

import yaml

from domains.blocks.layout import Layout, from_mapping
from icarus.env import Action, ActionStatus, Status

from .world import MujocoConfig, MujocoWorld

PARTIAL_L_MOVES = (("b5", 0.05, 0.10), ("b6", 0.0, -0.05), ("b7", 0.0, -0.10))


def run_action(world: MujocoWorld, action: Action) -> ActionStatus:
    """Start ``action`` and advance cognitive cycles until it is no longer ongoing."""
    world.start(action)
    while world.status().status is Status.ONGOING:
        world.advance()
    return world.status()


def run_moves(world: MujocoWorld, moves) -> list[ActionStatus]:
    """Grasp and release each (block, x [m], y [m]); stops at the first failure."""
    out = []
    z = world.layout.block_z()
    gripper = world.layout.grippers[0]
    for block, x, y in moves:
        for action in (Action("*grasp", (block, gripper, "cube")),
                       Action("*release", (block, x, y, z, "table"))):
            out.append(run_action(world, action))
            if out[-1].status is not Status.SUCCEEDED:
                return out
    return out


def load_layout(path: str | Path) -> Layout:
    return from_mapping(yaml.safe_load(Path(path).read_text()), str(path))


DEFAULT_LAYOUT = Path(__file__).resolve().parents[1] / "conf/layout/partial_L.yaml"


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="python -m robot.benchmark", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("layout", nargs="?", default=str(DEFAULT_LAYOUT), help="layout YAML")
    a = ap.parse_args(argv)
    layout = load_layout(a.layout)
    t0 = time.perf_counter()
    world = MujocoWorld(layout, MujocoConfig())
    t_build = time.perf_counter() - t0
    before = world.block_positions()
    world.physics_time = world.robot.ik_time = 0.0
    t1 = time.perf_counter()
    statuses = run_moves(world, PARTIAL_L_MOVES)
    wall = time.perf_counter() - t1
    after = world.block_positions()
    sim = world.sim_time
    phys, ik = world.physics_time, world.robot.ik_time
    print(f"layout {layout.name}: {len(statuses)} actions, "
          f"{sum(s.status is Status.SUCCEEDED for s in statuses)} succeeded")
    for s in statuses:
        if s.status is not Status.SUCCEEDED:
            print(f"  FAILED {s.action.to_sexpr()}: {s.reason}")
    print(f"build {t_build:.2f} s; episode wall {wall:.2f} s, sim {sim:.2f} s, "
          f"real-time factor {sim / wall:.2f}")
    print(f"split: physics {phys:.2f} s ({100 * phys / wall:.0f}%), IK {ik:.2f} s "
          f"({100 * ik / wall:.0f}%), other {wall - phys - ik:.2f} s "
          f"({100 * (wall - phys - ik) / wall:.0f}%)")
    moved = {b for b, _, _ in PARTIAL_L_MOVES}
    for block, x, y in PARTIAL_L_MOVES:
        bx, by, _ = after[block]
        print(f"  {block}: placement error {1000 * ((bx - x) ** 2 + (by - y) ** 2) ** 0.5:.2f} mm")
    drift = max(
        max(abs(after[b][i] - before[b][i]) for i in range(2)) for b in before if b not in moved)
    print(f"  largest drift of an unmoved block: {1000 * drift:.2f} mm")
    return 0 if all(s.status is Status.SUCCEEDED for s in statuses) else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
