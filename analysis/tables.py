"""The analysis' tables, from the one-row-per-run frame of :mod:`analysis.runs` (pure: no I/O).

- :func:`moves_table`: per layout x solver, runs, broken, successes, success rate and the
  moves of the successful runs (long form, numbers);
- :func:`comparison`: the same as the layout x solver table a paper shows (rows layouts,
  columns solvers with human labels, cells such as ``3 (n=1)``, ``6.12 (n=50, 11 fail)``,
  ``fails (3/3)``), written by :func:`to_markdown`, :func:`to_latex` or as CSV;
- :func:`gaps`, :func:`gap_table`, :func:`gap_distribution`: moves above ``optimal``;
- :func:`ps_table`: problem-solving cycles per task without and with learned skills.
"""

from __future__ import annotations

from typing import Any

import pandas as pd

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

OPTIMAL = "optimal"
RANDOM = "random"
# Solver keys (``variant`` or ``variant-grounding``, as runs record them) in table order: the
# published solver and its grounded baselines first, then the paper's extension and the optimum.
SOLVER_ORDER = ["original", "original-name", "original-random", "extended", "optimal"]
LABELS = {
    "original": "original",
    "original-name": "original, grounded by name",
    "original-random": "original, grounded at random",
    "extended": "extended",
    "optimal": "optimal",
}
GROUNDING_WORDS = {"name": "by name", "random": "at random"}
CELL_NOTE = ("Cells: mean moves of the successful runs; n = runs; `k fail` = runs that ended "
             "without the letter; `fails (k/n)`: no run succeeded; broken runs (damaged or "
             "unfinished recordings) are counted, never used.")


def label(solver: Any) -> str:
    """The human label of a solver key: ``original-name`` -> ``original, grounded by name``."""
    key = str(solver)
    if key in LABELS:
        return LABELS[key]
    variant, _, grounding = key.partition("-")
    return f"{variant}, grounded {GROUNDING_WORDS.get(grounding, grounding)}" if grounding else key


def solver_rank(solver: Any) -> tuple[int, str]:
    rank = {s: i for i, s in enumerate(SOLVER_ORDER)}
    return rank.get(str(solver), len(rank)), str(solver)


def solvers_in_order(solvers) -> list[str]:
    return sorted({str(s) for s in solvers}, key=solver_rank)


def keys(df: pd.DataFrame) -> list[str]:
    """Group by layout and solver, and by fault condition when some run has faults."""
    has = "faults" in df.columns and (df["faults"].fillna("none") != "none").any()
    return ["layout", "faults", "solver"] if has else ["layout", "solver"]


def good(df: pd.DataFrame) -> pd.DataFrame:
    ok = df[df["status"] == "ok"].copy()
    ok["success"] = ok["success"].fillna(False).astype(bool)
    return ok


def order(table: pd.DataFrame) -> pd.DataFrame:
    """Shipped layouts by name, then random; solvers in SOLVER_ORDER, then by name."""
    t = table.assign(_l=[(x == RANDOM, str(x)) for x in table["layout"]],
                     _s=[solver_rank(x) for x in table["solver"]])
    return t.sort_values(["_l", "_s"]).drop(columns=["_l", "_s"]).reset_index(drop=True)


