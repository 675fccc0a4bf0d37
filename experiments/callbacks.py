"""Hydra callback for sweeps: progress lines and one table of all jobs' summaries.

``on_multirun_start`` lists the sweep's jobs (their ``override_dirname`` folders) in
``<sweep dir>/jobs.json``; ``on_job_end`` prints ``progress: k/N done, f failed`` (read from
the jobs' ``summary.json`` files, so it is right across worker processes);
``on_multirun_end`` writes ``summary.csv`` and ``summary.parquet`` with one row per job and
prints how many jobs ran and how many were skipped (their complete ``summary.json`` for the
same config hash predates this sweep: a resumed sweep redoes only incomplete jobs).
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

JOBS = "jobs.json"
TABLE_CSV = "summary.csv"
TABLE_PARQUET = "summary.parquet"
DROP = ("config", "files")


def sweep_jobs(config: DictConfig) -> list[str]:
    """The ``override_dirname`` of every job the basic sweeper will launch."""
    from hydra._internal.config_loader_impl import get_overrides_dirname
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser

    hc = config.hydra
    parser = OverridesParser.create()
    overrides = parser.parse_overrides(list(hc.overrides.task))
    od = hc.job.config.override_dirname
    jobs = []
    for batch in BasicSweeper.split_arguments(overrides, None):
        for job in batch:
            parsed = parser.parse_overrides(job)
            jobs.append(
                get_overrides_dirname(
                    parsed, list(od.exclude_keys), str(od.item_sep), str(od.kv_sep)
                )
            )
    return jobs


def _summary(job_dir: Path) -> dict[str, Any] | None:
    try:
        return json.loads((job_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return None


def _jobs(sweep_dir: Path) -> list[str]:
    try:
        return list(json.loads((sweep_dir / JOBS).read_text()))
    except (OSError, ValueError):
        return sorted(p.parent.name for p in sweep_dir.glob("*/summary.json"))


# summary.json path -> (mtime_ns, complete): progress after each job reads only the summaries
# written since it last looked (re-reading all of them made a 500-job sweep quadratic)
_COMPLETE: dict[Path, tuple[int, bool]] = {}


def _complete(job_dir: Path) -> bool | None:
    """Whether the job's summary says complete; None without a readable summary."""
    p = job_dir / "summary.json"
    try:
        m = p.stat().st_mtime_ns
    except OSError:
        return None
    hit = _COMPLETE.get(p)
    if hit is not None and hit[0] == m:
        return hit[1]
    s = _summary(job_dir)
    if s is None:
        return None
    _COMPLETE[p] = (m, bool(s.get("complete")))
    return _COMPLETE[p][1]


def rss_mb() -> float:
    """Resident memory of this process [MB] (VmRSS; the peak where /proc is missing)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def progress(sweep_dir: Path) -> tuple[int, int, int]:
    """(jobs with a summary, jobs in total, jobs whose summary is incomplete = failed)."""
    jobs = _jobs(sweep_dir)
    done = failed = 0
    for j in jobs:
        c = _complete(sweep_dir / j)
        if c is None:
            continue
        done += 1
        failed += 0 if c else 1
    return done, len(jobs), failed


def skipped(sweep_dir: Path, since_ns: int) -> tuple[int, int]:
    """(jobs whose summary.json was not rewritten since ``since_ns``, jobs rewritten)."""
    old = new = 0
    for j in _jobs(sweep_dir):
        try:
            m = (sweep_dir / j / "summary.json").stat().st_mtime_ns
        except OSError:
            continue
        if m < since_ns:
            old += 1
        else:
            new += 1
    return old, new


def flatten(summary: dict[str, Any]) -> dict[str, Any]:
    row = {}
    for k, v in summary.items():
        if k in DROP:
            continue
        if isinstance(v, dict):
            for kk, vv in v.items():
                row[f"{k}.{kk}"] = vv
        else:
            row[k] = v
    return row


def write_table(sweep_dir: Path) -> Path:
    """One row per job (a job without summary.json: complete=False and why)."""
    import pandas as pd

    rows = []
    for j in _jobs(sweep_dir):
        s = _summary(sweep_dir / j)
        row = {"job": j}
        row.update(
            flatten(s) if s is not None
            else {"complete": False, "failure_reason": "no summary.json (job did not run)"}
        )
        rows.append(row)
    df = pd.DataFrame(rows)
    csv = sweep_dir / TABLE_CSV
    df.to_csv(csv, index=False)
    try:
        df.astype({c: "string" for c in df.columns if df[c].dtype == object}).to_parquet(
            sweep_dir / TABLE_PARQUET, index=False
        )
    except (ImportError, ValueError) as exc:  # parquet is a convenience, the CSV is the table
        print(f"sweep: parquet not written: {exc}")
    return csv


class SweepSummary(Callback):
    def __init__(self) -> None:
        self.started_ns = 0

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        self.started_ns = time.time_ns()
        sweep_dir = Path(str(config.hydra.sweep.dir))
        sweep_dir.mkdir(parents=True, exist_ok=True)
        try:
            jobs = sweep_jobs(config)
        except Exception as exc:  # noqa: BLE001 - another sweeper: fall back to scanning
            print(f"sweep: cannot list jobs up front ({exc}); the table lists what ran")
            (sweep_dir / JOBS).unlink(missing_ok=True)
            return
        (sweep_dir / JOBS).write_text(json.dumps(jobs, indent=1) + "\n")
        print(f"sweep: {len(jobs)} jobs -> {sweep_dir}")

    def on_job_end(self, config: DictConfig, job_return: Any, **kwargs: Any) -> None:
        if str(config.hydra.mode) != "RunMode.MULTIRUN":
            return
        # The launcher keeps every job's JobReturn until the sweep ends; its copies of the
        # job's config and Hydra config are what made a long sweep's memory grow (~0.17 MB
        # per job). The job's resolved config is in its summary.json and run.mcap.
        for attr in ("cfg", "hydra_cfg"):
            if hasattr(job_return, attr):
                setattr(job_return, attr, None)
        sweep_dir = Path(str(config.hydra.sweep.dir))
        if not (sweep_dir / JOBS).is_file():
            return
        done, total, failed = progress(sweep_dir)
        print(f"progress: {done}/{total} done, {failed} failed, this process {rss_mb():.0f} MB "
              "resident", flush=True)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(str(config.hydra.sweep.dir))
        done, total, failed = progress(sweep_dir)
        csv = write_table(sweep_dir)
        old, new = skipped(sweep_dir, self.started_ns)
        print(f"sweep finished: {done}/{total} jobs with a summary, {failed} failed, "
              f"{new} run, {old} skipped (already complete)")
        print(f"sweep table: {csv}")
