"""Before/after: each section's figures against a baseline ``benchmark.json`` (the previous
run or commit), and the ratios a section measured in the same run with an old code path."""

from __future__ import annotations

import json
from pathlib import Path

from experiments.bench import common as cm
from experiments.bench.registry import SECTIONS

MAX_BASELINE_BYTES = 50 << 20  # a benchmark.json is ~100 KB; larger is not one


def load_baseline(path: Path | None) -> tuple[dict | None, str | None]:
    """(data, None) from a benchmark.json, or (None, why not). A missing default is no error."""
    if path is None:
        return None, "no baseline"
    try:
        if path.stat().st_size > MAX_BASELINE_BYTES:
            return None, f"{path}: larger than {MAX_BASELINE_BYTES >> 20} MB, not a benchmark.json"
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        return None, f"{path}: not readable as JSON ({exc})"
    if not isinstance(data, dict) or not isinstance(data.get("sections"), dict):
        return None, f"{path}: no 'sections' object, not a benchmark.json"
    return data, None


def figures(name: str, sec: dict) -> dict[str, float]:
    """A section's before/after figures; {} if it has none or its data is not of this code's
    shape (a baseline from an older layout of the JSON)."""
    fn = SECTIONS[name].part("_figures") if name in SECTIONS else None
    if fn is None or not isinstance(sec, dict) or "error" in sec:
        return {}
    try:
        out = fn(sec)
    except (KeyError, TypeError, ValueError, IndexError, ZeroDivisionError):
        return {}
    return {k: float(v) for k, v in out.items() if isinstance(v, int | float)}


def _ratio(before: float | None, after: float | None) -> str:
    if before is None or after is None or before == 0:
        return "-"
    return f"x{after / before:.2f}"


def rows(sections: dict, baseline: dict | None) -> list[tuple[str, str, str, str]]:
    """(figure, before, after, after/before) for every figure of ``sections``; before from
    ``baseline`` (or ``-``), then the same-run rows (before = the old code path)."""
    old = (baseline or {}).get("sections", {})
    out = []
    for name, sec in sections.items():
        before = figures(name, old.get(name, {}))
        for fig, value in figures(name, sec).items():
            b = before.get(fig)
            out.append((fig, cm.g3(b) if b is not None else "-", cm.g3(value), _ratio(b, value)))
        for r in sec.get("same_run", []) if isinstance(sec, dict) else []:
            out.append((f"{r['figure']} (same run; before = {r['old_label']})", cm.g3(r["old"]),
                        cm.g3(r["new"]), _ratio(r["old"], r["new"])))
    return out


def report(sections: dict, baseline: dict | None, source: str) -> tuple[str, dict]:
    """The before/after table as markdown, and its JSON record."""
    table = rows(sections, baseline)
    commit = ((baseline or {}).get("machine") or {}).get("git_commit") or "?"
    title = (f"before = {source} (commit {commit[:10]}, {baseline.get('started_utc', '?')})"
             if baseline else f"before: {source}")
    text = title + "\n\n" + cm.markdown(table, ("figure", "before", "after", "after/before"))
    return text, {"baseline": source, "baseline_commit": commit if baseline else None,
                  "rows": [dict(zip(("figure", "before", "after", "ratio"), r, strict=True))
                           for r in table]}
