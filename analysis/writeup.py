"""The report's Markdown: ``report.md`` (what was run, versions, config, every table and
figure) and the results alone (:func:`results_text`: command, commit, the layout x solver
table, gaps, learning) for ``docs/results.md`` and the README's results block. Reads only
the tables and the runs' files; runs nothing."""

from __future__ import annotations

import json
import platform
import subprocess
from pathlib import Path

import pandas as pd

from analysis import compare, figures, tables
from experiments.mcapio import read

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = "<!-- results -->", "<!-- /results -->"


# -- the report ----------------------------------------------------------------------------------
def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                              timeout=30).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


def versions(runs: Path) -> dict[str, str]:
    """Library versions as recorded in a run's MCAP (``icarus.versions``), plus the analysis'."""
    # deferred: matplotlib (heavy): its version only
    import matplotlib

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
        for solver in tables.solvers_in_order(moves["solver"]):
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


def _image(out: Path, name: str, alt: str) -> list[str]:
    """The Markdown image line and PDF link if the figure was written (no data, no figure)."""
    if not (out / f"{name}.png").is_file():
        return ["(no figure: no data)"]
    return [f"![{alt}]({name}.png)", "", f"[{name}.pdf]({name}.pdf) (vector, for print; the "
            f"PNG is {figures.DPI} dpi)"]


def _resolved_example(out: Path) -> tuple[Path | None, dict]:
    """One sweep run's ``summary.json`` and its resolved config (``{}`` if unreadable)."""
    example = next((p for p in sorted((out / "runs").rglob(compare.SUMMARY))), None)
    if example is None:
        return None, {}
    try:
        return example, json.loads(example.read_text()).get("config", {})
    except ValueError:
        return example, {}


def _what_was_run(out: Path, run: dict, df, learn_table, elapsed: dict[str, float]) -> list[str]:
    """The report's first section: command, commit, runs, overrides, times, versions, config."""
    argv, base, jobs = run["argv"], run["base_overrides"], run["jobs"]
    shipped, solvers = run["shipped_layouts"], run["solvers"]
    commit = _git("rev-parse", "HEAD") or "unknown"
    dirty = bool(_git("status", "--porcelain", "--untracked-files=no"))
    example, resolved = _resolved_example(out)
    broken = df[df["status"] != "ok"]
    n_random = sum(1 for j in jobs if "layout=random" in j) // max(len(solvers), 1)
    return [
        "## What was run",
        "",
        f"- command: `{' '.join(run.get('command', []))}` (from the repository root)",
        f"- commit: `{commit}`" + (" (with uncommitted changes to tracked files)" if dirty else ""),
        f"- runs: {len(jobs)} sweep jobs ({len(shipped)} shipped layouts "
        f"{', '.join(shipped)} and {n_random} "
        f"random layouts, × solvers {', '.join(solvers)}), "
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
        *[f"| {k} | {v} |" for k, v in sorted(versions(out / "runs").items())],
        "",
        "Resolved config of one run (`" + (str(example.parent.relative_to(out)) if example else "-")
        + "`; the others differ by layout, solver and seed):",
        "",
        "```json",
        json.dumps(resolved, indent=1, sort_keys=True),
        "```",
        "",
    ]


def _section(title: str, intro: str, table, more: list[str]) -> list[str]:
    """``## title``, a paragraph, a Markdown table and what follows it."""
    return [f"## {title}", "", intro, "", compare.to_markdown(table), *more]


def _tables(out: Path, res: dict, df, learn_table) -> list[str]:
    """The report's sections of tables and figures."""
    moves = [
        "## Move counts per layout × solver",
        "",
        compare.table_text(res["moves"]),
        "In full (`moves.csv`; success rate = successes / runs, moves of the successful runs):",
        "",
        compare.to_markdown(res["moves"]),
        *[f"- {f}" for f in _findings(df, res["moves"])],
        "",
        *_image(out, "moves", "moves per solver per layout"),
        "",
    ]
    gaps = _section(
        "Optimality gap against `optimal`",
        "Moves above the `optimal` solver's on the same layout and goal (successful runs of "
        "both); `failed`: the solver failed where `optimal` succeeded. The `random` rows "
        "aggregate over all random layouts.", res["gaps"],
        ["Gap distribution over the random layouts (number of layouts):", "",
         compare.to_markdown(res["gap_random"]),
         *_image(out, "gap_random", "gap distribution over random layouts"), ""])
    learn = _section(
        "Learning: skills carried from task to task",
        "Each task runs twice: *fresh* (shipped knowledge) and *carry* (plus every skill learned "
        "earlier in the carry sequence, `learning/carried/before-NN.lisp`). Problem-solving "
        "cycles (`ps_*`), moves and success per task:", learn_table,
        [*_image(out, "learning", "problem-solving cycles per task, fresh and carry"), "",
         "Per task (letter, layout/blocks, seed), each run's problem-solving cycles without and "
         "with previously learned skills loaded (a carried skill may not apply: no averaging):",
         "", compare.to_markdown(res["ps_cycles"]), ""])
    return moves + gaps + learn


