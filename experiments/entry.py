"""What ``run.py`` does inside a Hydra job: pick the output folder, run, report.

Single run: ``<output_root>/<run-id>/``; one line per move and event on stderr while it runs
(``quiet=true``: none), then a short summary on stdout (``json=true``: the summary as JSON);
bad inputs print one ``error:`` line and exit 1.
Multirun job: Hydra's job folder (``sweeps/<name>/<override_dirname>/``, see
:mod:`experiments.sweepdirs`); a failure is written to that job's ``summary.json`` (unless
the folder holds a run's summary) and the sweep goes on; the sweep callback prints one line
per job.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from hydra.core.hydra_config import HydraConfig
from hydra.types import RunMode

from icarus.errors import IcarusError

from . import (  # noqa: F401 - sweepdirs: resolvers
    callbacks,
    pipeline,
    progress,
    rundir,
    sweepdirs,
    userfiles,
)
from .spec import to_plain


def _hydra_context() -> tuple[bool, str | None, tuple[str, ...], str]:
    """(is a multirun job, its output folder, extra search-path dirs, the layout's file)."""
    try:
        hc = HydraConfig.get()
    except ValueError:
        return False, None, (), ""
    search = tuple(
        str(s.path) if hasattr(s, "path") else str(s) for s in (hc.searchpath or ())
    ) + userfiles.search_dirs()  # user folders: run.py keeps them from Hydra
    multirun = hc.mode == RunMode.MULTIRUN
    return multirun, (hc.runtime.output_dir if multirun else None), search, _layout_file(hc)


def _layout_file(hc: Any) -> str:
    """The YAML file Hydra took the ``layout`` group option from (first file source that
    has it, in search-path order), or ``""``."""
    try:
        choice = hc.runtime.choices.get("layout")
        sources = list(hc.runtime.config_sources)
    except Exception:  # noqa: BLE001 - only used to name the file in error messages
        return ""
    if not choice:
        return ""
    if userfiles.origin("layout", str(choice)):  # a user file, registered as data by run.py
        return userfiles.origin("layout", str(choice))
    for src in sources:
        if str(src.get("schema")) != "file":
            continue
        p = Path(str(src.get("path"))) / "layout" / f"{choice}.yaml"
        if p.is_file():
            return str(p)
    return ""


def print_summary(summary: dict[str, Any], out: Path, as_json: bool = False) -> None:
    """The end of a single run on stdout: for people (:func:`progress.summary_text`), or
    with ``json=true`` the summary as JSON (for scripts)."""
    text = progress.summary_json(summary, out) if as_json else progress.summary_text(summary, out)
    print(text, flush=True)


def failure_summary(cfg: Any, out: Path, exc: BaseException) -> dict:
    """A summary for a job that could not start (bad layout, knowledge, goal), written to
    ``out/summary.json`` unless that holds a run's summary (another config's, or a folder
    another run holds): a failure never replaces a recording's summary."""
    data = to_plain_or_empty(cfg)
    s = {
        "layout": (data.get("layout") or {}).get("name"),
        "solver": (data.get("solver") or {}).get("variant"),
        "sim": (data.get("sim") or {}).get("kind"),
        "goal": data.get("goal"),
        "seed": data.get("seed"),
        "success": False,
        "complete": False,
        "failure_reason": str(exc),
        "config": data,
    }
    old = rundir.read_summary(out)
    if isinstance(exc, rundir.RunDirError) or (old is not None and old.get("config_hash")):
        return s
    try:
        out.mkdir(parents=True, exist_ok=True)
        pipeline.write_json(out / pipeline.SUMMARY, s)
    except OSError:  # the job's line still says why it failed
        pass
    return s


def to_plain_or_empty(cfg: Any) -> dict:
    try:
        return to_plain(cfg)
    except IcarusError:
        return {}


def error_line(exc: BaseException) -> str:
    """``error: ...`` for a run that stopped on an error of its own."""
    line = f"error: {exc}" if isinstance(exc, IcarusError) else (
        f"error: run failed: {type(exc).__name__}: {exc}")
    written = getattr(exc, "summary_written", None)
    if isinstance(exc, rundir.RunIOError):
        line += " (recorded in summary.json)" if written else " (summary.json not updated)"
    return line


def hydra_job(cfg: Any) -> dict | None:
    multirun, job_dir, search, layout_file = _hydra_context()
    if multirun:
        return _sweep_job(cfg, Path(job_dir), search, layout_file)
    viewer = _live_viewer(cfg)
    live = None if cfg.get("quiet") else progress.Progress()  # one line per move and event
    try:
        try:
            summary = pipeline.run(cfg, search_dirs=search, layout_file=layout_file,
                                   on_cycle=live, live=viewer)
        finally:  # the live lines end before the error or the summary
            if live is not None:
                live.close()
    except KeyboardInterrupt:
        print("interrupted; partial recording kept (summary.json has complete: false)",
              file=sys.stderr)
        sys.exit(1)
    except Exception as exc:  # noqa: BLE001 - the summary already records it
        print(error_line(exc), file=sys.stderr)
        sys.exit(1)
    out = Path(str(cfg.output_root)) / summary["run_id"]
    print_summary(summary, out, as_json=bool(cfg.get("json")))
    return summary


def _live_viewer(cfg: Any):
    """``viewer=spawn|serve-web``: the viewer started and connected before the run (a
    :class:`~experiments.live.LiveView`), or ``None``; one ``error:`` line and exit 1 if it
    cannot be."""
    mode = str(cfg.get("viewer") or "none")
    if mode == "none":
        return None
    # deferred: rerun (heavy), only when a view is wanted
    from . import live, viewing  # rerun's logging side: only when a live view is wanted

    try:
        if mode not in live.VIEWERS:
            raise viewing.ViewError(f"viewer={mode}: expected one of {', '.join(live.VIEWERS)}")
        if not cfg.recording.mcap:
            raise viewing.ViewError(f"viewer={mode} streams what run.mcap records: it needs "
                                    "recording.mcap=true")
        return live.LiveView.open(mode)
    except viewing.ViewError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(1)


def _sweep_job(cfg: Any, out: Path, search: tuple[str, ...], layout_file: str) -> dict:
    """One job of a sweep, in its own folder; the sweep callback prints its line. A failing
    job returns its failure (and the sweep goes on); Ctrl-C stops the sweep."""
    try:
        rundir.under(str(cfg.output_root), out, "sweep job")
        summary = pipeline.run(cfg, out_dir=out, search_dirs=search, layout_file=layout_file)
    except KeyboardInterrupt:  # the sweep stops (callbacks: one line, the table of what ran)
        _record_interrupted(out)
        raise
    except Exception as exc:  # noqa: BLE001 - one failing job must not stop the sweep
        if not getattr(exc, "summary_written", False):
            failure_summary(cfg, out, exc)
        return {"complete": False, "failure_reason": error_line(exc)[len("error: "):]}
    # Hydra keeps every job's return value until the sweep ends: the results only (the
    # resolved config is in the job's summary.json), so a long sweep's memory stays flat
    return {k: v for k, v in summary.items() if k not in ("config", "files", "file_sizes")}


def _record_interrupted(out: Path) -> None:
    """The interrupted job in the sweep's progress (the callback never sees it end)."""
    try:
        sweep_dir = Path(str(HydraConfig.get().sweep.dir))
        job = str(out.resolve().relative_to(sweep_dir.resolve()))
        callbacks.record_job(sweep_dir, job, {"status": "crashed", "skipped": False,
                                              "failure_reason": "interrupted"})
    except (ValueError, OSError):
        pass
