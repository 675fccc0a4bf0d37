"""The standard report: run the sweep and the learning experiment, then analyse them.

    python analysis/report.py                       # what `make report` runs (kinematic)
    python analysis/report.py --random 3 --jobs 2   # a reduced sweep
    python analysis/report.py --sim mujoco          # the same in MuJoCo (~2-5 s per episode)
    python analysis/report.py max_cycles=300        # trailing arguments: Hydra overrides for every run

This is the one module of ``analysis/`` that runs episodes (through ``experiments.pipeline``,
in a small process pool); the analysis itself (``compare.py``, ``learning.py``) only reads the
recordings. A run already complete for the same config is skipped, so a rerun only redoes
what is missing (``--force`` reruns everything).

The sweep: every shipped layout (``conf/layout/*.yaml`` except ``random``) and ``--random``
random layouts (seed k, ``7 + k mod 6`` blocks by default), each with the solvers ``original``,
``original`` grounded by name, ``extended`` and ``optimal``, on the letter-T goal. The learning
experiment: a sequence of tasks run twice, *fresh* (shipped knowledge) and *carry* (with every
skill learned so far in the sequence loaded as an extra knowledge file).

Output (``--out``, default ``recordings/report``): ``report.md`` (what was run: commit,
versions, config; the tables; the plots), the tables as Markdown and CSV, the PNG plots,
``runs/`` (the sweep's recordings), ``learning/`` (the learning runs and ``sequence.json``).
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]

from analysis import compare, learning  # noqa: E402
from experiments.paths import recordings_dir  # noqa: E402

CONF = ROOT / "conf"
SOLVERS: list[tuple[str, list[str]]] = [
    ("original", ["solver=original"]),
    ("original-name", ["solver=original", "solver.grounding=name"]),
    ("extended", ["solver=extended"]),
    ("optimal", ["solver=optimal"]),
]
GOALS = {  # letter -> goal (arities as in conf/knowledge/letters.lisp)
    "T": "(letter-t ?b1 ?b2 ?b3 ?b4 ?b5 ?b6 ?b7)",
    "I": "(letter-i ?b1 ?b2 ?b3 ?b4 ?b5)",
    "L": "(letter-l ?b1 ?b2 ?b3 ?b4 ?b5 ?b6 ?b7)",
}
# The learning sequence (one round): (letter, layout overrides, label). Run --rounds times.
TASKS: list[tuple[str, list[str], str]] = [
    ("T", ["layout=partial_L"], "partial_L"),
    ("T", ["layout=scattered"], "scattered/7"),
    ("I", ["layout=scattered", "layout.generator.count=5"], "scattered/5"),
    ("L", ["layout=scattered"], "scattered/7"),
    ("T", ["layout=random", "seed=1"], "random/7 s1"),
]


class ReportError(Exception):
    """Bad report options (one line, no traceback)."""


# -- running -----------------------------------------------------------------------------------
def compose(overrides: list[str]):
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    from experiments import schema

    schema.register()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return hydra_compose("config", overrides=overrides)


def goal_override(letter: str) -> str:
    return f"goal='{GOALS[letter]}'"


def shipped_layouts() -> list[str]:
    return sorted(p.stem for p in (CONF / "layout").glob("*.yaml") if p.stem != "random")


def sweep_jobs(n_random: int, lo: int, hi: int) -> list[list[str]]:
    """The sweep's jobs as Hydra override lists (placement keys added by :func:`run_jobs`)."""
    layouts = [[f"layout={name}"] for name in shipped_layouts()]
    layouts += [["layout=random", f"layout.generator.count={lo + k % (hi - lo + 1)}", f"seed={k}"]
                for k in range(n_random)]
    return [lay + sol for lay in layouts for _, sol in SOLVERS]


def run_one(overrides: list[str]) -> dict[str, Any]:
    """One run (in a worker process): a short result, or the setup error."""
    from experiments import pipeline
    from icarus.errors import IcarusError

    t0 = time.perf_counter()
    try:
        s = pipeline.run(compose(overrides))
    except IcarusError as exc:
        return {"error": str(exc), "wall": time.perf_counter() - t0}
    except Exception as exc:  # noqa: BLE001 - a crashed run is reported (its summary says
        # complete: false, so the analysis counts it broken); the other runs go on
        return {"error": f"{type(exc).__name__}: {exc}", "wall": time.perf_counter() - t0}
    return {"success": s.get("success"), "moves": s.get("moves"), "skipped": s.get("skipped"),
            "problem_solving_cycles": s.get("problem_solving_cycles"),
            "wall": time.perf_counter() - t0}


