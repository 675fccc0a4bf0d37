"""Load: many jobs in one process (memory must stay flat), and 100 blocks on the table.

    python experiments/load.py sweep [--jobs 500] [--every 50] [--hydra]
    python experiments/load.py blocks [--count 100] [--repeats 3]

``sweep`` runs ``--jobs`` kinematic episodes on seeded random 7-block layouts (seeds 0, 1,
...) through :func:`experiments.pipeline.run` in this process, recording ``run.mcap`` (no
``run.rrd``) into a temporary folder, and every ``--every`` jobs prints the resident set
(VmRSS) and the peak (ru_maxrss). ``--hydra`` also times the same sweep as a Hydra multirun
(``run.py -m ... seed=range(0,N)``, one process) and reports that process's peak.

``blocks`` builds ``--count`` blocks (the paper's partial L and a grid of blocks 1 cm
apart, so no relation holds between them) and times inference over every shipped concept,
and a kinematic letter-T episode per solver (extended, optimal, original with name and
random grounding); medians over ``--repeats``.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from domains.blocks import DOMAIN as BLOCKS
from domains.blocks.layout import from_mapping
from domains.blocks.world import KinematicWorld
from experiments import pipeline
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.infer import Inference
from icarus.knowledge import load_knowledge, parse_goal
from icarus.runner import run_episode

ROOT = Path(__file__).resolve().parents[1]

from domains.blocks import T_GOAL, knowledge_paths  # noqa: E402
from experiments.callbacks import rss_mb  # noqa: E402
from experiments.schema import compose  # noqa: E402

SOLVERS = (("extended", "none"), ("optimal", "none"), ("original", "name"), ("original", "random"))


def peak_mb(who: int = resource.RUSAGE_SELF) -> float:
    return resource.getrusage(who).ru_maxrss / 1024  # Linux: KiB


def sweep(jobs: int, every: int = 50, out: Path | None = None, log=print) -> dict:
    """Run ``jobs`` random-layout kinematic jobs here; a row (job, RSS, peak, ...) every
    ``every`` jobs. Each job's folder is removed once its summary is read."""
    tmp = Path(tempfile.mkdtemp(prefix="icarus-load-")) if out is None else out
    cfg = compose(["sim=kinematic", "layout=random", "recording.rrd=false", "force=true",
                   f"output_root={tmp}"])
    rows, ok, moves, t0 = [], 0, 0, time.perf_counter()
    try:
        for i in range(jobs):
            cfg.seed = i
            job = tmp / f"job{i}"
            s = pipeline.run(cfg, out_dir=job)
            ok += bool(s["success"])
            moves += int(s["moves"])
            shutil.rmtree(job)
            if (i + 1) % every == 0 or i + 1 == jobs:
                row = {"job": i + 1, "rss_mb": round(rss_mb(), 1), "peak_mb": round(peak_mb(), 1),
                       "success": ok, "moves": moves,
                       "wall_s": round(time.perf_counter() - t0, 2)}
                rows.append(row)
                log(f"job {row['job']:4d}: RSS {row['rss_mb']:7.1f} MB, peak {row['peak_mb']:7.1f} MB, "
                    f"{ok}/{i + 1} succeeded, {row['wall_s']:.1f} s")
    finally:
        if out is None:
            shutil.rmtree(tmp, ignore_errors=True)
    return {"jobs": jobs, "rows": rows, "success": ok,
            "jobs_per_s": round(jobs / (time.perf_counter() - t0), 2)}


def hydra_sweep(jobs: int, log=print) -> dict:
    """The same jobs as one Hydra multirun process: wall time and that process's peak."""
    with tempfile.TemporaryDirectory(prefix="icarus-load-hydra-") as tmp:
        t0 = time.perf_counter()
        r = subprocess.run(
            [sys.executable, str(ROOT / "experiments/run.py"), "-m", "sim=kinematic",
             "layout=random", "recording.rrd=false", f"output_root={tmp}",
             f"seed=range(0,{jobs})"], capture_output=True, text=True, cwd=ROOT)
        wall = time.perf_counter() - t0
        done = r.stdout.count("recorded:")
    if r.returncode != 0:
        raise SystemExit(f"multirun failed ({r.returncode}): {r.stderr[-2000:]}")
    row = {"jobs": jobs, "recorded": done, "wall_s": round(wall, 1),
           "peak_mb": round(peak_mb(resource.RUSAGE_CHILDREN), 1)}
    log(f"hydra multirun: {done}/{jobs} jobs recorded in {row['wall_s']} s, "
        f"peak {row['peak_mb']} MB")
    return row


