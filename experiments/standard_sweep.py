"""The report's runs: the standard sweep and the learning experiment (through
``experiments.pipeline``, the sweep in a small process pool). ``experiments/report.py`` runs
them and hands the recordings to ``analysis/`` (which only reads them).

The sweep: every shipped layout (``conf/layout/*.yaml`` except ``random``) and ``n_random``
random layouts (seed k, ``lo + k mod (hi - lo + 1)`` blocks), each with the solver presets
``original``, ``original_grounded`` (by name), ``extended`` and ``optimal``, on the letter-T
goal. The learning experiment: a sequence of tasks run twice, *fresh* (shipped knowledge) and
*carry* (with every skill learned so far in the sequence loaded as an extra knowledge file).
A run already complete for the same config is skipped by the pipeline (``force=true`` reruns).
"""

from __future__ import annotations

import json
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from analysis.learning import SEQUENCE
from domains.blocks import KNOWLEDGE_FILES, letter_goal
from experiments import pipeline
from experiments.schema import CONF, compose
from experiments.spec import make_spec
from icarus.errors import IcarusError
from icarus.parser import parse_knowledge

SOLVERS: list[tuple[str, list[str]]] = [
    ("original", ["solver=original"]),
    ("original-name", ["solver=original_grounded"]),
    ("extended", ["solver=extended"]),
    ("optimal", ["solver=optimal"]),
]
ARITY = {"T": 7, "I": 5, "L": 7}  # letter -> blocks (as in conf/knowledge/letters.lisp)
# The learning sequence (one round): (letter, layout overrides, label). Run ``rounds`` times.
TASKS: list[tuple[str, list[str], str]] = [
    ("T", ["layout=partial_L"], "partial_L"),
    ("T", ["layout=scattered"], "scattered/7"),
    ("I", ["layout=scattered", "layout.generator.count=5"], "scattered/5"),
    ("L", ["layout=scattered"], "scattered/7"),
    ("T", ["layout=random", "seed=1"], "random/7 s1"),
]


def goal_override(letter: str) -> str:
    return f"goal='{letter_goal(letter, ARITY[letter])}'"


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
    t0 = time.perf_counter()
    run_id = None
    try:
        cfg = compose(overrides)
        run_id = make_spec(cfg).run_id  # the run's folder: the report reads these runs only
        s = pipeline.run(cfg)
    except IcarusError as exc:
        return {"error": str(exc), "run_id": run_id, "wall": time.perf_counter() - t0}
    except Exception as exc:  # noqa: BLE001 - a crashed run is reported (its summary says
        # complete: false, so the analysis counts it broken); the other runs go on
        return {"error": f"{type(exc).__name__}: {exc}", "run_id": run_id,
                "wall": time.perf_counter() - t0}
    return {"success": s.get("success"), "moves": s.get("moves"), "skipped": s.get("skipped"),
            "problem_solving_cycles": s.get("problem_solving_cycles"), "run_id": run_id,
            "wall": time.perf_counter() - t0}


def _describe(overrides: list[str]) -> str:
    skip = ("sim=", "recording.", "output_root=", "force=", "run_id=", "knowledge.files=", "goal=")
    return " ".join(o for o in overrides if not o.startswith(skip))


def progress_line(k: int, n: int, overrides: list[str], r: dict[str, Any]) -> str:
    """``[k/n] overrides: outcome (wall s)``."""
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
            print(progress_line(i + 1, len(full), ov, results[i]), flush=True)
        return results
    with ProcessPoolExecutor(max_workers=n_workers) as pool:
        futures = {pool.submit(run_one, ov): i for i, ov in enumerate(full)}
        for k, f in enumerate(as_completed(futures), 1):
            i = futures[f]
            results[i] = f.result()
            print(progress_line(k, len(full), full[i], results[i]), flush=True)
    return results


def _slug(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "-" for c in text).strip("-")


def _carried(out: Path, i: int, learned: list[Path]) -> tuple[Path, int]:
    """Every skill learned before task ``i`` in one file, and how many skills it holds."""
    carried = out / "carried" / f"before-{i:02d}.lisp"
    carried.write_text("".join(p.read_text() for p in learned))
    return carried, len(parse_knowledge(carried.read_text(), str(carried)).skills)


def _learning_task(out: Path, i: int, n: int, task: tuple[str, list[str], str],
                   base: list[str], learned: list[Path]) -> dict[str, Any]:
    """Task ``i`` of ``n`` run fresh and carrying ``learned``; its ``sequence.json`` entry."""
    letter, layout, label = task
    name = f"{i:02d}-{letter}-{_slug(label)}"
    goal = [goal_override(letter)]
    entry: dict[str, Any] = {"task": f"{letter} {label}", "overrides": layout + goal,
                             "fresh": f"fresh/{name}", "carry": f"carry/{name}"}
    files = list(KNOWLEDGE_FILES)
    if learned:
        carried, entry["skills_carried"] = _carried(out, i, learned)
        files.append(str(carried.resolve()))
    for mode, kfiles in (("fresh", KNOWLEDGE_FILES), ("carry", files)):
        ov = base + layout + goal + [f"output_root={(out / mode).resolve()}", f"run_id={name}",
                                     "knowledge.files=[" + ",".join(kfiles) + "]"]
        r = run_one(ov)
        print(progress_line(i, n, [f"{mode}:", *layout, f"letter={letter}"], r)
              + (f", {r.get('problem_solving_cycles')} problem-solving cycles"
                 if "error" not in r else ""), flush=True)
    skills = out / "carry" / name / "learned_skills.lisp"
    if skills.is_file():
        learned.append(skills)
    return entry


def run_learning(out: Path, tasks: list[tuple[str, list[str], str]], rounds: int,
                 base: list[str]) -> Path:
    """The learning experiment into ``out`` (``fresh/``, ``carry/``, ``carried/``,
    ``sequence.json``). Sequential: each carry run loads what the earlier ones learned."""
    seq = [t for _ in range(rounds) for t in tasks]
    (out / "carried").mkdir(parents=True, exist_ok=True)
    learned: list[Path] = []
    entries = [_learning_task(out, i, len(seq), t, base, learned) for i, t in enumerate(seq, 1)]
    path = out / SEQUENCE
    path.write_text(json.dumps(entries, indent=1) + "\n")
    return path
