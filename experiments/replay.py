"""Work with a recorded run: verify it, inspect a cycle, render a cycle, rebuild the .rrd,
look at it in Rerun. RUN is a run folder (its ``run.mcap``) or a recording file.

    python experiments/replay.py RUN --spawn               # the Rerun viewer on RUN's .rrd
    python experiments/replay.py RUN --serve-web           # the same in a browser (headless host)
    python experiments/replay.py RUN.mcap --verify         # check, re-execute, compare: exit 0/1
    python experiments/replay.py RUN.mcap --cycle K        # percepts, beliefs, goals, skill path
    python experiments/replay.py RUN.mcap --render K OUT.png   # MuJoCo state of cycle K, offscreen
    python experiments/replay.py RUN.mcap --rrd OUT.rrd    # the Rerun view, from the MCAP alone
    python experiments/replay.py RUN.mcap                  # what it holds; exit 1 if cut short

A truncated or damaged recording: one ``error:`` line saying what is wrong and where (byte,
record, cycle); what is readable is shown or compared, and ``--verify`` exits 1. Outputs
(``--rrd``, ``--render``) are never the recording itself (same inode) and are replaced in one
step (a temporary file renamed), so a failure leaves no half file. ``--spawn`` and
``--serve-web`` derive the .rrd beside the recording (``run.rrd`` in a run folder) when it is
missing or older than the recording, then run the ``rerun`` program of this environment.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from experiments import mcapio, outfile, pipeline, viewing
from experiments.cameras import CAMERAS, free_camera
from experiments.recorder import DETERMINISTIC_TOPICS  # noqa: F401 - compared channels
from experiments.replay_verify import diff, recorded_spec, verify  # noqa: F401
from icarus.errors import IcarusError

MAX_SIZE = 4096  # [px] largest --size side (MuJoCo's offscreen buffer is sized to fit)


def overview(rec: mcapio.Recording, path: Path) -> str:
    """What a recording holds (or, cut short, what of it is readable)."""
    cycles = _cycles(rec)
    run = rec.metadata.get("icarus.run", {})
    lines = [f"{path}: run {run.get('run_id', '?')}, schema {run.get('schema_version', '?')}",
             f"  messages: {len(rec.messages)} on "
             f"{len({m.topic for m in rec.messages})} channels",
             f"  cycles: {cycles[0]}..{cycles[-1]}" if cycles else "  cycles: none"]
    try:
        c = rec.config()
        g = {k: c.get(k) if isinstance(c.get(k), dict) else {} for k in ("layout", "solver", "sim")}
        lines.append(f"  goal {c.get('goal')}, layout {g['layout'].get('name')}, "
                     f"solver {g['solver'].get('variant')}, sim {g['sim'].get('kind')}")
    except (mcapio.RecordingError, ValueError, AttributeError) as exc:
        lines.append(f"  config: {exc}")
    result = rec.metadata.get("icarus.result")
    if result:
        lines.append("  result: " + json.dumps(result, sort_keys=True))
    lines.append("  " + status(rec))
    return "\n".join(lines)


def status(rec: mcapio.Recording) -> str:
    """``complete``, or why not: damaged (where), recovered (N messages, ends after cycle
    K), or without the result record a finished run writes."""
    if rec.truncated:
        return f"incomplete: {rec.cut_note()}"
    recovered = rec.metadata.get("icarus.recovered")
    if recovered is not None:
        k = rec.last_cycle()
        end = f"after cycle {k}" if k is not None else "before the first cycle"
        cut = recovered.get("cut") or "the source was complete"
        return f"recovered, {len(rec.messages)} messages, ends {end} (source: {cut})"
    if "icarus.result" not in rec.metadata:
        return "incomplete: no icarus.result metadata (the run did not finish)"
    return "complete"


# -- inspect and render ----------------------------------------------------------------------
def _cycle_messages(rec: mcapio.Recording) -> list[tuple[dict, int]]:
    """The readable cycle records (a payload that is not a JSON object is skipped)."""
    out = []
    for m in rec.topic("/icarus/cycle"):
        try:
            c = m.json()
        except ValueError:
            continue
        if isinstance(c, dict):
            out.append((c, m.log_time))
    return out


def _cycles(rec: mcapio.Recording) -> list[Any]:
    return [c.get("cycle") for c, _ in _cycle_messages(rec)]


def cycle_record(rec: mcapio.Recording, k: int) -> tuple[dict, int]:
    for c, t in _cycle_messages(rec):
        if c.get("cycle") == k:
            return c, t
    ks = _cycles(rec)
    span = f"cycles {ks[0]}..{ks[-1]}" if ks else "no cycles"
    raise mcapio.RecordingError(f"no cycle {k} in this recording ({span})")


def show_cycle(rec: mcapio.Recording, k: int) -> str:
    c, _ = cycle_record(rec, k)

    def block(title: str, items: Any) -> list[str]:
        if not items:
            return [f"{title}: (none)"]
        if not isinstance(items, list):
            items = [items]
        return [f"{title}:"] + [f"  {x if isinstance(x, str) else json.dumps(x)}" for x in items]

    lines = [f"cycle {k}  sim_time {c.get('sim_time')}  moves {c.get('moves')}"]
    lines += block("percepts", c.get("percepts"))
    lines += block("beliefs", c.get("beliefs"))
    lines += block("goal stack", c.get("goal_stack"))
    lines += block("skill path", c.get("skill_path"))
    if c.get("impasse"):
        lines += block("impasse", c.get("impasse"))
    return "\n".join(lines)


def state_at_cycle(rec: mcapio.Recording, k: int) -> list[float]:
    """The last recorded MuJoCo state at or before cycle ``k``'s time."""
    _, t = cycle_record(rec, k)
    best = None
    for m in rec.topic("/mujoco/state"):
        if m.log_time <= t:
            best = m
        else:
            break
    if best is None:
        raise mcapio.RecordingError("this recording has no MuJoCo states (a kinematic run?)")
    return best.json()["state"]


