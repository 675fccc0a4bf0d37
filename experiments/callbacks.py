"""Hydra callback for sweeps: one line per job, one table of all jobs' summaries.

``on_multirun_start`` lists the sweep's jobs (their folders, see :mod:`experiments.sweepdirs`)
in ``<sweep dir>/sweep.json`` and adds them to ``jobs.json`` (every job this folder's sweeps
ran: the table covers them all, so a sweep never drops another's rows), and starts
``progress.jsonl``. ``on_job_end`` (in whichever process ran the job: joblib and submitit run
it in the worker) appends the job's outcome to ``progress.jsonl`` under a lock and prints one
line: the job, how it ended, its moves, and the sweep's counts so far (succeeded = the goal
was reached; failed = the run ended without it; crashed = the run did not end: an error, a
bad input, an interrupt). ``on_multirun_end`` writes ``summary.csv`` and ``summary.parquet``
(one row per job, ``sweep_status`` = this sweep's outcome of the job) and prints the totals;
a job whose complete ``summary.json`` for the same config hash was there already is skipped
(a resumed sweep redoes only incomplete jobs). Ctrl-C ends the sweep with one line; the table
of what ran is written.
"""

from __future__ import annotations

import fcntl
import json
import os
import resource
import sys
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .rundir import RunDirError, under
from .sweepdirs import SweepError, check_distinct, check_overrides, sweep_jobs

JOBS = "jobs.json"
SWEEP = "sweep.json"
PROGRESS = "progress.jsonl"
TABLE_CSV = "summary.csv"
TABLE_PARQUET = "summary.parquet"
DROP = ("config", "files", "file_sizes")
STATUSES = ("succeeded", "failed", "crashed")


def _summary(job_dir: Path) -> dict[str, Any] | None:
    try:
        s = json.loads((job_dir / "summary.json").read_text())
    except (OSError, ValueError):
        return None
    return s if isinstance(s, dict) else None


def _read_list(path: Path, key: str | None = None) -> list[str] | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    data = data.get(key) if key and isinstance(data, dict) else data
    return [str(j) for j in data] if isinstance(data, list) else None


def _jobs(sweep_dir: Path) -> list[str]:
    jobs = _read_list(sweep_dir / JOBS)
    if jobs is not None:
        return jobs
    return sorted(str(p.parent.relative_to(sweep_dir)) for p in sweep_dir.glob("*/summary.json"))


def rss_mb() -> float:
    """Resident memory of this process [MB] (VmRSS; the peak where /proc is missing)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024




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


def job_outcome(job_return: Any) -> dict[str, Any]:
    """What a job's return says: ``status`` (succeeded | failed | crashed), ``skipped``, and
    end, moves, cycles or the failure reason for the job's line."""
    value = getattr(job_return, "_return_value", None)  # .return_value re-raises a failure
    if not isinstance(value, dict):
        return {"status": "crashed", "skipped": False,
                "failure_reason": f"{type(value).__name__}: {value}"}
    if not value.get("complete"):
        status = "crashed"
    else:
        status = "succeeded" if value.get("success") else "failed"
    keep = ("end", "end_cause", "moves", "cycles", "failure_reason")
    return {"status": status, "skipped": bool(value.get("skipped")),
            **{k: value.get(k) for k in keep}}


def record_job(sweep_dir: Path, job: str, outcome: dict[str, Any]) -> list[dict[str, Any]]:
    """Append the job's outcome to ``progress.jsonl`` and return the sweep's outcomes so far
    (under an exclusive lock: each job sees its own line and those before it)."""
    with open(sweep_dir / PROGRESS, "a+", encoding="utf-8") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        f.write(json.dumps({"job": job, **outcome}, sort_keys=True) + "\n")
        f.flush()
        f.seek(0)
        return _outcomes(f.read())


def _outcomes(text: str) -> list[dict[str, Any]]:
    out = []
    for line in text.splitlines():
        try:
            row = json.loads(line)
        except ValueError:
            continue
        if isinstance(row, dict):
            out.append(row)
    return out


def read_outcomes(sweep_dir: Path) -> list[dict[str, Any]]:
    try:
        return _outcomes((sweep_dir / PROGRESS).read_text(encoding="utf-8"))
    except OSError:
        return []


def counts(outcomes: list[dict[str, Any]], total: int | None) -> str:
    """``3/8 done: 2 succeeded, 1 failed, 0 crashed``."""
    n = {s: sum(o.get("status") == s for o in outcomes) for s in STATUSES}
    of = f"/{total}" if total is not None else ""
    return f"{len(outcomes)}{of} done: " + ", ".join(f"{n[s]} {s}" for s in STATUSES)


def job_line(job: str, outcome: dict[str, Any]) -> str:
    """One line for a job: what happened, then how it ended."""
    tag = "skipped (already complete)" if outcome.get("skipped") else "recorded"
    if outcome["status"] == "crashed":
        reason = " ".join(str(outcome.get("failure_reason") or "").split())
        return f"crashed: {job}: {reason[:200]}"
    return (f"{tag}: {job}: {outcome.get('end')} ({outcome.get('end_cause')}), "
            f"{outcome.get('moves')} moves, {outcome.get('cycles')} cycles")


