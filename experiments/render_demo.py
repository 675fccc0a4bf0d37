"""Render a scene to PNG offscreen (EGL or OSMesa, whichever loads; ``MUJOCO_GL`` to choose).

    python -m experiments.render_demo OUT.png [LAYOUT.yaml] [--episode] [--letter=t] [--camera=overview]

Without ``--episode``: the layout as built (default ``conf/layout/partial_L.yaml``). With
``--episode``: the ICARUS agent (extended solver) first builds the letter (default the T) in
MuJoCo, then the final scene is rendered; exit 1 if the letter was not built. Exit 1 with one
``error:`` line saying what to install if no OpenGL backend can be loaded.
"""

from __future__ import annotations

import argparse
import sys

from experiments.letters import run, table
from robot.benchmark import DEFAULT_LAYOUT, load_layout
from robot.render import RenderUnavailable, backend
from robot.world import MujocoWorld


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(prog="python -m experiments.render_demo", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", help="PNG to write")
    ap.add_argument("layout", nargs="?", default=str(DEFAULT_LAYOUT), help="layout YAML")
    ap.add_argument("--episode", action="store_true",
                    help="run the agent first and render the final state")
    ap.add_argument("--letter", default="t", help="letter concept suffix (t, i, l, ...)")
    ap.add_argument("--camera", default="overview", help="overview or top")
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


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
