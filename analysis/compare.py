"""Compare runs: move counts per layout x solver, optimality gaps, problem-solving cycles.

    python analysis/compare.py recordings/                 # every run below this folder
    python analysis/compare.py recordings/sweeps/NAME      # one sweep
    python analysis/compare.py recordings/RUN/run.mcap     # one recording (e.g. a broken one)
    python analysis/compare.py DIR --out OUT               # outputs to OUT (default DIR/analysis)

Reads only what runs left behind (:mod:`analysis.runs`: ``summary.json``, ``run.mcap``
through ``experiments.mcapio``, a sweep's ``jobs.json``); never imports ``robot`` nor runs
anything. A broken run (damaged, contradictory or incomplete files: see ``analysis.runs``)
stays in the table (``status`` broken, ``problem`` says why) with what could be salvaged;
broken runs are counted (column ``broken``) but their moves and successes are not used.

Writes to OUT: ``runs.csv`` (one row per run), ``moves.md``/``moves.csv`` (per layout x
solver: runs, broken, successes, success rate, mean/min/max moves of the successful runs),
``gaps.md``/``gaps.csv`` (moves minus the ``optimal`` solver's on the same layout, goal and
sim), and the plots ``moves.png``, ``gap_random.png``, ``ps_cycles.png``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import pandas as pd

from analysis.runs import COLUMNS, MCAP, SUMMARY, load, load_run, typed  # noqa: F401

OPTIMAL = "optimal"
RANDOM = "random"
SOLVER_ORDER = ["extended", "optimal", "original-name", "original-random", "original"]


def _keys(df: pd.DataFrame) -> list[str]:
    """Group by layout and solver, and by fault condition when some run has faults."""
    has = "faults" in df.columns and (df["faults"].fillna("none") != "none").any()
    return ["layout", "faults", "solver"] if has else ["layout", "solver"]



# -- tables ------------------------------------------------------------------------------------
def _good(df: pd.DataFrame) -> pd.DataFrame:
    ok = df[df["status"] == "ok"].copy()
    ok["success"] = ok["success"].fillna(False).astype(bool)
    return ok


def _order(table: pd.DataFrame) -> pd.DataFrame:
    """Shipped layouts by name, then random; solvers in SOLVER_ORDER, then by name."""
    rank = {s: i for i, s in enumerate(SOLVER_ORDER)}
    t = table.assign(_l=[(x == RANDOM, str(x)) for x in table["layout"]],
                     _s=[(rank.get(x, len(rank)), str(x)) for x in table["solver"]])
    return t.sort_values(["_l", "_s"]).drop(columns=["_l", "_s"]).reset_index(drop=True)


def moves_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per layout x solver: runs, broken, successes, success rate, moves of successful runs."""
    if df.empty:
        return pd.DataFrame()
    d = df.assign(layout=df["layout"].fillna("?"), solver=df["solver"].fillna("?"))
    if "faults" in d.columns:
        d = d.assign(faults=d["faults"].fillna("none"))
    keys = _keys(d)
    t = d.groupby(keys).agg(runs=("run", "size"),
                            broken=("status", lambda s: int((s != "ok").sum())))
    ok = _good(d)
    t = t.join(ok.groupby(keys).agg(successes=("success", "sum")))
    won = ok[ok["success"]]
    t = t.join(won.groupby(keys)["moves"].agg(mean_moves="mean", min_moves="min",
                                              max_moves="max"))
    t["successes"] = t["successes"].fillna(0).astype(int)
    t["success_rate"] = t["successes"] / t["runs"]
    cols = ["runs", "broken", "successes", "success_rate", "mean_moves", "min_moves", "max_moves"]
    return _order(t[cols].reset_index())


