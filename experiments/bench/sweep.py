"""Benchmark section ``sweep``: what a Hydra multirun job costs beyond its episode, and the
speed-up of two joblib workers over one.

Each simulator is swept over n and 2n seeds of partial_L (``recording=off``, so the episode is
the agent and the world alone), with ``hydra.launcher.n_jobs=1`` (joblib runs the jobs in the
sweep's own process) and ``n_jobs=2`` (two loky worker processes). Per-job overhead: the slope
of the command's wall time over job count (start-up, worker spawning and the sweep's table
cancel) minus the median episode time the jobs recorded (``wall_clock.episode_s``); in CPU
time, the slope of the command's CPU time, its workers' included, minus the same episode's
CPU time measured in this process. Speed-up: the 2n-job command's wall time with one worker
over two, and the same for the per-job slopes (throughput, the fixed costs left out). The old
path (``ICARUS_FULL_COMPOSE=1``: Hydra composes every job itself and a worker unpickles the
launcher's state for every job) is measured in the same run for the kinematic sweeps. On a
shared machine the wall figures depend on the load (recorded before each sweep).
"""

from __future__ import annotations

import functools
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

# (sim, n: sweeps of n and 2n jobs with 1 and 2 workers, old path too): full, quick
PLAN = ((("kinematic", 12, True), ("mujoco", 3, False)), (("kinematic", 2, False),))
OLD_LABEL = "Hydra's own path (ICARUS_FULL_COMPOSE=1: every job composed, state unpickled per job)"