def write_table(sweep_dir: Path) -> Path:
    """One row per job (a job without summary.json: complete=False and why); ``sweep_status``
    is the last sweep's outcome of the job (``not run`` if it did not get to it)."""
    # deferred: pandas (heavy): only for a sweep's table, not in every run
    import pandas as pd

    status = {o.get("job"): o.get("status") for o in read_outcomes(sweep_dir)}
    rows = []
    for j in _jobs(sweep_dir):
        s = _summary(sweep_dir / j)
        row = {"job": j, "sweep_status": status.get(j, "not run")}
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


def _job_name(config: DictConfig, sweep_dir: Path) -> str:
    out = Path(str(config.hydra.runtime.output_dir))
    try:
        return str(out.resolve().relative_to(sweep_dir.resolve())) if out != sweep_dir else "."
    except ValueError:
        return str(out)


class SweepSummary(Callback):
    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        try:
            check_overrides([str(o) for o in config.hydra.overrides.task])
            sweep_dir = under(str(config.output_root), str(config.hydra.sweep.dir), "sweep")
        except Exception as exc:  # noqa: BLE001 - before any job: one line, no traceback
            print(f"error: {_own_error(exc)}", file=sys.stderr)
            sys.exit(1)
        try:
            jobs = sweep_jobs(config)
        except Exception as exc:  # noqa: BLE001 - another sweeper: fall back to scanning
            print(f"sweep: cannot list jobs up front ({exc}); the table lists what ran")
            jobs = None
        try:
            check_distinct(jobs or [])
            sweep_dir.mkdir(parents=True, exist_ok=True)
        except (SweepError, OSError) as exc:  # before any job and any folder: one line
            print(f"error: sweep: {exc}", file=sys.stderr)
            sys.exit(1)
        old = _read_list(sweep_dir / JOBS) or []
        if jobs is None:
            (sweep_dir / JOBS).unlink(missing_ok=True)
        else:
            union = old + [j for j in jobs if j not in set(old)]
            (sweep_dir / JOBS).write_text(json.dumps(union, indent=1) + "\n")
        args = [str(o) for o in config.hydra.overrides.task]
        (sweep_dir / SWEEP).write_text(json.dumps({"args": args, "jobs": jobs}, indent=1) + "\n")
        (sweep_dir / PROGRESS).write_text("")
        _stop_quietly_on_interrupt(sweep_dir)
        n = f"{len(jobs)} jobs" if jobs is not None else "jobs"
        print(f"sweep: {n} -> {sweep_dir}", flush=True)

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
        job = _job_name(config, sweep_dir)
        outcome = job_outcome(job_return)
        try:
            done = record_job(sweep_dir, job, outcome)
        except OSError as exc:
            print(f"{job_line(job, outcome)} | progress not recorded: {exc}", flush=True)
            return
        jobs = _read_list(sweep_dir / SWEEP, "jobs")
        total = len(jobs) if jobs is not None else None
        print(f"{job_line(job, outcome)} | progress: {counts(done, total)}; this process "
              f"{rss_mb():.0f} MB resident", flush=True)

    def on_multirun_end(self, config: DictConfig, **kwargs: Any) -> None:
        sweep_dir = Path(str(config.hydra.sweep.dir))
        done = read_outcomes(sweep_dir)
        jobs = _read_list(sweep_dir / SWEEP, "jobs")
        csv = write_table(sweep_dir)
        skipped = sum(bool(o.get("skipped")) for o in done)
        print(f"sweep finished: {counts(done, len(jobs) if jobs is not None else None)}; "
              f"{len(done) - skipped} run, {skipped} skipped (already complete)")
        print(f"sweep table: {csv}")


def _own_error(exc: BaseException) -> BaseException:
    """The :class:`RunDirError` OmegaConf wrapped while resolving the sweep folder, if any."""
    seen: BaseException | None = exc
    while seen is not None:
        if isinstance(seen, RunDirError):
            return seen
        seen = seen.__cause__ or seen.__context__
    return exc


def _stop_quietly_on_interrupt(sweep_dir: Path) -> None:
    """Ctrl-C during the sweep: no traceback; one line, and the table of what ran (each
    interrupted job's summary.json says complete: false; the same command resumes)."""
    previous = sys.excepthook
    pid = os.getpid()

    def hook(kind, value, tb):
        if not issubclass(kind, KeyboardInterrupt) or os.getpid() != pid:
            previous(kind, value, tb)
            return
        done = read_outcomes(sweep_dir)
        jobs = _read_list(sweep_dir / SWEEP, "jobs")
        try:
            where = f"; table of what ran: {write_table(sweep_dir)}"
        except Exception as exc:  # noqa: BLE001 - the line must still be printed
            where = f"; table not written: {exc}"
        print(f"interrupted: sweep stopped at {counts(done, len(jobs) if jobs else None)}"
              f"{where} (the same command resumes it)", file=sys.stderr, flush=True)

    sys.excepthook = hook
