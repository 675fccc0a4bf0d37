"""The learning experiment's table and plot, read from its runs (nothing is run here).

``experiments/standard_sweep.py`` runs a sequence of tasks twice: *fresh* (each task with the shipped
knowledge only) and *carry* (each task with every skill learned earlier in the sequence), and
writes ``sequence.json``: one entry per task with its overrides and the two run folders.
This module reads that file and the runs' summaries (through :func:`runs.load_run`, so a
broken run shows as broken) into one row per task.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from . import figures, runs

SEQUENCE = "sequence.json"
MODES = ("fresh", "carry")


def load_sequence(path: Path) -> list[dict]:
    try:
        seq = json.loads(Path(path).read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: cannot read the learning sequence ({exc})") from None
    if not isinstance(seq, list) or not all(isinstance(t, dict) and "task" in t for t in seq):
        raise ValueError(f"{path}: expected a JSON list of tasks with 'task', 'fresh', 'carry'")
    return seq


def learning_table(path: Path) -> pd.DataFrame:
    """Per task (in sequence order): problem-solving cycles, moves and success, fresh vs carry."""
    base = Path(path).parent
    rows = []
    for i, t in enumerate(load_sequence(path)):
        row = {"step": i + 1, "task": t["task"]}
        for mode in MODES:
            r = runs.load_run(base / t[mode], t[mode])
            ok = r["status"] == "ok"
            row[f"ps_{mode}"] = r["problem_solving_cycles"] if ok else None
            row[f"moves_{mode}"] = r["moves"] if ok else None
            row[f"success_{mode}"] = r["success"] if ok else None
            row[f"status_{mode}"] = r["status"]
        row["skills_carried"] = t.get("skills_carried", 0)
        rows.append(row)
    return pd.DataFrame(rows)


def plot_learning(table: pd.DataFrame, stem: Path) -> list[Path]:
    """``learning.pdf`` and ``learning.png`` (:func:`analysis.figures.plot_learning`)."""
    return figures.plot_learning(table, Path(stem).with_suffix(""))