def moves_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per layout x solver: runs, broken, successes, success rate, moves of successful runs,
    and the layouts and block counts they cover."""
    if df.empty:
        return pd.DataFrame()
    d = df.assign(layout=df["layout"].fillna("?"), solver=df["solver"].fillna("?"))
    if "faults" in d.columns:
        d = d.assign(faults=d["faults"].fillna("none"))
    k = keys(d)
    t = d.groupby(k).agg(runs=("run", "size"),
                         broken=("status", lambda s: int((s != "ok").sum())),
                         layouts=("layout_key", "nunique"),
                         blocks_min=("blocks", "min"), blocks_max=("blocks", "max"))
    ok = good(d)
    t = t.join(ok.groupby(k).agg(successes=("success", "sum")))
    won = ok[ok["success"]]
    t = t.join(won.groupby(k)["moves"].agg(mean_moves="mean", min_moves="min",
                                           max_moves="max"))
    t["successes"] = t["successes"].fillna(0).astype(int)
    t["failures"] = t["runs"] - t["broken"] - t["successes"]
    t["success_rate"] = t["successes"] / t["runs"]
    t["mean_moves"] = t["mean_moves"].astype(float)
    cols = ["runs", "broken", "successes", "success_rate", "mean_moves", "min_moves",
            "max_moves", "failures", "layouts", "blocks_min", "blocks_max"]
    return order(t[cols].reset_index())


def moves_csv(moves: pd.DataFrame) -> pd.DataFrame:
    """The comparison's numbers, one row per layout x solver, with the solver's label."""
    if moves.empty:
        return moves
    k = [c for c in ("layout", "faults", "solver") if c in moves.columns]
    out = moves.assign(label=[label(s) for s in moves["solver"]])
    return out[[*k, "label", "runs", "successes", "failures", "broken", "mean_moves",
                "min_moves", "max_moves", "layouts", "blocks_min", "blocks_max"]]


def number(v: float) -> str:
    """``3`` for whole numbers, else two decimals."""
    return f"{v:.0f}" if float(v) == int(v) else f"{v:.2f}"


def cell(r: Any) -> str:
    """One layout x solver cell: ``3 (n=1)``, ``6.12 (n=50, 11 fail)``, ``fails (3/3)``."""
    n, fail, broken = int(r["runs"]), int(r["failures"]), int(r["broken"])
    extra = [f"{broken} broken"] if broken else []
    if int(r["successes"]) == 0:
        if fail == 0:
            return f"broken ({broken}/{n})"
        return f"fails ({fail}/{n}" + "".join(", " + e for e in extra) + ")"
    extra = ([f"{fail} fail"] if fail else []) + extra
    return f"{number(r['mean_moves'])} (n={n}" + "".join(", " + e for e in extra) + ")"


def layout_label(r: Any) -> str:
    """``partial_L (7 blocks)``; ``random (50 layouts, 7–12 blocks)``."""
    lo, hi, n = r["blocks_min"], r["blocks_max"], int(r["layouts"] or 0)
    if pd.isna(lo):
        return str(r["layout"])
    blocks = f"{int(lo)}" if lo == hi else f"{int(lo)}–{int(hi)}"
    what = f"{n} layouts, " if n > 1 else ""
    return f"{r['layout']} ({what}{blocks} blocks)"


def comparison(moves: pd.DataFrame) -> pd.DataFrame:
    """Rows: layouts (and fault conditions); columns: solvers by label; cells: :func:`cell`.
    A layout x solver pair that was not run is ``–``."""
    if moves.empty:
        return pd.DataFrame()
    rows = [c for c in ("layout", "faults") if c in moves.columns]
    solvers = solvers_in_order(moves["solver"])
    out = []
    for _, g in moves.groupby(rows, sort=False):
        first = g.iloc[0]
        runs = g.agg({"layouts": "max", "blocks_min": "min", "blocks_max": "max"})
        row = {"layout": layout_label({"layout": first["layout"], **runs})}
        if "faults" in rows:
            row["faults"] = first["faults"]
        by = {r["solver"]: cell(r) for _, r in g.iterrows()}
        row.update({label(s): by.get(s, "–") for s in solvers})
        out.append(row)
    return pd.DataFrame(out)


# -- gaps and problem solving ------------------------------------------------------------------
def gaps(df: pd.DataFrame) -> pd.DataFrame:
    """One row per (non-optimal run, optimal run) pair on the same layout, goal and sim, both
    succeeded: ``gap`` = moves - optimal moves."""
    ok = good(df)
    opt = ok[(ok["solver"] == OPTIMAL) & ok["success"]].groupby("layout_key")["moves"].min()
    other = ok[(ok["solver"] != OPTIMAL) & ok["layout_key"].isin(opt.index)].copy()
    cols = ["run", "layout", "blocks", "faults", "solver", "seed", "success", "moves",
            "optimal_moves", "gap", "layout_key"]
    if other.empty:
        return pd.DataFrame(columns=cols)
    other["optimal_moves"] = other["layout_key"].map(opt.to_dict()).astype("Int64")
    other["gap"] = (other["moves"] - other["optimal_moves"]).where(other["success"])
    return other[cols].reset_index(drop=True)


def gap_table(pairs: pd.DataFrame) -> pd.DataFrame:
    """Per layout x solver: layouts compared, failures (optimal succeeded), mean/max gap,
    how many runs matched optimal."""
    if pairs.empty:
        return pd.DataFrame()
    k = keys(pairs)
    t = pairs.groupby(k).agg(compared=("run", "size"),
                             failed=("success", lambda s: int((~s).sum())))
    won = pairs[pairs["success"]]
    t = t.join(won.groupby(k)["gap"].agg(
        mean_gap="mean", min_gap="min", max_gap="max",
        at_optimal=lambda s: int((s == 0).sum())))
    return order(t.reset_index())


def gap_distribution(pairs: pd.DataFrame) -> pd.DataFrame:
    """Over random layouts: for each solver, how many layouts had gap 0, 1, 2, ... (and failed)."""
    r = pairs[pairs["layout"] == RANDOM]
    if r.empty:
        return pd.DataFrame()
    val = r["gap"].map(lambda g: "failed" if pd.isna(g) else str(int(g)))
    t = pd.crosstab(r["solver"], val)
    cols = [str(c) for c in range(int(r["gap"].max()) + 1)] if r["gap"].notna().any() else []
    t = t.reindex(columns=cols + (["failed"] if "failed" in t.columns else []), fill_value=0)
    t = t.reindex(solvers_in_order(t.index))
    t.columns = [f"gap {c}" if c != "failed" else c for c in t.columns]
    return t.reset_index()


def _task(ok: pd.DataFrame) -> pd.Series:
    return (ok["letter"].astype(str) + " " + ok["layout"].astype(str) + "/"
            + ok["blocks"].astype("Int64").astype(str) + " s" + ok["seed"].astype(str))


def ps_table(df: pd.DataFrame) -> pd.DataFrame:
    """Problem-solving cycles per task (letter, layout, blocks, seed), without and with
    previously learned skills loaded (``extra_knowledge`` > 0): each run's value, in the
    runs' order (a learning sequence's step order), tasks in order of first appearance. No
    mean: a carried skill that does not apply (4) and one that does (0) are not 2."""
    ok = good(df)
    if ok.empty or not (ok["extra_knowledge"] > 0).any():
        return pd.DataFrame()
    ok = ok.assign(task=_task(ok), skills=ok["extra_knowledge"].map(
        lambda n: "with learned" if n else "without"))
    rows = []
    for task, g in ok.groupby("task", sort=False):
        row = {"task": task}
        for kind in ("without", "with learned"):
            v = g.loc[g["skills"] == kind, "problem_solving_cycles"]
            row[kind] = ", ".join(str(int(x)) for x in v if pd.notna(x)) or "–"
        rows.append(row)
    return pd.DataFrame(rows, columns=["task", "without", "with learned"])


# -- writers -------------------------------------------------------------------------------------
def _text(v: Any) -> str:
    if v is None or (not isinstance(v, str) and pd.isna(v)):
        return "–"
    if isinstance(v, float):
        return number(v)
    return str(v)


def to_markdown(t: pd.DataFrame) -> str:
    """A GitHub Markdown table (no tabulate dependency); floats with 2 decimals."""
    if t.empty:
        return "(none)\n"
    esc = lambda v: _text(v).replace("|", "\\|").replace("\n", " ")  # noqa: E731
    lines = ["| " + " | ".join(esc(c) for c in t.columns) + " |",
             "|" + "---|" * len(t.columns)]
    lines += ["| " + " | ".join(esc(v) for v in row) + " |" for row in t.itertuples(index=False)]
    return "\n".join(lines) + "\n"


_LATEX = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
          "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
          "^": r"\textasciicircum{}", "–": "--", "\n": " "}


def latex_escape(text: str) -> str:
    return "".join(_LATEX.get(ch, ch) for ch in text)


def to_latex(t: pd.DataFrame, caption: str = "") -> str:
    """A ``table`` with a ``tabular`` (booktabs rules), every cell escaped."""
    if t.empty:
        return "% (none)\n"
    row = lambda vals: " & ".join(latex_escape(_text(v)) for v in vals) + r" \\"  # noqa: E731
    lines = [r"\begin{table}[t]", r"\centering", r"\begin{tabular}{l" + "r" * (len(t.columns) - 1)
             + "}", r"\toprule", row(t.columns), r"\midrule"]
    lines += [row(r) for r in t.itertuples(index=False)]
    lines += [r"\bottomrule", r"\end{tabular}"]
    if caption:
        lines.append(r"\caption{" + latex_escape(caption) + "}")
    lines.append(r"\end{table}")
    return "\n".join(lines) + "\n"
