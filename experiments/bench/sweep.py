"""Benchmark section ``sweep``: what a Hydra multirun job costs beyond its episode, and the
speed-up of two joblib workers over one.

Per-job overhead: the slope of sweep wall time over job count (sweeps of n and 2n jobs, one
worker: process start-up cancels out) minus the median episode time the jobs recorded
(``wall_clock.episode_s``; ``recording=off``, so the episode is the agent and the world
alone). Speed-up: the same sweep with ``hydra.launcher.n_jobs=1`` over ``n_jobs=2``, whole
command wall time. The old path (Hydra composing every job itself:
``ICARUS_FULL_COMPOSE=1``) is measured in the same run.
"""

from __future__ import annotations

import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from experiments.bench import common as cm

# (sim, jobs n of the n/2n pair, jobs of the 1- vs 2-worker pair): full, quick
PLAN = ((("kinematic", 6, 12), ("mujoco", 0, 6)), (("kinematic", 2, 4),))


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_sweep(sim: str, jobs: int, workers: int, old: bool = False) -> dict:
    """One ``run.py -m`` sweep of ``jobs`` seeds on partial_L: wall and CPU time of the
    command, and the median episode time its jobs recorded."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, str(cm.ROOT / "experiments/run.py"), "-m", f"sim={sim}",
               "recording=off", "layout=partial_L", f"seed=range({jobs})",
               "hydra/launcher=joblib", f"hydra.launcher.n_jobs={workers}",
               f"output_root={tmp}"]
        env = dict(os.environ, ICARUS_FULL_COMPOSE="1") if old else \
            {k: v for k, v in os.environ.items() if k != "ICARUS_FULL_COMPOSE"}
        c0, t0 = _children_cpu(), time.perf_counter()
        r = subprocess.run(cmd, cwd=cm.ROOT, env=env, capture_output=True, text=True)
        wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
        if r.returncode != 0:
            raise RuntimeError(f"sweep {sim} x{jobs} failed: {r.stderr.strip()[-500:]}")
        eps = [json.loads(f.read_text())["wall_clock"]["episode_s"]
               for f in Path(tmp).glob("sweeps/*/*/summary.json")]
    if len(eps) != jobs:
        raise RuntimeError(f"sweep {sim} x{jobs}: {len(eps)} summaries, expected {jobs}")
    return {"sim": sim, "jobs": jobs, "workers": workers, "old_path": old, "wall_s": wall,
            "cpu_s": cpu, "episode_s": statistics.median(eps)}


def _overhead(sim: str, n: int, old: bool, runs: list) -> tuple[float, float]:
    """Per-job overhead [s], one worker: (T(2n) - T(n)) / n minus the median episode, in wall
    time, and the same in CPU time (the episode's CPU time measured in this process)."""
    a, b = run_sweep(sim, n, 1, old), run_sweep(sim, 2 * n, 1, old)
    runs += [a, b]
    wall = (b["wall_s"] - a["wall_s"]) / n - statistics.median([a["episode_s"], b["episode_s"]])
    return wall, (b["cpu_s"] - a["cpu_s"]) / n - _episode_cpu(sim)


def _episode_cpu(sim: str, repeats: int = 3) -> float:
    """Median CPU time [s] of the sweep's episode (seed 0, recording off) run in this
    process after a warm-up: what a job would cost with no overhead at all."""
    # deferred: Hydra (slow start-up), only for this section
    from hydra import compose, initialize_config_dir

    # deferred: pulls in robot/ (mujoco, heavy), only for this section
    from experiments import pipeline, schema, spec

    schema.register()
    with initialize_config_dir(config_dir=str(cm.ROOT / "conf"), version_base="1.3"):
        cfg = compose("config", overrides=[f"sim={sim}", "recording=off", "layout=partial_L",
                                           "seed=0"])
    s = spec.make_spec(cfg)
    out = []
    for _ in range(repeats + 1):
        with tempfile.TemporaryDirectory() as tmp:
            c0 = time.process_time()
            pipeline.execute(s, tmp)
            out.append(time.process_time() - c0)
    return statistics.median(out[1:])


def sweep(quick: bool, repeats: int | None) -> dict:
    runs: list[dict] = []
    rows, same_run = [], []
    for sim, n, jobs in PLAN[quick]:
        row: dict = {"sim": sim, "jobs": jobs}
        if n:
            row["overhead_s"], row["overhead_cpu_s"] = _overhead(sim, n, False, runs)
            cm.progress("sweep", f"{sim}: {1e3 * row['overhead_s']:.0f} ms per job beyond "
                        f"the episode ({1e3 * row['overhead_cpu_s']:.0f} ms CPU)")
            if not quick:
                row["old_overhead_s"], row["old_overhead_cpu_s"] = _overhead(sim, n, True, runs)
                same_run.append({"figure": f"sweep {sim} per-job overhead, CPU [ms]",
                                 "old": 1e3 * row["old_overhead_cpu_s"],
                                 "new": 1e3 * row["overhead_cpu_s"],
                                 "old_label": "Hydra composes every job (ICARUS_FULL_COMPOSE=1)"})
                same_run.append({"figure": f"sweep {sim} per-job overhead [ms]",
                                 "old": 1e3 * row["old_overhead_s"],
                                 "new": 1e3 * row["overhead_s"],
                                 "old_label": "Hydra composes every job (ICARUS_FULL_COMPOSE=1)"})
        one, two = run_sweep(sim, jobs, 1), run_sweep(sim, jobs, 2)
        runs += [one, two]
        row.update(one_worker_s=one["wall_s"], two_workers_s=two["wall_s"],
                   speedup=one["wall_s"] / two["wall_s"], episode_s=one["episode_s"])
        cm.progress("sweep", f"{sim} x{jobs}: 1 worker {one['wall_s']:.2f} s, 2 workers "
                    f"{two['wall_s']:.2f} s (x{row['speedup']:.2f})")
        rows.append(row)
    return {"layout": "partial_L", "rows": rows, "runs": runs, "same_run": same_run,
            "note": "run.py -m ... recording=off hydra/launcher=joblib; overhead = slope of "
                    "sweep wall over jobs (n and 2n jobs, 1 worker) minus the median "
                    "episode_s; speedup = wall with n_jobs=1 / with n_jobs=2 (whole command)"}


def sweep_rows(d: dict) -> list[tuple[str, str, str]]:
    out = []
    for r in d["rows"]:
        if "overhead_s" in r:
            old = (f" (Hydra composing every job: {1e3 * r['old_overhead_s']:.0f} ms)"
                   if "old_overhead_s" in r else "")
            out.append((f"sweep, {r['sim']} partial_L", "per-job overhead beyond the episode",
                        f"{1e3 * r['overhead_s']:.0f} ms wall, "
                        f"{1e3 * r['overhead_cpu_s']:.0f} ms CPU{old}; episode "
                        f"{1e3 * r['episode_s']:.0f} ms"))
        out.append((f"sweep, {r['sim']} partial_L", f"{r['jobs']} jobs, 1 vs 2 workers",
                    f"x{r['speedup']:.2f} ({r['one_worker_s']:.2f} s -> "
                    f"{r['two_workers_s']:.2f} s wall)"))
    return out


def sweep_figures(d: dict) -> dict[str, float]:
    out = {}
    for r in d["rows"]:
        if "overhead_s" in r:
            out[f"sweep {r['sim']} per-job overhead [ms]"] = 1e3 * r["overhead_s"]
            if "overhead_cpu_s" in r:
                out[f"sweep {r['sim']} per-job overhead, CPU [ms]"] = 1e3 * r["overhead_cpu_s"]
        out[f"sweep {r['sim']} 2-worker speed-up"] = r["speedup"]
    return out
