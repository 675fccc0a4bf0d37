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
random layouts (seed k, ``7 + k mod 6`` blocks by default), each with the solver presets
``original``, ``original_grounded`` (by name), ``extended`` and ``optimal``, on the letter-T
goal. The learning experiment: a sequence of tasks run twice, *fresh* (shipped knowledge) and
*carry* (with every skill learned so far in the sequence loaded as an extra knowledge file).

Output (``--out``, default ``recordings/report``): ``report.md`` (what was run: commit,
versions, config; the tables; the figures), the tables as Markdown and CSV (the layout x
solver table also as LaTeX), the figures as PDF and PNG (:mod:`analysis.figures`), ``runs/``
(the sweep's recordings), ``learning/`` (the learning runs and ``sequence.json``).
``--results FILE`` also writes the results alone (command, commit, the tables) to FILE, and
``--readme FILE`` puts them between FILE's ``<!-- results -->`` and ``<!-- /results -->``
lines (``make report`` does both: ``docs/results.md`` and ``README.md``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from analysis import compare, learning, writeup  # noqa: E402

CONF = ROOT / "conf"
SOLVERS: list[tuple[str, list[str]]] = [
    ("original", ["solver=original"]),
    ("original-name", ["solver=original_grounded"]),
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


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ap = argparse.ArgumentParser(description="Run the standard sweep and the learning "
                                 "experiment, and write the report.")
    ap.add_argument("--out", type=Path, default=ROOT / "recordings" / "report")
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
    ap.add_argument("--results", type=Path, default=None,
                    help="also write the results (command, commit, tables) to this file")
    ap.add_argument("--readme", type=Path, default=None,
                    help="put the results table between this file's <!-- results --> and "
                    "<!-- /results --> lines")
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
    lt = learning.learning_table(seq)
    lt.to_csv(out / "learning.csv", index=False)
    (out / "learning.md").write_text(compare.to_markdown(lt))
    learning.plot_learning(lt, out / "learning")
    elapsed["analysis"] = time.perf_counter() - t0
    report = writeup.write_report(out, argv, base, jobs, res, df, lt, elapsed,
                                  shipped_layouts(), [s for s, _ in SOLVERS])
    try:
        writeup.publish(args.results, args.readme, argv, res, lt)
    except (OSError, writeup.PublishError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(compare.table_text(res["moves"]))
    print(compare.to_markdown(res["gaps"]))
    print(compare.to_markdown(lt))
    print(f"report: {report} ({len(df)} runs, {int((df['status'] != 'ok').sum())} broken, "
          f"{errors} setup errors; sweep {elapsed['sweep']:.0f} s, learning "
          f"{elapsed['learning']:.0f} s)")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