def crowded(count: int = 100):
    """The paper's partial L at the right and ``count - 4`` blocks on a 6 cm grid at the
    left (1 cm gaps: no relation between them)."""
    xy = [(0.30, 0.10), (0.35, 0.10), (0.35, 0.05), (0.35, 0.0)]
    grid = [(round(-0.55 + 0.06 * i, 3), round(-0.25 + 0.06 * j, 3))
            for i in range(13) for j in range(9)]
    if count - 4 > len(grid):
        raise SystemExit(f"crowded: at most {len(grid) + 4} blocks")
    xy += grid[: count - 4]
    return from_mapping({"name": f"crowded{count}", "blocks": [
        {"name": f"b{i + 1}", "x": x, "y": y} for i, (x, y) in enumerate(xy)]})


def blocks(count: int = 100, repeats: int = 3, log=print) -> dict:
    """Inference and a letter-T episode per solver on ``count`` blocks (medians)."""
    k = load_knowledge(knowledge_paths())
    lay = crowded(count)
    percepts = KinematicWorld(lay).percepts()
    inf = Inference(k.concepts)
    beliefs = len(inf.infer(percepts).sorted_items())
    times = []
    for _ in range(max(repeats, 5)):
        t = time.perf_counter()
        inf.infer(percepts)
        times.append(time.perf_counter() - t)
    out = {"blocks": len(lay.blocks), "beliefs": beliefs,
           "inference_ms": round(statistics.median(times) * 1e3, 2), "episodes": []}
    log(f"{len(lay.blocks)} blocks: {beliefs} beliefs, inference {out['inference_ms']} ms")
    for variant, grounding in SOLVERS:
        walls, agent, recs = [], None, []
        for _ in range(repeats):
            agent = Agent(k, parse_goal(T_GOAL), AgentConfig(SolverConfig(variant, grounding, 0)),
                          BLOCKS)
            t = time.perf_counter()
            recs = list(run_episode(agent, KinematicWorld(lay), 400))
            walls.append(time.perf_counter() - t)
        row = {"solver": variant + (f"+{grounding}" if grounding != "none" else ""),
               "success": bool(agent.success), "moves": agent.moves, "cycles": len(recs),
               "episode_s": round(statistics.median(walls), 3),
               "ms_per_cycle": round(statistics.median(walls) / len(recs) * 1e3, 1)}
        out["episodes"].append(row)
        log(f"  {row['solver']:16s} success {row['success']}, {row['moves']} moves, "
            f"{row['cycles']} cycles, {row['episode_s']} s ({row['ms_per_cycle']} ms/cycle)")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    s = sub.add_parser("sweep", help="many random-layout jobs in one process: memory")
    s.add_argument("--jobs", type=int, default=500)
    s.add_argument("--every", type=int, default=50)
    s.add_argument("--hydra", action="store_true", help="also time a Hydra multirun")
    b = sub.add_parser("blocks", help="inference and episodes with many blocks")
    b.add_argument("--count", type=int, default=100)
    b.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)

    def log(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    if args.what == "sweep":
        if args.jobs < 1 or args.every < 1:
            ap.error("--jobs and --every must be at least 1")
        res = sweep(args.jobs, args.every, log=log)
        first = res["rows"][0]
        res["rss_growth_mb_after_first_report"] = round(res["rows"][-1]["rss_mb"] - first["rss_mb"], 1)
        if args.hydra:
            res["hydra"] = hydra_sweep(args.jobs, log=log)
    else:
        if args.count < 7 or args.repeats < 1:
            ap.error("--count must be at least 7 and --repeats at least 1")
        res = blocks(args.count, args.repeats, log=log)
    print(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
