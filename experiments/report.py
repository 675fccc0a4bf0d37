"""The standard report: run the sweep and the learning experiment, then analyse them.

    python experiments/report.py                       # what `make report` runs (kinematic)
    python experiments/report.py --random 3 --jobs 2   # a reduced sweep
    python experiments/report.py --sim mujoco          # the same in MuJoCo (~2-5 s per episode)
    python experiments/report.py max_cycles=300        # trailing arguments: Hydra overrides for every run

The runs (:mod:`experiments.standard_sweep`: every shipped layout and ``--random`` random
layouts x the solver presets, on the letter-T goal; the learning sequence fresh and carry)
go to ``--out`` (default ``recordings/report``): ``runs/``, ``learning/``, and ``config.json``
(what was run); then :func:`analysis.report.analyse` reads them and writes ``report.md``, the
tables and the figures there. A run already complete for the same config is skipped, so a
rerun only redoes what is missing (``--force`` reruns everything). ``--results FILE`` also
writes the results alone (command, commit, the tables) to FILE, and ``--readme FILE`` puts
them between FILE's ``<!-- results -->`` and ``<!-- /results -->`` lines (``make report`` does
both: ``docs/results.md`` and ``README.md``). ``python analysis/report.py OUT`` analyses a
report folder again without running anything.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from analysis import report as analysis_report
from analysis.learning import SEQUENCE
from experiments import standard_sweep as sweep
from experiments.paths import recordings_dir
from experiments.schema import compose

COMMAND = "python experiments/report.py"


class ReportError(Exception):
    """Bad report options (one line, no traceback)."""


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=COMMAND, description="Run the standard sweep and the "
                                 "learning experiment, and write the report.")
    ap.add_argument("--out", type=Path, default=recordings_dir() / "report")
    ap.add_argument("--random", type=int, default=50, help="random layouts (default 50)")
    ap.add_argument("--min-blocks", type=int, default=7)
    ap.add_argument("--max-blocks", type=int, default=12)
    ap.add_argument("--sim", default="kinematic", choices=("kinematic", "mujoco"))
    ap.add_argument("--jobs", type=int, default=2, help="worker processes for the sweep")
    ap.add_argument("--rounds", type=int, default=2,
                    help="times the learning sequence is repeated (default 2)")
    n = len(sweep.TASKS)
    ap.add_argument("--learning-tasks", type=int, default=n,
                    help=f"use the first N tasks of the learning sequence (default {n})")
    ap.add_argument("--force", action="store_true", help="rerun complete runs too")
    ap.add_argument("--results", type=Path, default=None,
                    help="also write the results (command, commit, tables) to this file")
    ap.add_argument("--readme", type=Path, default=None,
                    help="put the results table between this file's <!-- results --> and "
                    "<!-- /results --> lines")
    ap.add_argument("overrides", nargs="*", help="Hydra overrides for every run")
    return ap


def check(args: argparse.Namespace) -> None:
    """Refuse options that make no report (:class:`ReportError`)."""
    if not 1 <= args.min_blocks <= args.max_blocks:
        raise ReportError(f"--min-blocks {args.min_blocks} / --max-blocks {args.max_blocks}: "
                          "expected 1 <= min <= max")
    if min(args.random, args.rounds, args.learning_tasks) < 0 or args.jobs < 1:
        raise ReportError("--random, --rounds and --learning-tasks must be >= 0, --jobs >= 1")
    bad = [o for o in args.overrides if "=" not in o]
    if bad:
        raise ReportError(f"expected Hydra overrides key=value, got {' '.join(bad)}")


def run_all(args: argparse.Namespace, out: Path, base: list[str], jobs: list[list[str]]
            ) -> tuple[dict[str, float], int]:
    """The sweep into ``out/runs`` and the learning experiment into ``out/learning``: the
    times [s] and the number of setup errors."""
    print(f"report: sweep of {len(jobs)} runs -> {out / 'runs'}", flush=True)
    t0 = time.perf_counter()
    results = sweep.run_jobs(jobs, base + [f"output_root={out / 'runs'}"], args.jobs)
    elapsed = {"sweep": time.perf_counter() - t0}
    tasks = sweep.TASKS[:args.learning_tasks]
    print(f"report: learning experiment, {len(tasks) * args.rounds} tasks x 2", flush=True)
    t0 = time.perf_counter()
    sweep.run_learning(out / "learning", tasks, args.rounds, base)
    elapsed["learning"] = time.perf_counter() - t0
    args.run_ids = sorted({r["run_id"] for r in results if r.get("run_id")})
    return elapsed, sum(1 for r in results if "error" in r)


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser().parse_args(argv)
    try:
        check(args)
    except ReportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out: Path = args.out.resolve()
    (out / "runs").mkdir(parents=True, exist_ok=True)
    base = [f"sim={args.sim}", "recording.rrd=false", *args.overrides,
            *(["force=true"] if args.force else [])]
    jobs = [[sweep.goal_override("T"), *j]
            for j in sweep.sweep_jobs(args.random, args.min_blocks, args.max_blocks)]
    try:
        compose(base + jobs[0])  # a bad override fails here, once, with Hydra's message
    except Exception as exc:  # noqa: BLE001 - Hydra's composition errors
        print(f"error: overrides {' '.join(args.overrides)}: {exc}".splitlines()[0],
              file=sys.stderr)
        return 2
    elapsed, errors = run_all(args, out, base, jobs)
    run = {"command": [COMMAND, *argv], "argv": argv, "base_overrides": base, "jobs": jobs,
           "learning_sequence": str(out / "learning" / SEQUENCE), "elapsed": elapsed,
           "shipped_layouts": sweep.shipped_layouts(), "solvers": [s for s, _ in sweep.SOLVERS],
           "run_ids": args.run_ids}
    (out / analysis_report.CONFIG).write_text(json.dumps(run, indent=1) + "\n")
    print("report: analysing", flush=True)
    try:
        a = analysis_report.analyse(out)
        analysis_report.publish(a, run, args.results, args.readme)
    except analysis_report.ReportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    analysis_report.print_summary(a)
    print(f"report: {a.report} ({len(a.runs)} runs, {int((a.runs['status'] != 'ok').sum())} "
          f"broken, {errors} setup errors; sweep {elapsed['sweep']:.0f} s, learning "
          f"{elapsed['learning']:.0f} s)")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