def _describe(overrides: list[str]) -> str:
    skip = ("sim=", "recording.", "output_root=", "force=", "run_id=", "knowledge.files=", "goal=")
    return " ".join(o for o in overrides if not o.startswith(skip))


def _progress(k: int, n: int, overrides: list[str], r: dict[str, Any]) -> str:
    if "error" in r:
        what = f"error: {r['error']}"
    elif r.get("skipped"):
        what = "skipped (complete for this config)"
    else:
        what = f"{'success' if r['success'] else 'failure'}, {r['moves']} moves"
    return f"[{k:>{len(str(n))}}/{n}] {_describe(overrides)}: {what} ({r['wall']:.2f} s)"


def run_jobs(jobs: list[list[str]], base: list[str], n_workers: int) -> list[dict]:
    """Run every job (``base`` + its overrides), ``n_workers`` at a time, with progress lines."""
    full = [base + j for j in jobs]
    results: list[dict] = [{} for _ in full]
    if n_workers <= 1:
        for i, ov in enumerate(full):
            results[i] = run_one(ov)
            print(_progress(i + 1, len(full), ov, results[i]), flush=True)
        return results
    with ProcessPoolExecutor(max_workers=n_workers) as pool:
        futures = {pool.submit(run_one, ov): i for i, ov in enumerate(full)}
        for k, f in enumerate(as_completed(futures), 1):
            i = futures[f]
            results[i] = f.result()
            print(_progress(k, len(full), full[i], results[i]), flush=True)
    return results


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "-" for c in text).strip("-")


def run_learning(out: Path, tasks: list[tuple[str, list[str], str]], rounds: int,
                 base: list[str]) -> Path:
    """The learning experiment into ``out`` (``fresh/``, ``carry/``, ``carried/``,
    ``sequence.json``). Sequential: each carry run loads what the earlier ones learned."""
    from icarus.parser import parse_knowledge

    seq = [t for _ in range(rounds) for t in tasks]
    (out / "carried").mkdir(parents=True, exist_ok=True)
    shipped = ["blocks.lisp", "moves.lisp", "letters.lisp"]
    learned: list[Path] = []
    entries = []
    for i, (letter, layout, label) in enumerate(seq, 1):
        name = f"{i:02d}-{letter}-{_slug(label)}"
        task = base + layout + [goal_override(letter)]
        entry: dict[str, Any] = {"task": f"{letter} {label}", "overrides": layout + [
            goal_override(letter)], "fresh": f"fresh/{name}", "carry": f"carry/{name}"}
        files = list(shipped)
        if learned:
            carried = out / "carried" / f"before-{i:02d}.lisp"
            carried.write_text("".join(p.read_text() for p in learned))
            files.append(str(carried.resolve()))
            entry["skills_carried"] = len(parse_knowledge(carried.read_text(), str(carried)).skills)
        for mode, kfiles in (("fresh", shipped), ("carry", files)):
            ov = task + [f"output_root={(out / mode).resolve()}", f"run_id={name}",
                         "knowledge.files=[" + ",".join(kfiles) + "]"]
            r = run_one(ov)
            print(_progress(i, len(seq), [f"{mode}:", *layout, f"letter={letter}"], r)
                  + (f", {r.get('problem_solving_cycles')} problem-solving cycles"
                     if "error" not in r else ""), flush=True)
        skills = out / "carry" / name / "learned_skills.lisp"
        if skills.is_file():
            learned.append(skills)
        entries.append(entry)
    path = out / learning.SEQUENCE
    path.write_text(json.dumps(entries, indent=1) + "\n")
    return path


# -- the report ----------------------------------------------------------------------------------
def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                              timeout=30).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def versions(runs: Path) -> dict[str, str]:
    """Library versions as recorded in a run's MCAP (``icarus.versions``), plus the analysis'."""
    import matplotlib
    import pandas as pd

    from experiments.mcapio import read

    v = {"python": platform.python_version()}
    for mcap in sorted(runs.rglob(compare.MCAP))[:1]:
        try:
            v.update(read(mcap).metadata.get("icarus.versions", {}))
        except Exception:  # noqa: BLE001 - a broken first recording: versions from the next
            continue
    v.update({"pandas": pd.__version__, "matplotlib": matplotlib.__version__})
    return v


def _findings(df, moves) -> list[str]:
    out = []
    ok = df[df["status"] == "ok"]
    for layout in compare._order(moves)["layout"].unique():
        for solver in ("extended", "original", "original-name", "optimal"):
            r = moves[(moves["layout"] == layout) & (moves["solver"] == solver)]
            if r.empty:
                continue
            r = r.iloc[0]
            text = f"`{solver}` on `{layout}`: {r['successes']}/{r['runs']} succeeded"
            if r["successes"]:
                lo, hi = int(r["min_moves"]), int(r["max_moves"])
                text += f", {lo} moves" if lo == hi else f", {lo}–{hi} moves (mean {r['mean_moves']:.2f})"
            fails = ok[(ok["layout"] == layout) & (ok["solver"] == solver) & ~ok["success"]]
            if not fails.empty:
                reason = str(fails["failure_reason"].iloc[0])
                text += f"; failure: \"{reason[:200]}{'…' if len(reason) > 200 else ''}\""
            out.append(text)
    return out