def write_report(out: Path, run: dict, res: dict, df, learn_table,
                 elapsed: dict[str, float]) -> Path:
    """``report.md`` of the report folder ``out``; ``run`` is its ``config.json`` (what was
    run), ``res`` the tables, ``df`` the sweep's runs, ``elapsed`` the times [s]."""
    md = ["# icarus-mahru: moves, optimality gaps and learning", "",
          *_what_was_run(out, run, df, learn_table, elapsed), *_tables(out, res, df, learn_table)]
    path = out / "report.md"
    path.write_text("\n".join(md))
    return path


# -- the results alone: docs/results.md and the README's block ------------------------------------
class PublishError(Exception):
    """A results target that cannot be updated (one line, no traceback)."""


def results_text(command: list[str], res: dict, learn_table, brief: bool = False) -> str:
    """Command, commit, the layout x solver table, the gap to optimal, the learning table;
    ``brief`` (the README's block): the layout x solver table and a pointer to the rest."""
    commit = _git("rev-parse", "HEAD") or "unknown"
    dirty = bool(_git("status", "--porcelain", "--untracked-files=no"))
    command = " ".join(command)
    lines = [
        f"Generated by `{command}` at commit `{commit[:12]}`"
        + (" (with uncommitted changes)" if dirty else "") + "; do not edit by hand.",
        "",
        compare.table_text(res["moves"]),
    ]
    if brief:
        return "\n".join(lines + ["The gap to `optimal` and the learning experiment: "
                                   "[docs/results.md](docs/results.md)."])
    if not res["gaps"].empty:
        lines += ["Moves above `optimal` on the same layout (successful runs of both; `failed`: "
                  "the solver failed where `optimal` succeeded):", "",
                  tables.to_markdown(_labelled(res["gaps"]))]
    if learn_table is not None and not learn_table.empty:
        cols = ["step", "task", "skills_carried", "ps_fresh", "ps_carry", "moves_fresh",
                "moves_carry"]
        lines += ["Learning: problem-solving cycles per task, *fresh* (shipped knowledge) and "
                  "*carry* (plus the skills learned earlier in the sequence):", "",
                  tables.to_markdown(learn_table[[c for c in cols if c in learn_table]])]
    return "\n".join(lines)


def _labelled(t):
    return t.assign(solver=[tables.label(s) for s in t["solver"]])


def replace_block(text: str, block: str, where: str) -> str:
    """``text`` with the lines between its ``BEGIN`` and ``END`` marker lines replaced."""
    lines = text.splitlines(keepends=True)
    starts = [i for i, x in enumerate(lines) if x.strip() == BEGIN]
    ends = [i for i, x in enumerate(lines) if x.strip() == END]
    if len(starts) != 1 or len(ends) != 1 or ends[0] < starts[0]:
        raise PublishError(f"{where}: expected one line {BEGIN} and, after it, one line {END}")
    body = block if block.endswith("\n") else block + "\n"
    return "".join(lines[: starts[0] + 1]) + body + "".join(lines[ends[0]:])


def publish(results: Path | None, readme: Path | None, command: list[str], res: dict,
            learn_table) -> list[Path]:
    """Write the results to ``results`` and into ``readme``'s results block (each optional);
    ``command``: the report's command line, as words."""
    text = results_text(command, res, learn_table)
    written = []
    if readme is not None:
        brief = results_text(command, res, learn_table, brief=True)
        try:
            old = readme.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise PublishError(f"{readme}: cannot read ({exc})") from None
        new = replace_block(old, "\n" + brief + "\n", str(readme))
        if new != old:
            readme.write_text(new, encoding="utf-8")
        written.append(readme)
    if results is not None:
        results.parent.mkdir(parents=True, exist_ok=True)
        results.write_text("# Results\n\n" + text + "\n", encoding="utf-8")
        written.append(results)
    return written
