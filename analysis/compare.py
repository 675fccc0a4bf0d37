"""Compare runs: move counts per layout x solver, optimality gaps, problem-solving cycles.

    python analysis/compare.py recordings/                 # every run below this folder
    python analysis/compare.py recordings/sweeps/NAME      # one sweep
    python analysis/compare.py recordings/RUN/run.mcap     # one recording (e.g. a broken one)
    python analysis/compare.py DIR --out OUT               # outputs to OUT (default DIR/analysis)

Reads only what runs left behind (``summary.json``, ``run.mcap`` through
``experiments.mcapio``, a sweep's ``jobs.json``); never imports ``robot`` nor runs anything.

A run is *broken* when its ``summary.json`` is missing, unparseable or incomplete, or its
``run.mcap`` is truncated or corrupt. A broken run stays in the table (``status`` broken,
``problem`` says why) with what could be salvaged: the summary if it parsed, else the MCAP's
``icarus.result`` metadata, else its readable ``/icarus/cycle`` messages. Broken runs are counted
(column ``broken``) but their moves and successes are not used.

Writes to OUT: ``runs.csv`` (one row per run), ``moves.md``/``moves.csv`` (per layout x
solver: runs, broken, successes, success rate, mean/min/max moves of the successful runs),
``gaps.md``/``gaps.csv`` (moves minus the ``optimal`` solver's on the same layout, goal and
sim), and the plots ``moves.png``, ``gap_random.png``, ``ps_cycles.png``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import pandas as pd  # noqa: E402

SUMMARY, MCAP, JOBS = "summary.json", "run.mcap", "jobs.json"
# Summary fields a run must have for its numbers to be used.
REQUIRED = ("layout", "solver", "goal", "seed", "success", "moves", "cycles",
            "problem_solving_cycles", "complete")
COLUMNS = ["run", "status", "problem", "source", "layout", "blocks", "solver", "goal", "letter",
           "sim", "seed", "success", "end", "moves", "cycles", "problem_solving_cycles",
           "learned_skill_count", "extra_knowledge", "sim_time", "wall_time", "failure_reason",
           "faults", "layout_key"]
OPTIMAL = "optimal"
RANDOM = "random"
SOLVER_ORDER = ["extended", "optimal", "original-name", "original-random", "original"]


# -- loading -----------------------------------------------------------------------------------
def _read_summary(path: Path) -> tuple[dict | None, str]:
    """(summary, problem): the summary if usable for its values, and what is wrong if anything."""
    if not path.is_file():
        return None, f"{path.name} missing"
    try:
        s = json.loads(path.read_text(encoding="utf-8"))
    except ValueError as exc:
        return None, f"{path.name} unparseable ({exc})"
    except OSError as exc:
        return None, f"{path.name} unreadable ({exc.strerror})"
    if not isinstance(s, dict):
        return None, f"{path.name}: expected a JSON object, got {type(s).__name__}"
    missing = [k for k in REQUIRED if k not in s]
    if missing:
        return None, f"{path.name} incomplete: no {', '.join(missing)}"
    if not s.get("complete"):
        return s, f"run incomplete ({s.get('failure_reason') or 'complete: false'})"
    return s, ""


def _read_mcap(path: Path) -> tuple[Any, str]:
    """(recording or None, problem). Truncation keeps what was read before the cut."""
    from experiments.mcapio import read

    try:
        rec = read(path)
    except Exception as exc:  # noqa: BLE001 - any unreadable file is reported, not raised
        return None, f"{path.name} corrupt, unreadable ({type(exc).__name__}: {exc})"
    if rec.truncated:
        n = len(rec.topic("/icarus/cycle"))
        return rec, f"{path.name} truncated or corrupt ({rec.error}; {n} cycles readable)"
    return rec, ""


def _from_mcap(rec: Any) -> tuple[dict, str]:
    """Salvage a summary-like dict from a recording: its result metadata, else its cycles."""
    out: dict[str, Any] = {}
    try:
        out["config"] = rec.config()
    except Exception:  # noqa: BLE001 - no config metadata: salvage without it
        pass
    result = rec.metadata.get("icarus.result")
    if result:
        out.update({k: json.loads(v) for k, v in result.items()})
        return out, "mcap-result"
    cycles = [m.json() for m in rec.topic("/icarus/cycle")]
    if not cycles and "config" not in out:
        return out, "none"
    c = out.get("config") or {}
    last = cycles[-1] if cycles else {}
    s = c.get("solver") or {}
    out.update({
        "layout": (c.get("layout") or {}).get("name"),
        "solver": (s.get("variant") if s.get("grounding", "none") == "none"
                   else f"{s.get('variant')}-{s.get('grounding')}") if s else None,
        "sim": (c.get("sim") or {}).get("kind"), "goal": c.get("goal"), "seed": c.get("seed"),
        "cycles": len(cycles), "moves": last.get("moves"),
        "problem_solving_cycles": sum(bool(r.get("problem_solving")) for r in cycles),
        "success": bool(last.get("success")), "sim_time": last.get("sim_time"),
        "failure_reason": last.get("failure_reason"),
    })
    return out, "mcap-cycles"


def _blocks(layout: dict) -> int | None:
    if layout.get("blocks"):
        return len(layout["blocks"])
    gen = layout.get("generator") or {}
    return int(gen["count"]) if gen.get("count") is not None else None


def _extra_knowledge(config: dict) -> int:
    """Knowledge files beyond the shipped ones (learned skills, typically)."""
    files = (config.get("knowledge") or {}).get("files") or []
    shipped = ROOT / "conf" / "knowledge"
    return sum(1 for f in files if "/" in str(f) and Path(str(f)).resolve().parent != shipped)


def _end(s: dict) -> str | None:
    if s.get("end"):
        return str(s["end"])
    if s.get("success"):
        return "success"
    if str(s.get("failure_reason") or "").startswith("max_cycles"):
        return "limit"
    return "failure" if s.get("complete") else None


def _row(run: str, s: dict, status: str, problem: str, source: str) -> dict:
    c = s.get("config") or {}
    layout = c.get("layout") or {}
    goal = s.get("goal") or c.get("goal")
    key = None
    faults = _faults(c.get("faults"))
    if c:
        basis = [layout, goal, (c.get("sim") or {}).get("kind"), c.get("tolerance")]
        if faults != "none":  # a faulted run is compared only with the same faults
            basis.append(c.get("faults"))
        key = hashlib.sha256(json.dumps(basis, sort_keys=True).encode()).hexdigest()[:12]
    head = str(goal).strip("( ").split(" ")[0] if goal else ""
    wall = s.get("wall_clock") or {}
    return {
        "run": run, "status": status, "problem": problem, "source": source,
        "layout": s.get("layout"), "blocks": _blocks(layout), "solver": s.get("solver"),
        "goal": goal, "letter": head.removeprefix("letter-").upper() if head.startswith("letter-")
        else head, "sim": s.get("sim"), "seed": s.get("seed"), "success": s.get("success"),
        "end": _end(s), "moves": s.get("moves"), "cycles": s.get("cycles"),
        "problem_solving_cycles": s.get("problem_solving_cycles"),
        "learned_skill_count": s.get("learned_skill_count"),
        "extra_knowledge": _extra_knowledge(c), "sim_time": s.get("sim_time"),
        "wall_time": wall.get("total_s"), "failure_reason": s.get("failure_reason"),
        "faults": faults, "layout_key": key,
    }


def _faults(f) -> str:
    """The run's injected-fault condition in short (``none`` without faults)."""
    if not isinstance(f, dict) or f.get("kind", "none") == "none":
        return "none"
    kind = f["kind"]
    if kind == "noise":
        return f"noise {float(f.get('noise_std') or 0) * 1000:g} mm"
    if kind == "push":
        at = f.get("at_cycle") or 0
        where = f"cycle {at}" if at else f"move {f.get('move', 1)}"
        return f"push {f.get('block') or ''} after {where}".replace("  ", " ")
    if kind == "slip":
        return f"slip move {f.get('move', 1)} x{f.get('times', 1)}"
    return str(kind)