def final_state(rec: mcapio.Recording) -> list[float]:
    """The last recorded MuJoCo state (after the last tick)."""
    states = rec.topic("/mujoco/state")
    if not states:
        raise mcapio.RecordingError("this recording has no MuJoCo states (a kinematic run?)")
    return states[-1].json()["state"]


def render(rec: mcapio.Recording, k: int | str, out: Path, width: int, height: int,
           rec_path: Path | None = None, camera: str = "overview",
           arm: str | None = None) -> None:
    """Cycle ``k``'s MuJoCo state (``"last"``: the final state) rendered to the PNG ``out``
    (replaced in one step; never the recording ``rec_path`` itself) by ``camera``
    (:mod:`experiments.cameras`). ``arm="rest"`` draws the torso, arm and gripper at rest
    (the arm hanging at the robot's side; the blocks and the base as recorded), out of the
    letter's way;
    the default: rest for ``last``, as recorded for a cycle."""
    if not (1 <= width <= MAX_SIZE and 1 <= height <= MAX_SIZE):
        raise mcapio.RecordingError(f"--size {width} {height}: each side must be 1..{MAX_SIZE} px")
    spec = recorded_spec(rec)
    if spec.config["sim"]["kind"] != "mujoco":
        raise mcapio.RecordingError("--render needs a MuJoCo run (sim=mujoco)")
    world = pipeline.build_world(spec, pipeline.build_layout(spec))
    state = final_state(rec) if k == "last" else state_at_cycle(rec, int(k))
    world.restore_state(np.asarray(state, dtype=float))
    if (arm or ("rest" if k == "last" else "recorded")) == "rest":
        _rest_arm(world)
    # MuJoCo's offscreen buffer must hold the image (robot/ leaves it at the model's size)
    vis = world.model.vis.global_
    vis.offwidth, vis.offheight = max(vis.offwidth, width), max(vis.offheight, height)
    blocks = np.array(list(world.block_positions().values()), dtype=float).reshape(-1, 3)
    cam = free_camera(camera, blocks, float(vis.fovy), width / height)
    with outfile.replacing_path(out, rec_path) as tmp:
        world.render(str(tmp), width, height, camera=cam)


REST_JOINTS = 3  # the first moving joints (base x, y, yaw) stay as recorded