def gaps(df: pd.DataFrame) -> pd.DataFrame:
    """One row per (non-optimal run, optimal run) pair on the same layout, goal and sim, both
    succeeded: ``gap`` = moves - optimal moves."""
    ok = _good(df)
    opt = ok[(ok["solver"] == OPTIMAL) & ok["success"]].groupby("layout_key")["moves"].min()
    other = ok[(ok["solver"] != OPTIMAL) & ok["layout_key"].isin(opt.index)].copy()
    cols = ["run", "layout", "blocks", "faults", "solver", "seed", "success", "moves",
            "optimal_moves", "gap"]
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
    keys = _keys(pairs)
    g = pairs.groupby(keys)
    t = g.agg(compared=("run", "size"), failed=("success", lambda s: int((~s).sum())))
    won = pairs[pairs["success"]]
    t = t.join(won.groupby(keys)["gap"].agg(
        mean_gap="mean", min_gap="min", max_gap="max",
        at_optimal=lambda s: int((s == 0).sum())))
    return _order(t.reset_index())


def gap_distribution(pairs: pd.DataFrame) -> pd.DataFrame:
    """Over random layouts: for each solver, how many layouts had gap 0, 1, 2, ... (and failed)."""
    r = pairs[pairs["layout"] == RANDOM]
    if r.empty:
        return pd.DataFrame()
    val = r["gap"].map(lambda g: "failed" if pd.isna(g) else str(int(g)))
    t = pd.crosstab(r["solver"], val)
    cols = sorted([c for c in t.columns if c != "failed"], key=int) + (
        ["failed"] if "failed" in t.columns else [])
    t = t[cols]
    t.columns = [f"gap {c}" if c != "failed" else c for c in cols]
    return t.reset_index()


def ps_table(df: pd.DataFrame) -> pd.DataFrame:
    """Problem-solving cycles per task (layout, goal, sim), with and without previously learned
    skills loaded (``extra_knowledge`` > 0): mean over the ok runs of each kind."""
    ok = _good(df)
    if ok.empty or not (ok["extra_knowledge"] > 0).any():
        return pd.DataFrame()
    ok["task"] = ok["letter"].astype(str) + " " + ok["layout"].astype(str) + "/" + \
        ok["blocks"].astype("Int64").astype(str) + " s" + ok["seed"].astype(str)
    ok["skills"] = ok["extra_knowledge"].map(lambda n: "with learned" if n else "without")
    t = ok.pivot_table(index="task", columns="skills", values="problem_solving_cycles",
                       aggfunc="mean")
    return t[[c for c in ("without", "with learned") if c in t.columns]].reset_index()


def to_markdown(t: pd.DataFrame) -> str:
    """A GitHub Markdown table (no tabulate dependency); floats with 2 decimals."""
    if t.empty:
        return "(none)\n"

    def cell(v: Any) -> str:
        if v is None or (not isinstance(v, str) and pd.isna(v)):
            return "–"
        if isinstance(v, float):
            return f"{v:.0f}" if v == int(v) else f"{v:.2f}"
        return str(v).replace("|", "\\|")

    lines = ["| " + " | ".join(map(str, t.columns)) + " |",
             "|" + "---|" * len(t.columns)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in t.itertuples(index=False)]
    return "\n".join(lines) + "\n"