def _keys(df: pd.DataFrame) -> list[str]:
    """Group by layout and solver, and by fault condition when some run has faults."""
    has = "faults" in df.columns and (df["faults"].fillna("none") != "none").any()
    return ["layout", "faults", "solver"] if has else ["layout", "solver"]


def load_run(run_dir: Path, name: str | None = None, mcap: Path | None = None) -> dict:
    """One row for the run in ``run_dir`` (or for the recording ``mcap`` alone)."""
    name = name if name is not None else str(run_dir)
    summary, s_problem = _read_summary(run_dir / SUMMARY) if mcap is None else (None, "")
    mcap = mcap if mcap is not None else run_dir / MCAP
    rec, m_problem = _read_mcap(mcap) if mcap.is_file() else (None, "")
    problems = [p for p in (s_problem, m_problem) if p]
    if summary is not None:
        return _row(name, summary, "broken" if problems else "ok", "; ".join(problems), "summary")
    if rec is None:
        return _row(name, {}, "broken", "; ".join(problems + ["nothing to salvage"]),
                    "none")
    salvaged, source = _from_mcap(rec)
    if not problems:
        return _row(name, salvaged, "ok", "", source)
    return _row(name, salvaged, "broken", "; ".join(problems), source)


def _from_job_name(job: str) -> dict:
    """Layout, solver and seed from a sweep job's ``override_dirname`` (``k=v,k=v``)."""
    kv = dict(p.split("=", 1) for p in job.split(",") if "=" in p)
    solver = kv.get("solver")
    if solver and kv.get("solver.grounding", "none") != "none":
        solver = f"{solver}-{kv['solver.grounding']}"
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
        except (OSError, ValueError):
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
            df[c] = df[c].astype("Int64")
    df["success"] = df["success"].astype("boolean")
    return df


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