def _children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_sweep(sim: str, jobs: int, workers: int, old: bool = False) -> dict:
    """One ``run.py -m`` sweep of ``jobs`` seeds on partial_L: wall and CPU time of the
    command (its worker processes included), the load average before it, and the median
    episode time its jobs recorded."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, str(cm.ROOT / "experiments/run.py"), "-m", f"sim={sim}",
               "recording=off", "layout=partial_L", f"seed=range({jobs})",
               "hydra/launcher=joblib", f"hydra.launcher.n_jobs={workers}",
               f"output_root={tmp}"]
        env = dict(os.environ, ICARUS_FULL_COMPOSE="1") if old else \
            {k: v for k, v in os.environ.items() if k != "ICARUS_FULL_COMPOSE"}
        load = os.getloadavg()[0]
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
            "cpu_s": cpu, "episode_s": statistics.median(eps), "load_average_1min": load}


def _pair(sim: str, n: int, workers: int, old: bool, runs: list) -> dict:
    """Sweeps of n and 2n jobs: the per-job slopes of wall and CPU time (start-up, worker
    spawning and the sweep's table cancel), and the 2n-job sweep's whole-command wall."""
    a, b = run_sweep(sim, n, workers, old), run_sweep(sim, 2 * n, workers, old)
    runs += [a, b]
    return {"per_job_s": (b["wall_s"] - a["wall_s"]) / n,
            "per_job_cpu_s": (b["cpu_s"] - a["cpu_s"]) / n,
            "command_s": b["wall_s"], "episode_s": statistics.median([a["episode_s"],
                                                                       b["episode_s"]]),
            "load": [a["load_average_1min"], b["load_average_1min"]]}


@functools.cache
def _episode_cpu(sim: str) -> float:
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
    for _ in range(1 + (3 if sim == "kinematic" else 1)):
        with tempfile.TemporaryDirectory() as tmp:
            c0 = time.process_time()
            pipeline.execute(s, tmp)
            out.append(time.process_time() - c0)
    return statistics.median(out[1:])


def _row(sim: str, n: int, old: bool, runs: list) -> dict:
    """One simulator: per-job overhead beyond the episode (one worker, in the sweep's own
    process; two workers, in spawned ones) and the 2-worker speed-ups, by one path."""
    episode_cpu = _episode_cpu(sim)
    one, two = _pair(sim, n, 1, old, runs), _pair(sim, n, 2, old, runs)
    return {"sim": sim, "jobs": 2 * n, "old_path": old, "episode_cpu_s": episode_cpu,
            "episode_s": one["episode_s"],
            "overhead_s": one["per_job_s"] - one["episode_s"],
            "overhead_cpu_s": one["per_job_cpu_s"] - episode_cpu,
            "worker_overhead_cpu_s": two["per_job_cpu_s"] - episode_cpu,
            "one_worker_s": one["command_s"], "two_workers_s": two["command_s"],
            "speedup": one["command_s"] / two["command_s"],
            "one_worker_per_job_s": one["per_job_s"], "two_workers_per_job_s": two["per_job_s"],
            "throughput_speedup": one["per_job_s"] / two["per_job_s"]
            if two["per_job_s"] > 0 else None,
            # what two free cores would give at most: each job's CPU time (the sweep's process
            # and a worker together) spread over two
            "cpu_bound_speedup": 2 * one["per_job_cpu_s"] / two["per_job_cpu_s"]
            if two["per_job_cpu_s"] > 0 else None,
            "load": one["load"] + two["load"]}


SAME_RUN = (("overhead_cpu_s", "per-job overhead, CPU [ms]", 1e3),
            ("overhead_s", "per-job overhead [ms]", 1e3),
            ("worker_overhead_cpu_s", "per-job overhead in a worker, CPU [ms]", 1e3),
            ("speedup", "2-worker speed-up", 1.0),
            ("throughput_speedup", "2-worker speed-up, per job", 1.0),
            ("cpu_bound_speedup", "2-worker speed-up, CPU bound", 1.0))


def sweep(quick: bool, repeats: int | None) -> dict:
    runs: list[dict] = []
    rows, same_run = [], []
    for sim, n, with_old in PLAN[quick]:
        row = _row(sim, n, False, runs)
        rows.append(row)
        cm.progress("sweep", _progress_text(row))
        if with_old:
            old = _row(sim, n, True, runs)
            cm.progress("sweep", "old path: " + _progress_text(old))
            row["old"] = old
            same_run += [{"figure": f"sweep {sim} {label}", "old": scale * old[f],
                          "new": scale * row[f], "old_label": OLD_LABEL}
                         for f, label, scale in SAME_RUN
                         if old.get(f) is not None and row.get(f) is not None]
    return {"layout": "partial_L", "rows": rows, "runs": runs, "same_run": same_run,
            "note": "run.py -m ... recording=off hydra/launcher=joblib; sweeps of n and 2n "
                    "jobs with n_jobs=1 (jobs in the sweep's process) and n_jobs=2 (loky "
                    "workers); overhead = per-job slope of wall (CPU: of the command's and "
                    "its workers' CPU) minus the episode (median episode_s; CPU: the same "
                    "episode timed in this process); speedup = 2n-job command wall with 1 "
                    "worker / with 2; throughput_speedup = per-job slope with 1 worker / "
                    "with 2 (start-up, worker spawning and the table cancel); "
                    "cpu_bound_speedup = 2 x per-job CPU slope with 1 worker / with 2 (two "
                    "free cores at most); load = 1-min load average before each sweep"}


def _progress_text(r: dict) -> str:
    return (f"{r['sim']}: {1e3 * r['overhead_s']:.0f} ms per job beyond the episode "
            f"({1e3 * r['overhead_cpu_s']:.0f} ms CPU; in a worker "
            f"{1e3 * r['worker_overhead_cpu_s']:.0f} ms CPU); {r['jobs']} jobs: 1 worker "
            f"{r['one_worker_s']:.2f} s, 2 workers {r['two_workers_s']:.2f} s "
            f"(x{r['speedup']:.2f}; per job x{_x(r['throughput_speedup'])}, CPU bound "
            f"x{_x(r['cpu_bound_speedup'])}); load "
            f"{min(r['load']):.1f}-{max(r['load']):.1f}")


def _x(v: float | None) -> str:
    return f"{v:.2f}" if v is not None else "n/a"


def sweep_rows(d: dict) -> list[tuple[str, str, str]]:
    out = []
    for r in d["rows"]:
        old = r.get("old")
        was = (f" (Hydra's own path: {1e3 * old['overhead_s']:.0f} ms wall, "
               f"{1e3 * old['overhead_cpu_s']:.0f} ms CPU)" if old else "")
        out.append((f"sweep, {r['sim']} partial_L", "per-job overhead beyond the episode",
                    f"{1e3 * r['overhead_s']:.0f} ms wall, {1e3 * r['overhead_cpu_s']:.0f} ms "
                    f"CPU, in a worker {1e3 * r['worker_overhead_cpu_s']:.0f} ms CPU{was}; "
                    f"episode {1e3 * r['episode_s']:.0f} ms"))
        was = (f" (Hydra's own path: x{old['speedup']:.2f}, per job "
               f"x{_x(old['throughput_speedup'])})" if old else "")
        out.append((f"sweep, {r['sim']} partial_L", f"{r['jobs']} jobs, 1 vs 2 workers",
                    f"x{r['speedup']:.2f} command ({r['one_worker_s']:.2f} s -> "
                    f"{r['two_workers_s']:.2f} s wall), x{_x(r['throughput_speedup'])} per "
                    f"job ({1e3 * r['one_worker_per_job_s']:.0f} -> "
                    f"{1e3 * r['two_workers_per_job_s']:.0f} ms), at most "
                    f"x{_x(r['cpu_bound_speedup'])} from CPU time{was}; load average "
                    f"{min(r['load']):.1f}-{max(r['load']):.1f}"))
    return out


def sweep_figures(d: dict) -> dict[str, float]:
    out = {}
    for r in d["rows"]:
        out[f"sweep {r['sim']} per-job overhead [ms]"] = 1e3 * r["overhead_s"]
        out[f"sweep {r['sim']} per-job overhead, CPU [ms]"] = 1e3 * r["overhead_cpu_s"]
        out[f"sweep {r['sim']} per-job overhead in a worker, CPU [ms]"] = \
            1e3 * r["worker_overhead_cpu_s"]
        out[f"sweep {r['sim']} 2-worker speed-up"] = r["speedup"]
        for f, name in (("throughput_speedup", "per job"), ("cpu_bound_speedup", "CPU bound")):
            if r.get(f) is not None:
                out[f"sweep {r['sim']} 2-worker speed-up, {name}"] = r[f]
    return out
