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
from experiments.mcapio import read

ROOT = Path(__file__).resolve().parents[1]
SUMMARY, MCAP, JOBS = "summary.json", "run.mcap", "jobs.json"
REQUIRED = ("layout", "solver", "goal", "seed", "success", "moves", "cycles",
            "problem_solving_cycles", "complete")
COLUMNS = ["run", "status", "problem", "source", "layout", "blocks", "solver", "goal", "letter",
           "sim", "seed", "success", "end", "moves", "cycles", "problem_solving_cycles",
           "learned_skill_count", "extra_knowledge", "sim_time", "wall_time", "failure_reason",
           "faults", "layout_key"]
MAX_COUNT = 10**9  # a move or cycle count above this is damage, not a result
MAX_SUMMARY = 1 << 26  # [byte] a summary.json larger than this is not read
MAX_PRESET = 1 << 16  # [characters] read of a solver preset file
_NAME = re.compile(r"[A-Za-z0-9_]{1,64}")
COUNTS = ("moves", "cycles", "problem_solving_cycles", "learned_skill_count")
# Summary fields and what they must be (None allowed for the optional ones).
TYPES = {"layout": str, "solver": str, "goal": str, "sim": str, "seed": int, "success": bool,
         "complete": bool, "config": dict, "wall_clock": dict, "failure_reason": str,
         "end": str, "config_hash": str}
COMPARED = ("moves", "cycles", "success", "complete", "problem_solving_cycles")
# A cycle record's problem_solving flag is the agent's count from this schema version on
# (icarus.record.CycleRecord); older recordings' flags mean something else: not counted.
PROBLEM_SOLVING_SINCE = 4


def _obj(x: Any) -> dict:
    return x if isinstance(x, dict) else {}


def _count(v: Any) -> int | None:
    return v if isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= MAX_COUNT else None


def _shape_problem(s: dict) -> str:
    """What is wrong with the summary's fields (``""`` if nothing)."""
    for k in COUNTS:
        if k in s and s[k] is not None and _count(s[k]) is None:
            return f"field {k}: expected a count 0..{MAX_COUNT}, got {json.dumps(s[k])[:40]}"
    for k, t in TYPES.items():
        v = s.get(k)
        if v is not None and (not isinstance(v, t) or (t is int and isinstance(v, bool))):
            return f"field {k}: expected {t.__name__}, got {type(v).__name__}"
    t = s.get("sim_time")
    if t is not None and (isinstance(t, bool) or not isinstance(t, (int, float))
                          or not math.isfinite(t) or t < 0):
        return f"field sim_time: expected a time [s], got {json.dumps(t)[:40]}"
    return ""


def _read_summary(path: Path) -> tuple[dict | None, str]:
    """(summary, problem): the summary if its shape is right, and what is wrong if anything."""
    if not path.is_file():
        return None, f"{path.name} missing" + ("" if not path.exists() else " (not a file)")
    try:
        if path.stat().st_size > MAX_SUMMARY:
            return None, f"{path.name} over {MAX_SUMMARY} bytes"
        s = json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, RecursionError) as exc:
        return None, f"{path.name} unparseable ({exc})"
    except OSError as exc:
        return None, f"{path.name} unreadable ({exc.strerror})"
    if not isinstance(s, dict):
        return None, f"{path.name}: expected a JSON object, got {type(s).__name__}"
    missing = [k for k in REQUIRED if k not in s]
    if missing:
        return None, f"{path.name} incomplete: no {', '.join(missing)}"
    shape = _shape_problem(s)
    if shape:
        return None, f"{path.name} damaged: {shape}"
    if not s.get("complete"):
        return s, f"run incomplete ({s.get('failure_reason') or 'complete: false'})"
    return s, ""


