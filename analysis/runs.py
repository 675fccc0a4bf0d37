"""One row per run from what it left behind: ``summary.json``, ``run.mcap``, a sweep's
``jobs.json`` (for ``compare.py``; reads only, never imports ``robot`` nor runs anything).

A run is *broken* when its ``summary.json`` is missing, unparseable, incomplete, of the wrong
shape (a field of the wrong type or out of range) or contradicts the recording; or its
``run.mcap`` is damaged anywhere (``experiments.mcapcheck``: framing, CRCs, summary section,
trailing bytes), has damaged metadata, was recovered, or lacks the result a finished run
writes. A broken run keeps a row (``status`` broken, ``problem`` says why) with what could be
salvaged: a complete summary that checks, else the MCAP's ``icarus.result``, else its readable
``/icarus/cycle`` records (so a killed run shows the cycles and moves it recorded, not the
placeholder summary it left), else the summary as it is.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback
from analysis.checks import (
    COUNTS,
    MAX_COUNT,
    MCAP,
    SUMMARY,
    changed_since_written,
    contradiction,
    count,
    from_mcap,
    obj,
    read_mcap,
    read_summary,
)

ROOT = Path(__file__).resolve().parents[1]
JOBS = "jobs.json"
COLUMNS = ["run", "status", "problem", "source", "layout", "blocks", "solver", "goal", "letter",
           "sim", "seed", "success", "end", "moves", "cycles", "problem_solving_cycles",
           "learned_skill_count", "extra_knowledge", "sim_time", "wall_time", "failure_reason",
           "faults", "layout_key"]
MAX_PRESET = 1 << 16  # [characters] read of a solver preset file
_NAME = re.compile(r"[A-Za-z0-9_]{1,64}")


def _blocks(layout: dict) -> int | None:
    blocks = layout.get("blocks")
    if isinstance(blocks, list) and blocks:
        return len(blocks)
    return count(obj(layout.get("generator")).get("count"))


def _extra_knowledge(config: dict) -> int:
    """Knowledge files beyond the shipped ones (learned skills, typically)."""
    files = obj(config.get("knowledge")).get("files")
    shipped = ROOT / "conf" / "knowledge"
    return sum(1 for f in files if isinstance(f, str) and "/" in f
               and Path(f).resolve().parent != shipped) if isinstance(files, list) else 0


def _end(s: dict) -> str | None:
    if s.get("end"):
        return str(s["end"])
    if s.get("success"):
        return "success"
    if str(s.get("failure_reason") or "").startswith("max_cycles"):
        return "limit"
    return "failure" if s.get("complete") else None


def _faults(f: Any) -> str:
    """The run's injected-fault condition in short (``none`` without faults)."""
    if not isinstance(f, dict) or f.get("kind", "none") == "none":
        return "none"
    kind = str(f["kind"])
    try:
        if kind == "noise":
            return f"noise {float(f.get('noise_std') or 0) * 1000:g} mm"
        if kind == "push":
            at = f.get("at_cycle") or 0
            where = f"cycle {at}" if at else f"move {f.get('move', 1)}"
            return f"push {f.get('block') or ''} after {where}".replace("  ", " ")
        if kind == "slip":
            return f"slip move {f.get('move', 1)} x{f.get('times', 1)}"
    except (TypeError, ValueError):
        return f"{kind} (unreadable)"
    return kind


def _row(run: str, s: dict, status: str, problem: str, source: str) -> dict:
    c = obj(s.get("config"))
    layout = obj(c.get("layout"))
    goal = s.get("goal") or c.get("goal")
    key = None
    faults = _faults(c.get("faults"))
    if c:
        basis = [layout, goal, obj(c.get("sim")).get("kind"), c.get("tolerance")]
        if faults != "none":  # a faulted run is compared only with the same faults
            basis.append(c.get("faults"))
        key = hashlib.sha256(json.dumps(basis, sort_keys=True, default=str).encode()
                             ).hexdigest()[:12]
    head = str(goal).strip("( ").split(" ")[0] if goal else ""
    return {
        "run": run, "status": status, "problem": problem, "source": source,
        "layout": s.get("layout"), "blocks": _blocks(layout), "solver": s.get("solver"),
        "goal": goal, "letter": head.removeprefix("letter-").upper() if head.startswith("letter-")
        else head, "sim": s.get("sim"), "seed": s.get("seed"), "success": s.get("success"),
        "end": _end(s), **{k: count(s.get(k)) for k in COUNTS},
        "extra_knowledge": _extra_knowledge(c), "sim_time": s.get("sim_time"),
        "wall_time": obj(s.get("wall_clock")).get("total_s"),
        "failure_reason": s.get("failure_reason"), "faults": faults, "layout_key": key,
    }