def _rest_arm(world: Any) -> None:
    """Torso, arm and gripper joints at the URDF's zero pose (upright, the arm hanging at the
    robot's side), set kinematically (``mj_forward``): nothing is simulated, the blocks and
    the base stay as recorded."""
    # deferred: robot/ (mujoco, pinocchio: heavy), only on the MuJoCo path
    import mujoco

    # deferred: the URDF model, only when a robot is drawn
    from experiments.urdfmodel import moving_joints

    # deferred: robot/ (mujoco, pinocchio: heavy), only on the MuJoCo path
    from robot.assets import talos_urdf

    _, joints = moving_joints(talos_urdf())
    for name in joints[REST_JOINTS:]:
        world.data.qpos[int(world.model.joint(name).qposadr[0])] = 0.0
    mujoco.mj_forward(world.model, world.data)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Verify, inspect or convert a recorded run.")
    ap.add_argument("mcap", type=Path, metavar="RUN",
                    help="a run folder (its run.mcap is used) or a recording file")
    g = ap.add_mutually_exclusive_group()  # none: what the recording holds
    g.add_argument("--verify", action="store_true", help="check the file, re-execute, compare")
    g.add_argument("--cycle", type=int, metavar="K", help="print cycle K")
    g.add_argument("--render", nargs=2, metavar=("K", "OUT.png"),
                   help="render cycle K (or 'last': the final state) to a PNG")
    g.add_argument("--rrd", type=Path, metavar="OUT.rrd", help="write the Rerun recording")
    g.add_argument("--spawn", action="store_true", help="open the Rerun viewer on the run")
    g.add_argument("--serve-web", action="store_true",
                   help="serve the run to a browser (a web viewer and a gRPC port); Ctrl-C stops")
    ap.add_argument("--web-port", type=int, default=9090, help="--serve-web: HTTP port")
    ap.add_argument("--grpc-port", type=int, default=9876, help="--serve-web: gRPC port")
    ap.add_argument("--bind", default="127.0.0.1",
                    help="--serve-web: address to listen on (default loopback: use an SSH tunnel)")
    ap.add_argument("--size", nargs=2, type=int, default=(640, 480), metavar=("W", "H"))
    ap.add_argument("--camera", choices=CAMERAS, default="overview",
                    help="--render: top (straight down, the letter upright), front (over the "
                         "robot's shoulder) or overview")
    ap.add_argument("--arm", choices=("rest", "recorded"), default=None,
                    help="--render: the arm as recorded, or in its starting pose out of the "
                         "letter's way (default: rest for 'last', recorded for a cycle)")
    args = ap.parse_args(argv)
    if args.render:
        try:
            k = args.render[0] if args.render[0] == "last" else int(args.render[0])
            args.render = (k, Path(args.render[1]))
        except ValueError:
            ap.error(f"--render K OUT.png: K must be a cycle number or 'last', got "
                     f"{args.render[0]!r}")
    try:
        args.mcap = viewing.recording_path(args.mcap)
        if args.spawn or args.serve_web:
            return viewing.view(args)
        return _run(args)
    except IcarusError as exc:
        print(f"error: {exc}", file=sys.stderr)
    except (OSError, ValueError) as exc:  # unreadable file, a payload that is not JSON
        print(f"error: {args.mcap}: {type(exc).__name__}: {exc}", file=sys.stderr)
    except Exception as exc:  # noqa: BLE001 - hostile recordings: one line, never a traceback
        print(f"error: {args.mcap}: cannot be used ({type(exc).__name__}: {exc})",
              file=sys.stderr)
    return 1


def _run(args: argparse.Namespace) -> int:
    if args.verify:
        n, divergence = verify(args.mcap)
        if divergence:
            print(divergence, file=sys.stderr if divergence.startswith("error:") else sys.stdout)
            return 1
        print(f"identical: {n} messages compared, the file byte for byte")
        return 0
    if args.rrd:
        # deferred: rerun (heavy), only when a view is wanted
        from experiments.rrd import mcap_to_rrd

        outfile.refuse_input(args.rrd, args.mcap)
        print(mcap_to_rrd(args.mcap, args.rrd))
        return 0
    if args.render:
        outfile.refuse_input(args.render[1], args.mcap)
    rec = mcapio.read(args.mcap)
    if args.cycle is None and not args.render:
        print(overview(rec, args.mcap))
        if rec.truncated:
            print(f"error: {args.mcap}: {rec.cut_note()}", file=sys.stderr)
            return 1
        return 0
    if rec.truncated:
        print(f"warning: {args.mcap}: {rec.cut_note()}", file=sys.stderr)
    if args.cycle is not None:
        print(show_cycle(rec, args.cycle))
        return 0
    k, out = args.render
    render(rec, k, out, *args.size, rec_path=args.mcap, camera=args.camera, arm=args.arm)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
