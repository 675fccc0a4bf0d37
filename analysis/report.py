"""The standard report's analysis: tables, figures and ``report.md`` of a report folder, read
from its recordings (nothing is run here; ``experiments/report.py`` runs the sweep and the
learning experiment, then calls :func:`analyse`).

    python analysis/report.py recordings/report      # analyse the folder again
    python analysis/report.py DIR --results docs/results.md --readme README.md

The folder: ``runs/`` (the sweep's recordings), ``learning/`` (the learning runs and
``sequence.json``) and ``config.json`` (what was run: the command, the overrides, each job's
overrides, the run times; written by ``experiments/report.py``). Output into the folder:
``report.md`` (what was run: commit, versions, config; the tables; the figures), the tables as
Markdown and CSV (the layout x solver table also as LaTeX), the figures as PDF and PNG
(:mod:`analysis.figures`). ``--results FILE`` also writes the results alone (command, commit,
the tables) to FILE, and ``--readme FILE`` puts them between FILE's ``<!-- results -->`` and
``<!-- /results -->`` lines.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from analysis import compare, learning, writeup

CONFIG = "config.json"


class ReportError(Exception):
    """A report folder that cannot be analysed (one line, no traceback)."""


@dataclass(frozen=True)
class Analysis:
    """The report's tables and where ``report.md`` was written."""

    res: dict  # compare.analyse's tables, plus ps_cycles of the learning runs
    runs: pd.DataFrame  # one row per sweep run
    learning: pd.DataFrame  # one row per learning task
    report: Path


def read_config(out: Path) -> dict:
    """``config.json`` of a report folder (what was run), checked for the keys used here."""
    path = out / CONFIG
    try:
        run = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise ReportError(f"{path}: cannot read what was run ({exc})") from None
    need = {"argv": list, "base_overrides": list, "jobs": list, "elapsed": dict,
            "shipped_layouts": list, "solvers": list}
    bad = [k for k, t in need.items() if not isinstance(run.get(k) if isinstance(run, dict)
                                                            else None, t)]
    if bad:
        raise ReportError(f"{path}: expected a JSON object with {', '.join(bad)} "
                          "(written by experiments/report.py)")
    return run


def analyse(out: Path) -> Analysis:
    """Every table and figure of the report folder ``out`` and its ``report.md``."""
    run = read_config(out)
    seq = out / "learning" / learning.SEQUENCE
    t0 = time.perf_counter()
    df = compare.load(out / "runs")
    if isinstance(run.get("run_ids"), list):  # only this sweep's runs: not those of an
        df = df[df["run"].isin(run["run_ids"])]  # older config left in the same folder
    res = compare.analyse(df, out)
    ps = compare.ps_table(compare.load(out / "learning"))
    res["ps_cycles"] = ps
    ps.to_csv(out / "ps_cycles.csv", index=False)
    (out / "ps_cycles.md").write_text(compare.to_markdown(ps))
    try:
        lt = learning.learning_table(seq)
    except ValueError as exc:
        raise ReportError(str(exc)) from None
    lt.to_csv(out / "learning.csv", index=False)
    (out / "learning.md").write_text(compare.to_markdown(lt))
    learning.plot_learning(lt, out / "learning")
    elapsed = {**run["elapsed"], "analysis": time.perf_counter() - t0}
    report = writeup.write_report(out, run, res, df, lt, elapsed)
    return Analysis(res, df, lt, report)


def publish(a: Analysis, run: dict, results: Path | None, readme: Path | None) -> None:
    """The results into ``results`` and ``readme`` (:func:`analysis.writeup.publish`)."""
    try:
        writeup.publish(results, readme, run.get("command", []), a.res, a.learning)
    except (OSError, writeup.PublishError) as exc:
        raise ReportError(str(exc)) from None


def print_summary(a: Analysis) -> None:
    """The main tables on stdout."""
    print(compare.table_text(a.res["moves"]))
    print(compare.to_markdown(a.res["gaps"]))
    print(compare.to_markdown(a.learning))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python analysis/report.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", type=Path, help="the report folder (runs/, learning/, config.json)")
    ap.add_argument("--results", type=Path, default=None,
                    help="also write the results (command, commit, tables) to this file")
    ap.add_argument("--readme", type=Path, default=None,
                    help="put the results table between this file's <!-- results --> and "
                    "<!-- /results --> lines")
    args = ap.parse_args(argv)
    out = args.out.resolve()
    try:
        a = analyse(out)
        publish(a, read_config(out), args.results, args.readme)
    except ReportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print_summary(a)
    print(f"report: {a.report} ({len(a.runs)} runs, {int((a.runs['status'] != 'ok').sum())} "
          "broken)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
