"""The checks of what a run left behind, and the salvage of a broken run (for
:mod:`analysis.runs`): a ``summary.json`` of the right shape, a ``run.mcap`` undamaged and
agreeing with its config and with the summary, and what a damaged recording still says (its
``icarus.result``, else its readable ``/icarus/cycle`` records). Reads only.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

from experiments.mcapio import read

SUMMARY, MCAP = "summary.json", "run.mcap"
REQUIRED = ("layout", "solver", "goal", "seed", "success", "moves", "cycles",
            "problem_solving_cycles", "complete")
MAX_COUNT = 10**9  # a move or cycle count above this is damage, not a result
MAX_SUMMARY = 1 << 26  # [byte] a summary.json larger than this is not read
COUNTS = ("moves", "cycles", "problem_solving_cycles", "learned_skill_count")
# Summary fields and what they must be (None allowed for the optional ones).
TYPES = {"layout": str, "solver": str, "goal": str, "sim": str, "seed": int, "success": bool,
         "complete": bool, "config": dict, "wall_clock": dict, "failure_reason": str,
         "end": str, "config_hash": str}
COMPARED = ("moves", "cycles", "success", "complete", "problem_solving_cycles")
# A cycle record's problem_solving flag is the agent's count from this schema version on
# (icarus.record.CycleRecord); older recordings' flags mean something else: not counted.
PROBLEM_SOLVING_SINCE = 4


def obj(x: Any) -> dict:
    return x if isinstance(x, dict) else {}


def count(v: Any) -> int | None:
    return v if isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= MAX_COUNT else None


def shape_problem(s: dict) -> str:
    """What is wrong with the summary's fields (``""`` if nothing)."""
    for k in COUNTS:
        if k in s and s[k] is not None and count(s[k]) is None:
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


def read_summary(path: Path) -> tuple[dict | None, str]:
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
    shape = shape_problem(s)
    if shape:
        return None, f"{path.name} damaged: {shape}"
    if not s.get("complete"):
        return s, f"run incomplete ({s.get('failure_reason') or 'complete: false'})"
    return s, ""


def result_metadata(rec: Any) -> tuple[dict | None, str]:
    """The MCAP's ``icarus.result`` decoded, and what is wrong with it."""
    raw = rec.metadata.get("icarus.result")
    if raw is None:
        return None, ""
    try:
        out = {k: json.loads(v) for k, v in raw.items()}
    except (ValueError, RecursionError):
        return None, "icarus.result metadata damaged (not JSON)"
    shape = shape_problem(out)
    return (None, f"icarus.result metadata damaged: {shape}") if shape else (out, "")


def read_mcap(path: Path) -> tuple[Any, str]:
    """(recording or None, problem). Damage keeps what was read before it."""
    try:
        rec = read(path)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is reported, not raised
        return None, f"{path.name} corrupt, unreadable ({type(exc).__name__}: {exc})"
    n = len(rec.topic("/icarus/cycle"))
    if rec.truncated:
        return rec, f"{path.name} truncated or corrupt ({rec.error}; {n} cycles readable)"
    _, bad = result_metadata(rec)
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
    for key, value in (("seed", c.get("seed")), ("sim", obj(c.get("sim")).get("kind")),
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


def from_mcap(rec: Any) -> tuple[dict, str]:
    """Salvage a summary-like dict from a recording: its result metadata, else its cycles."""
    out: dict[str, Any] = {}
    try:
        out["config"] = rec.config()
    except Exception:  # noqa: BLE001 - no (usable) config metadata: salvage without it
        pass
    result, _ = result_metadata(rec)
    if result:
        out.update(result)
        return out, "mcap-result"
    cycles = _cycle_records(rec)
    if not cycles and "config" not in out:
        return out, "none"
    c = obj(out.get("config"))
    last = cycles[-1] if cycles else {}
    s = obj(c.get("solver"))
    grounding = s.get("grounding", "none")
    out.update({
        "layout": obj(c.get("layout")).get("name"),
        "solver": (s.get("variant") if grounding == "none" else
                   f"{s.get('variant')}-{grounding}") if s else None,
        "sim": obj(c.get("sim")).get("kind"), "goal": c.get("goal"), "seed": c.get("seed"),
        "cycles": len(cycles), "moves": count(last.get("moves")),
        "problem_solving_cycles": sum(bool(r.get("problem_solving")) for r in cycles)
        if _version(rec) >= PROBLEM_SOLVING_SINCE else None,
        "success": bool(last.get("success")), "sim_time": last.get("sim_time"),
        "failure_reason": last.get("failure_reason"),
    })
    return out, "mcap-cycles"


def contradiction(summary: dict, rec: Any) -> str:
    """Where a summary and its recording disagree (``""`` if they do not)."""
    run = rec.metadata.get("icarus.run", {})
    if summary.get("config_hash") and run.get("config_hash") and \
            summary["config_hash"] != run["config_hash"]:
        return (f"summary.json contradicts run.mcap: config_hash {summary['config_hash'][:12]} "
                f"vs {run['config_hash'][:12]}")
    result, _ = result_metadata(rec)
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


def changed_since_written(summary: dict, mcap: Path) -> str:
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