# -- plots -------------------------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_moves(table: pd.DataFrame, out: Path) -> Path | None:
    if table.empty or table["mean_moves"].isna().all():
        return None
    plt = _plt()
    wide = table.pivot(index="layout", columns="solver", values="mean_moves")
    lo = wide - table.pivot(index="layout", columns="solver", values="min_moves")
    hi = table.pivot(index="layout", columns="solver", values="max_moves") - wide
    cols = [s for s in SOLVER_ORDER if s in wide.columns] + [
        s for s in wide.columns if s not in SOLVER_ORDER]
    wide, lo, hi = wide[cols], lo[cols], hi[cols]
    err = [[lo[c].fillna(0).values, hi[c].fillna(0).values] for c in cols]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    wide.plot.bar(ax=ax, rot=0, yerr=err, capsize=3)
    bar_sets = [b for b in ax.containers if hasattr(b, "datavalues")]
    for c, bars in zip(cols, bar_sets, strict=False):
        labels = ["fail" if pd.isna(v) else f"{v:.3g}" for v in wide[c].values]
        ax.bar_label(bars, labels=labels, fontsize=7, rotation=90 if len(wide) > 6 else 0)
    ax.set_ylabel("moves (successful runs; bar = mean, whiskers = min..max)")
    ax.set_title('Moves per solver per layout ("fail": no successful run)')
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def plot_gaps(pairs: pd.DataFrame, out: Path) -> Path | None:
    r = pairs[(pairs["layout"] == RANDOM) & pairs["success"]]
    if r.empty:
        return None
    plt = _plt()
    solvers = [s for s in SOLVER_ORDER if s in set(r["solver"])] + sorted(
        set(r["solver"]) - set(SOLVER_ORDER))
    top = int(r["gap"].max())
    bins = [b - 0.5 for b in range(top + 2)]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.hist([r.loc[r["solver"] == s, "gap"].astype(float) for s in solvers], bins=bins,
            label=solvers)
    ax.set_xticks(range(top + 1))
    ax.set_xlabel("moves above optimal (successful runs)")
    ax.set_ylabel("random layouts")
    n = r["run"].nunique()
    ax.set_title(f"Optimality gap over random layouts ({n} successful runs)")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def plot_ps(table: pd.DataFrame, out: Path) -> Path | None:
    if table.empty:
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(max(6, 0.9 * len(table) + 2), 4))
    table.set_index("task").plot.bar(ax=ax, rot=30)
    ax.set_ylabel("problem-solving cycles (mean)")
    ax.set_title("Problem solving with and without previously learned skills")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


# -- the whole analysis --------------------------------------------------------------------------
def analyse(df: pd.DataFrame, out: Path) -> dict[str, Any]:
    """Write every table and plot into ``out``; returns the tables and the files written."""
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
    pairs.to_csv(out / "gap_pairs.csv", index=False)
    plots = {}
    for name, fn, t in (("moves", plot_moves, moves), ("gap_random", plot_gaps, pairs),
                        ("ps_cycles", plot_ps, ps)):
        (out / f"{name}.png").unlink(missing_ok=True)  # no stale plot when there is no data
        p = fn(t, out / f"{name}.png")
        plots[name] = p
        files += [p] if p else []
    return {"moves": moves, "gaps": gtab, "gap_random": dist, "ps_cycles": ps,
            "pairs": pairs, "plots": plots, "files": files}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Compare runs: moves, optimality gaps, problem "
                                 "solving (reads recordings only).")
    ap.add_argument("root", type=Path, help="a recordings folder, a sweep folder or a run.mcap")
    ap.add_argument("--out", type=Path, default=None,
                    help="output folder (default: ROOT/analysis, or beside a run.mcap)")
    args = ap.parse_args(argv)
    try:
        return _main(args)
    except OSError as exc:  # an output folder that cannot be written, a vanishing file
        print(f"error: {exc.filename or args.root}: {exc.strerror or exc}", file=sys.stderr)
        return 1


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
    with pd.option_context("display.width", 200, "display.max_columns", 30,
                           "display.max_colwidth", 40):
        cols = ["run", "status", "layout", "blocks", "solver", "seed", "success", "moves",
                "cycles", "problem_solving_cycles", "learned_skill_count"]
        print(df[cols].to_string(index=False))
        if root.is_file():
            if not broken.empty:
                print(f"error: {root}: {broken.iloc[0]['problem']}; salvaged above "
                      f"(from {broken.iloc[0]['source']})", file=sys.stderr)
                return 1
            return 0
        res = analyse(df, args.out or root / "analysis")
        print("\nmoves per layout x solver:\n" + res["moves"].to_string(index=False))
        if not res["gaps"].empty:
            print("\ngap to optimal:\n" + res["gaps"].to_string(index=False))
        if not res["gap_random"].empty:
            print("\ngap distribution, random layouts:\n" + res["gap_random"].to_string(index=False))
    print(f"\n{len(df)} runs, {len(broken)} broken; wrote {len(res['files'])} files to "
          f"{args.out or root / 'analysis'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