def _result(rec: Any) -> tuple[dict | None, str]:
    """The MCAP's ``icarus.result`` decoded, and what is wrong with it."""
    raw = rec.metadata.get("icarus.result")
    if raw is None:
        return None, ""
    try:
        out = {k: json.loads(v) for k, v in raw.items()}
    except (ValueError, RecursionError):
        return None, "icarus.result metadata damaged (not JSON)"
    shape = _shape_problem(out)
    return (None, f"icarus.result metadata damaged: {shape}") if shape else (out, "")


def _read_mcap(path: Path) -> tuple[Any, str]:
    """(recording or None, problem). Damage keeps what was read before it."""
    try:
        rec = read(path)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is reported, not raised
        return None, f"{path.name} corrupt, unreadable ({type(exc).__name__}: {exc})"
    n = len(rec.topic("/icarus/cycle"))
    if rec.truncated:
        return rec, f"{path.name} truncated or corrupt ({rec.error}; {n} cycles readable)"
    _, bad = _result(rec)
    bad = bad or _metadata_contradiction(rec)
    if bad:
        return rec, f"{path.name}: {bad}"
    recovered = rec.metadata.get("icarus.recovered")
    if recovered is not None:
        return rec, (f"{path.name} was recovered from a damaged file ({n} cycles; source: "
                     f"{recovered.get('cut') or 'complete'})")
    if "icarus.result" not in rec.metadata:
        return rec, f"{path.name} has no icarus.result (the run did not finish; {n} cycles)"
    return rec, ""


def _metadata_contradiction(rec: Any) -> str:
    """Where the recording's run metadata and its config disagree (damage: no CRC covers
    metadata records), ``""`` if they agree or there is nothing to compare."""
    run = rec.metadata.get("icarus.run")
    if run is None or "icarus.config" not in rec.metadata:
        return ""
    try:
        c = rec.config()
    except Exception as exc:  # noqa: BLE001 - damaged config metadata
        return f"icarus.config metadata damaged ({exc})"
    for key, value in (("seed", c.get("seed")), ("sim", _obj(c.get("sim")).get("kind")),
                       ("goal", c.get("goal"))):
        if key in run and run[key] != str(value):
            return (f"metadata damaged: icarus.run says {key} {run[key]!r}, icarus.config "
                    f"says {str(value)!r}")
    return ""


def _version(rec: Any) -> int:
    try:
        return rec.schema_version()
    except Exception:  # noqa: BLE001 - no (readable) version: the oldest
        return 0


def _cycle_records(rec: Any) -> list[dict]:
    out = []
    for m in rec.topic("/icarus/cycle"):
        try:
            c = m.json()
        except (ValueError, RecursionError):
            continue
        if isinstance(c, dict):
            out.append(c)
    return out


def _from_mcap(rec: Any) -> tuple[dict, str]:
    """Salvage a summary-like dict from a recording: its result metadata, else its cycles."""
    out: dict[str, Any] = {}
    try:
        out["config"] = rec.config()
    except Exception:  # noqa: BLE001 - no (usable) config metadata: salvage without it
        pass
    result, _ = _result(rec)
    if result:
        out.update(result)
        return out, "mcap-result"
    cycles = _cycle_records(rec)
    if not cycles and "config" not in out:
        return out, "none"
    c = _obj(out.get("config"))
    last = cycles[-1] if cycles else {}
    s = _obj(c.get("solver"))
    grounding = s.get("grounding", "none")
    out.update({
        "layout": _obj(c.get("layout")).get("name"),
        "solver": (s.get("variant") if grounding == "none" else
                   f"{s.get('variant')}-{grounding}") if s else None,
        "sim": _obj(c.get("sim")).get("kind"), "goal": c.get("goal"), "seed": c.get("seed"),
        "cycles": len(cycles), "moves": _count(last.get("moves")),
        "problem_solving_cycles": sum(bool(r.get("problem_solving")) for r in cycles)
        if _version(rec) >= PROBLEM_SOLVING_SINCE else None,
        "success": bool(last.get("success")), "sim_time": last.get("sim_time"),
        "failure_reason": last.get("failure_reason"),
    })
    return out, "mcap-cycles"


