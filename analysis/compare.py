"""Compare runs: the layout x solver table, optimality gaps, problem-solving cycles, figures.

    python analysis/compare.py recordings/sweeps/NAME      # the table, as Markdown
    python analysis/compare.py DIR --latex                 # ... as a LaTeX table
    python analysis/compare.py DIR --csv                   # ... its numbers as CSV
    python analysis/compare.py DIR --runs                  # ... and one line per run before it
    python analysis/compare.py recordings/RUN/run.mcap     # one recording (e.g. a broken one)
    python analysis/compare.py DIR --out OUT               # files to OUT (default DIR/analysis)

Reads only what runs left behind (:mod:`analysis.runs`: ``summary.json``, ``run.mcap``
through ``experiments.mcapio``, a sweep's ``jobs.json``); never imports ``robot`` nor runs
anything. A broken run (damaged, contradictory or incomplete files: see ``analysis.runs``)
is counted (``broken``) but its moves and successes are not used.

Stdout: the table only (rows layouts, columns solvers, :data:`tables.CELL_NOTE`); warnings
and the files written go to stderr. Writes to OUT: ``runs.csv`` (one row per run),
``comparison.{md,tex,csv}`` (the table), ``moves.{md,csv}`` (per layout x solver, long form),
``gaps.{md,csv}`` (moves minus ``optimal``'s on the same layout, goal and sim),
``gap_random.{md,csv}``, ``gap_pairs.csv``, ``ps_cycles.{md,csv}``, and the figures
``moves`` and ``gap_random`` as PDF and PNG (:mod:`analysis.figures`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import pandas as pd

from analysis import figures, tables
from analysis.runs import COLUMNS, MCAP, SUMMARY, load, load_run, typed  # noqa: F401
from analysis.tables import (  # noqa: F401
    OPTIMAL,
    RANDOM,
    SOLVER_ORDER,
    comparison,
    gap_distribution,
    gap_table,
    gaps,
    label,
    moves_csv,
    moves_table,
    ps_table,
    to_latex,
    to_markdown,
)

_order = tables.order
FORMATS = ("markdown", "latex", "csv")


def table_text(moves: pd.DataFrame, fmt: str = "markdown") -> str:
    """The layout x solver table as the command prints it."""
    if fmt == "csv":
        return moves_csv(moves).to_csv(index=False)
    wide = comparison(moves)
    if fmt == "latex":
        return to_latex(wide, "Moves per layout and solver. " + tables.CELL_NOTE.replace("`", ""))
    return to_markdown(wide) + "\n" + tables.CELL_NOTE + "\n"


def comparison_of(root: Path, fmt: str = "markdown") -> str:
    """The table for every run below ``root`` (e.g. for a sweep's end)."""
    return table_text(moves_table(load(Path(root))), fmt)


# -- the whole analysis --------------------------------------------------------------------------
def analyse(df: pd.DataFrame, out: Path) -> dict[str, Any]:
    """Write every table and figure into ``out``; returns the tables and the files written."""
    out.mkdir(parents=True, exist_ok=True)
    moves = moves_table(df)
    pairs = gaps(df)
    gtab, dist, ps = gap_table(pairs), gap_distribution(pairs), ps_table(df)
    df.to_csv(out / "runs.csv", index=False)
    files = [out / "runs.csv"]
    for name, t in (("moves", moves), ("gaps", gtab), ("gap_random", dist), ("ps_cycles", ps)):
        t.to_csv(out / f"{name}.csv", index=False)
        (out / f"{name}.md").write_text(to_markdown(t))
        files += [out / f"{name}.csv", out / f"{name}.md"]
    for fmt, ext in (("markdown", "md"), ("latex", "tex"), ("csv", "csv")):
        (out / f"comparison.{ext}").write_text(table_text(moves, fmt))
        files.append(out / f"comparison.{ext}")
    pairs.to_csv(out / "gap_pairs.csv", index=False)
    files.append(out / "gap_pairs.csv")
    figures.remove(out / "ps_cycles")  # no longer drawn: the learning figure shows each step
    plots = {"moves": figures.plot_moves(moves, out / "moves"),
             "gap_random": figures.plot_gaps(pairs, out / "gap_random")}
    files += [p for ps_ in plots.values() for p in ps_]
    return {"moves": moves, "comparison": comparison(moves), "gaps": gtab, "gap_random": dist,
            "ps_cycles": ps, "pairs": pairs, "plots": plots, "files": files}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Compare runs: the layout x solver table, "
                                 "optimality gaps, figures (reads recordings only).")
    ap.add_argument("root", type=Path, help="a recordings folder, a sweep folder or a run.mcap")
    ap.add_argument("--out", type=Path, default=None,
                    help="output folder (default: ROOT/analysis, or beside a run.mcap)")
    fmt = ap.add_mutually_exclusive_group()
    fmt.add_argument("--latex", dest="fmt", action="store_const", const="latex",
                     help="print the table as LaTeX (booktabs)")
    fmt.add_argument("--csv", dest="fmt", action="store_const", const="csv",
                     help="print the table's numbers as CSV")
    ap.add_argument("--runs", action="store_true", help="print one line per run first")
    args = ap.parse_args(argv)
    try:
        return _main(args)
    except OSError as exc:  # an output folder that cannot be written, a vanishing file
        print(f"error: {exc.filename or args.root}: {exc.strerror or exc}", file=sys.stderr)
        return 1


RUN_COLUMNS = ["run", "status", "layout", "blocks", "solver", "seed", "success", "moves",
               "cycles", "problem_solving_cycles", "learned_skill_count"]


def _runs_text(df: pd.DataFrame) -> str:
    with pd.option_context("display.width", 200, "display.max_columns", 30,
                           "display.max_colwidth", 40):
        return df[RUN_COLUMNS].astype(object).where(df[RUN_COLUMNS].notna(), "–").to_string(
            index=False)


def _main(args: argparse.Namespace) -> int:
    root: Path = args.root
    if not root.exists():
        print(f"error: {root}: no such file or folder", file=sys.stderr)
        return 1
    df = load(root)
    if df.empty:
        print(f"error: {root}: no summary.json nor run.mcap below it", file=sys.stderr)
        return 1
    broken = df[df["status"] != "ok"]
    for r in broken.itertuples():
        print(f"warning: {root / r.run if root.is_dir() else r.run}: broken run: {r.problem}"
              f" (salvaged from: {r.source})", file=sys.stderr)
    if root.is_file():
        print(_runs_text(df))
        if not broken.empty:
            print(f"error: {root}: {broken.iloc[0]['problem']}; salvaged above "
                  f"(from {broken.iloc[0]['source']})", file=sys.stderr)
            return 1
        return 0
    out = args.out or root / "analysis"
    res = analyse(df, out)
    if args.runs:
        print(_runs_text(df) + "\n")
    text = table_text(res["moves"], args.fmt or "markdown")
    print(text if text.endswith("\n") else text + "\n", end="", flush=True)
    print(f"{len(df)} runs, {len(broken)} broken; wrote {len(res['files'])} files to {out}",
          file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
