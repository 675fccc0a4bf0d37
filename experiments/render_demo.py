"""Render a scene to PNG offscreen (EGL or OSMesa, whichever loads; ``MUJOCO_GL`` to choose).

    python -m experiments.render_demo OUT.png [LAYOUT.yaml] [--episode] [--letter=t] [--camera=overview]
    python -m experiments.render_demo OUT.png [LAYOUT.yaml] --grasp=BLOCK [--weld]

Without ``--episode``: the layout as built (default ``conf/layout/partial_L.yaml``). With
``--episode``: the ICARUS agent (extended solver) first builds the letter (default the T) in
MuJoCo, then the final scene is rendered; exit 1 if the letter was not built. With
``--grasp``: robot collisions on, the robot grasps BLOCK (by friction, the default, or with
the weld: ``--weld``) and the
close-up of the hand holding it is rendered; exit 1 if the grasp failed. Exit 1 with one
``error:`` line saying what to install if no OpenGL backend can be loaded.
"""

from __future__ import annotations

import argparse
import sys

from experiments.letters import run, table
from icarus.env import Action, Status
from robot.benchmark import DEFAULT_LAYOUT, load_layout, run_action
from robot.render import RenderUnavailable, backend, closeup
from robot.scene import SceneConfig
from robot.world import MujocoConfig, MujocoWorld


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.render_demo", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", help="PNG to write")
    ap.add_argument("layout", nargs="?", default=str(DEFAULT_LAYOUT), help="layout YAML")
    ap.add_argument("--episode", action="store_true",
                    help="run the agent first and render the final state")
    ap.add_argument("--letter", default="t", help="letter concept suffix (t, i, l, ...)")
    ap.add_argument("--camera", default="overview", help="overview or top")
    ap.add_argument("--grasp", default="", help="grasp this block and render the hand")
    ap.add_argument("--weld", action="store_true", help="with --grasp: sim.grasp=weld")
    ap.add_argument("--friction", action="store_true",  # the default now; kept for old commands
                    help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    try:
        backend()  # before a long episode: can this machine render at all?
        return _render(a)
    except RenderUnavailable as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1


def _render(a: argparse.Namespace) -> int:
    layout = load_layout(a.layout)
    out, camera = a.out, a.camera
    if a.grasp:
        return _grasp(layout, a)
    worlds = []
    if a.episode:
        episode = run(a.letter, layout, "mujoco",
                      on_world=lambda world, agent: worlds.append(world))
        print(table([episode]))
        world = worlds[0]
    else:
        episode, world = None, MujocoWorld(layout)
    world.render(out, width=960, height=720, camera=camera)
    print(out)
    return 0 if episode is None or episode.success else 1


def _grasp(layout, a: argparse.Namespace) -> int:
    cfg = MujocoConfig(scene=SceneConfig(collisions=True),
                       grasp="weld" if a.weld else MujocoConfig.grasp)
    world = MujocoWorld(layout, cfg)
    if a.grasp not in world.robot.blocks:
        print(f"error: --grasp: no block {a.grasp!r} in {layout.name}", file=sys.stderr)
        return 1
    status = run_action(world, Action("*grasp", (a.grasp, layout.grippers[0], "cube")))
    z = world.robot.block(a.grasp)[2] - layout.block_z()
    print(f"*grasp {a.grasp}: {status.status.value} {status.reason}".rstrip()
          + f"; held {world.robot.held()}, {1000 * z:.0f} mm above the table")
    world.render(a.out, width=960, height=720, camera=closeup(world.robot.hand()))
    print(a.out)
    return 0 if status.status is Status.SUCCEEDED else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