def load_run(run_dir: Path, name: str | None = None, mcap: Path | None = None) -> dict:
    """One row for the run in ``run_dir`` (or for the recording ``mcap`` alone)."""
    name = name if name is not None else str(run_dir)
    summary, s_problem = read_summary(run_dir / SUMMARY) if mcap is None else (None, "")
    mcap = mcap if mcap is not None else run_dir / MCAP
    rec, m_problem = read_mcap(mcap) if mcap.exists() else (None, "")
    problems = [p for p in (s_problem, m_problem) if p]
    if summary is not None and rec is not None and not m_problem:
        problems += [p for p in [contradiction(summary, rec)] if p]
    if summary is not None and mcap.is_file():
        problems += [p for p in [changed_since_written(summary, mcap)] if p]
    status = "broken" if problems else "ok"
    if summary is not None and (summary.get("complete") or rec is None) and not m_problem:
        return _row(name, summary, status, "; ".join(problems), "summary")
    salvaged, source = from_mcap(rec) if rec is not None else ({}, "none")
    if source == "none" and summary is not None:  # nothing readable in the MCAP
        salvaged, source = summary, "summary"
    if source == "none":
        problems.append("nothing to salvage")
    return _row(name, salvaged, "broken" if problems else "ok", "; ".join(problems), source)


def _preset(name: str) -> dict:
    """A shipped solver preset's ``variant`` and ``grounding`` (``{}`` if there is none)."""
    path = ROOT / "conf" / "solver" / f"{name}.yaml"
    if not _NAME.fullmatch(name) or not path.is_file():
        return {}
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")[:MAX_PRESET])
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return {}
    return {k: str(data[k]) for k in ("variant", "grounding") if k in data} \
        if isinstance(data, dict) else {}


def _from_job_name(job: str) -> dict:
    """Layout, solver and seed from a sweep job's ``override_dirname`` (``k=v,k=v``); a solver
    preset (``solver=original_grounded``) named by its variant and grounding, as runs are."""
    kv = dict(p.split("=", 1) for p in job.split(",") if "=" in p)
    solver = kv.get("solver")
    preset = _preset(solver) if solver else {}
    variant = kv.get("solver.variant", preset.get("variant", solver))
    grounding = kv.get("solver.grounding", preset.get("grounding", "none"))
    if variant:
        solver = variant if grounding == "none" else f"{variant}-{grounding}"
    return {"layout": kv.get("layout"), "solver": solver, "seed": kv.get("seed")}


def _run_dirs(root: Path) -> list[Path]:
    found = {p.parent for pat in (SUMMARY, MCAP) for p in root.rglob(pat)}
    return sorted(found)


def load(root: Path) -> pd.DataFrame:
    """One row per run below ``root`` (``run`` = its folder relative to root); a sweep job
    listed in ``jobs.json`` that left nothing behind is a broken row too."""
    root = Path(root)
    if root.is_file():
        return typed(pd.DataFrame([load_run(root.parent, str(root), mcap=root)], columns=COLUMNS))
    rows = [load_run(d, str(d.relative_to(root)) or ".") for d in _run_dirs(root)]
    seen = {r["run"] for r in rows}
    for jobs in sorted(root.rglob(JOBS)):
        try:
            listed = json.loads(jobs.read_text())
        except (OSError, ValueError, RecursionError):
            continue
        for j in listed if isinstance(listed, list) else []:
            name = str((jobs.parent / str(j)).relative_to(root))
            if name not in seen:
                rows.append(_row(name, _from_job_name(str(j)), "broken", "listed in jobs.json, "
                                 "left no summary.json nor run.mcap (job did not run)", "none"))
    return typed(pd.DataFrame(rows, columns=COLUMNS))


NUMERIC = ("blocks", "seed", "moves", "cycles", "problem_solving_cycles", "learned_skill_count",
           "extra_knowledge", "sim_time", "wall_time")


def typed(df: pd.DataFrame) -> pd.DataFrame:
    """Numbers as numbers (nullable), success as a nullable boolean, whatever was salvaged."""
    df = df.copy()
    for c in NUMERIC:
        df[c] = pd.to_numeric(df[c], errors="coerce")
        if c not in ("sim_time", "wall_time"):
            big = df[c].abs() > MAX_COUNT
            df[c] = df[c].where(~big).round().astype("Int64")
        else:
            df[c] = df[c].where(df[c].abs() < math.inf)
    df["success"] = df["success"].map(lambda v: v if isinstance(v, bool) else pd.NA
                                      ).astype("boolean")
    return df