def _image(out: Path, line: str) -> list[str]:
    """The Markdown image line if its PNG was written (no data, no plot)."""
    name = line.rsplit("(", 1)[1].rstrip(")")
    return [line] if (out / name).is_file() else ["(no plot: no data)"]


def write_report(out: Path, argv: list[str], base: list[str], jobs: list[list[str]],
                 res: dict, df, learn_table, elapsed: dict[str, float]) -> Path:
    commit = _git("rev-parse", "HEAD") or "unknown"
    dirty = bool(_git("status", "--porcelain", "--untracked-files=no"))
    vers = versions(out / "runs")
    example = next((p for p in sorted((out / "runs").rglob(compare.SUMMARY))), None)
    resolved = {}
    if example is not None:
        try:
            resolved = json.loads(example.read_text()).get("config", {})
        except ValueError:
            resolved = {}
    (out / "config.json").write_text(json.dumps(
        {"argv": argv, "base_overrides": base, "jobs": jobs,
         "learning_sequence": str(out / "learning" / learning.SEQUENCE)}, indent=1) + "\n")
    broken = df[df["status"] != "ok"]
    md = [
        "# icarus-mahru: moves, optimality gaps and learning",
        "",
        "## What was run",
        "",
        f"- command: `{' '.join(['python analysis/report.py', *argv])}` (from the repository root)",
        f"- commit: `{commit}`" + (" (with uncommitted changes to tracked files)" if dirty else ""),
        f"- runs: {len(jobs)} sweep jobs ({len(shipped_layouts())} shipped layouts "
        f"{', '.join(shipped_layouts())} and {sum(1 for j in jobs if 'layout=random' in j) // len(SOLVERS)} "
        f"random layouts, × solvers {', '.join(s for s, _ in SOLVERS)}), "
        f"{len(learn_table)} learning tasks × 2 conditions",
        f"- overrides given to every run: `{' '.join(base)}`; each job's overrides are listed in "
        "`config.json`; every run's resolved config is in its `summary.json` and `run.mcap`",
        f"- time: sweep {elapsed['sweep']:.1f} s, learning {elapsed['learning']:.1f} s, "
        f"analysis {elapsed['analysis']:.1f} s",
        f"- broken runs: {len(broken)}" + ("" if broken.empty else " — " + "; ".join(
            f"`{r.run}`: {r.problem}" for r in broken.itertuples())),
        "",
        "Reproduce: `git checkout " + commit[:12] + " && make report"
        + (f" ARGS=\"{' '.join(argv)}\"" if argv else "") + "`.",
        "",
        "Versions (from the runs' `icarus.versions` metadata, plus the analysis libraries):",
        "",
        "| library | version |",
        "|---|---|",
        *[f"| {k} | {v} |" for k, v in sorted(vers.items())],
        "",
        "Resolved config of one run (`" + (str(example.parent.relative_to(out)) if example else "-")
        + "`; the others differ by layout, solver and seed):",
        "",
        "```json",
        json.dumps(resolved, indent=1, sort_keys=True),
        "```",
        "",
        "## Move counts per layout × solver",
        "",
        "Successful runs' moves; `broken` runs are counted but not used; success rate = successes / runs.",
        "",
        compare.to_markdown(res["moves"]),
        *[f"- {f}" for f in _findings(df, res["moves"])],
        "",
        *_image(out, "![moves per solver per layout](moves.png)"),
        "",
        "## Optimality gap against `optimal`",
        "",
        "Moves above the `optimal` solver's on the same layout and goal (successful runs of both); "
        "`failed`: the solver failed where `optimal` succeeded. The `random` rows aggregate over "
        "all random layouts.",
        "",
        compare.to_markdown(res["gaps"]),
        "Gap distribution over the random layouts (number of layouts):",
        "",
        compare.to_markdown(res["gap_random"]),
        *_image(out, "![gap distribution over random layouts](gap_random.png)"),
        "",
        "## Learning: skills carried from task to task",
        "",
        "Each task runs twice: *fresh* (shipped knowledge) and *carry* (plus every skill learned "
        "earlier in the carry sequence, `learning/carried/before-NN.lisp`). Problem-solving cycles "
        "(`ps_*`), moves and success per task:",
        "",
        compare.to_markdown(learn_table),
        *_image(out, "![problem-solving cycles per task, fresh and carry](learning.png)"),
        "",
        "Per task, mean problem-solving cycles without and with previously learned skills:",
        "",
        compare.to_markdown(res["ps_cycles"]),
        *_image(out, "![problem solving with and without learned skills](ps_cycles.png)"),
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(md))
    return path


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(description="Run the standard sweep and the learning "
                                 "experiment, and write the report.")
    ap.add_argument("--out", type=Path, default=recordings_dir() / "report")
    ap.add_argument("--random", type=int, default=50, help="random layouts (default 50)")
    ap.add_argument("--min-blocks", type=int, default=7)
    ap.add_argument("--max-blocks", type=int, default=12)
    ap.add_argument("--sim", default="kinematic", choices=("kinematic", "mujoco"))
    ap.add_argument("--jobs", type=int, default=2, help="worker processes for the sweep")
    ap.add_argument("--rounds", type=int, default=2,
                    help="times the learning sequence is repeated (default 2)")
    ap.add_argument("--learning-tasks", type=int, default=len(TASKS),
                    help=f"use the first N tasks of the learning sequence (default {len(TASKS)})")
    ap.add_argument("--force", action="store_true", help="rerun complete runs too")
    ap.add_argument("overrides", nargs="*", help="Hydra overrides for every run")
    args = ap.parse_args(argv)
    try:
        if not 1 <= args.min_blocks <= args.max_blocks:
            raise ReportError(f"--min-blocks {args.min_blocks} / --max-blocks {args.max_blocks}: "
                              "expected 1 <= min <= max")
        if min(args.random, args.rounds, args.learning_tasks) < 0 or args.jobs < 1:
            raise ReportError("--random, --rounds and --learning-tasks must be >= 0, --jobs >= 1")
        bad = [o for o in args.overrides if "=" not in o]
        if bad:
            raise ReportError(f"expected Hydra overrides key=value, got {' '.join(bad)}")
    except ReportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out: Path = args.out.resolve()
    (out / "runs").mkdir(parents=True, exist_ok=True)
    base = [f"sim={args.sim}", "recording.rrd=false", *args.overrides,
            *(["force=true"] if args.force else [])]
    jobs = [[goal_override("T"), *j] for j in sweep_jobs(args.random, args.min_blocks,
                                                           args.max_blocks)]
    elapsed = {}
    print(f"report: sweep of {len(jobs)} runs -> {out / 'runs'}", flush=True)
    t0 = time.perf_counter()
    try:
        compose(base + jobs[0])  # a bad override fails here, once, with Hydra's message
    except Exception as exc:  # noqa: BLE001 - Hydra's composition errors
        print(f"error: overrides {' '.join(args.overrides)}: {exc}".splitlines()[0],
              file=sys.stderr)
        return 2
    results = run_jobs(jobs, base + [f"output_root={out / 'runs'}"], args.jobs)
    elapsed["sweep"] = time.perf_counter() - t0
    errors = sum(1 for r in results if "error" in r)
    tasks = TASKS[:args.learning_tasks]
    print(f"report: learning experiment, {len(tasks) * args.rounds} tasks x 2", flush=True)
    t0 = time.perf_counter()
    seq = run_learning(out / "learning", tasks, args.rounds, base)
    elapsed["learning"] = time.perf_counter() - t0
    print("report: analysing", flush=True)
    t0 = time.perf_counter()
    df = compare.load(out / "runs")
    res = compare.analyse(df, out)
    ldf = compare.load(out / "learning")
    ps = compare.ps_table(ldf)
    res["ps_cycles"] = ps
    ps.to_csv(out / "ps_cycles.csv", index=False)
    (out / "ps_cycles.md").write_text(compare.to_markdown(ps))
    for png in ("ps_cycles.png", "learning.png"):
        (out / png).unlink(missing_ok=True)
    compare.plot_ps(ps, out / "ps_cycles.png")
    lt = learning.learning_table(seq)
    lt.to_csv(out / "learning.csv", index=False)
    (out / "learning.md").write_text(compare.to_markdown(lt))
    learning.plot_learning(lt, out / "learning.png")
    elapsed["analysis"] = time.perf_counter() - t0
    report = write_report(out, argv, base, jobs, res, df, lt, elapsed)
    print(compare.to_markdown(res["moves"]))
    print(compare.to_markdown(res["gaps"]))
    print(compare.to_markdown(lt))
    print(f"report: {report} ({len(df)} runs, {int((df['status'] != 'ok').sum())} broken, "
          f"{errors} setup errors; sweep {elapsed['sweep']:.0f} s, learning "
          f"{elapsed['learning']:.0f} s)")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