def _contradiction(summary: dict, rec: Any) -> str:
    """Where a summary and its recording disagree (``""`` if they do not)."""
    run = rec.metadata.get("icarus.run", {})
    if summary.get("config_hash") and run.get("config_hash") and \
            summary["config_hash"] != run["config_hash"]:
        return (f"summary.json contradicts run.mcap: config_hash {summary['config_hash'][:12]} "
                f"vs {run['config_hash'][:12]}")
    result, _ = _result(rec)
    for k in COMPARED if result else ():
        if k in result and result[k] != summary.get(k):
            return (f"summary.json contradicts run.mcap: {k} {json.dumps(summary.get(k))} vs "
                    f"{json.dumps(result[k])}")
    try:
        config = rec.config()
    except Exception:  # noqa: BLE001 - a recording without (usable) config: nothing to compare
        return ""
    if "config" in summary and summary["config"] != config:
        return "summary.json contradicts run.mcap: config differs"
    return ""


def _changed_since_written(summary: dict, mcap: Path) -> str:
    """``run.mcap`` is not the file the run wrote: its size or sha256 differs from what the
    run recorded in ``summary.json`` (damage where MCAP keeps no CRC: header, metadata)."""
    size = (summary.get("file_sizes") or {}).get(MCAP) if isinstance(
        summary.get("file_sizes"), dict) else None
    digest = summary.get("mcap_sha256")
    if isinstance(size, int) and mcap.stat().st_size != size:
        return (f"{MCAP} is {mcap.stat().st_size} bytes, the run wrote {size} "
                f"(summary.json file_sizes)")
    if isinstance(digest, str):
        h = hashlib.sha256()
        with mcap.open("rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
        if h.hexdigest() != digest:
            return f"{MCAP} changed since the run wrote it (sha256 differs from summary.json)"
    return ""


def _blocks(layout: dict) -> int | None:
    blocks = layout.get("blocks")
    if isinstance(blocks, list) and blocks:
        return len(blocks)
    return _count(_obj(layout.get("generator")).get("count"))


def _extra_knowledge(config: dict) -> int:
    """Knowledge files beyond the shipped ones (learned skills, typically)."""
    files = _obj(config.get("knowledge")).get("files")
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
    c = _obj(s.get("config"))
    layout = _obj(c.get("layout"))
    goal = s.get("goal") or c.get("goal")
    key = None
    faults = _faults(c.get("faults"))
    if c:
        basis = [layout, goal, _obj(c.get("sim")).get("kind"), c.get("tolerance")]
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
        "end": _end(s), **{k: _count(s.get(k)) for k in COUNTS},
        "extra_knowledge": _extra_knowledge(c), "sim_time": s.get("sim_time"),
        "wall_time": _obj(s.get("wall_clock")).get("total_s"),
        "failure_reason": s.get("failure_reason"), "faults": faults, "layout_key": key,
    }


def load_run(run_dir: Path, name: str | None = None, mcap: Path | None = None) -> dict:
    """One row for the run in ``run_dir`` (or for the recording ``mcap`` alone)."""
    name = name if name is not None else str(run_dir)
    summary, s_problem = _read_summary(run_dir / SUMMARY) if mcap is None else (None, "")
    mcap = mcap if mcap is not None else run_dir / MCAP
    rec, m_problem = _read_mcap(mcap) if mcap.exists() else (None, "")
    problems = [p for p in (s_problem, m_problem) if p]
    if summary is not None and rec is not None and not m_problem:
        problems += [p for p in [_contradiction(summary, rec)] if p]
    if summary is not None and mcap.is_file():
        problems += [p for p in [_changed_since_written(summary, mcap)] if p]
    status = "broken" if problems else "ok"
    if summary is not None and (summary.get("complete") or rec is None) and not m_problem:
        return _row(name, summary, status, "; ".join(problems), "summary")
    salvaged, source = _from_mcap(rec) if rec is not None else ({}, "none")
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
