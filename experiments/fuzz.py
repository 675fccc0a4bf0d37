"""A randomized safety campaign: ``python experiments/fuzz.py [--cases N] [--seed S]``.

Hands the entry points what an adversarial user would (``make fuzz``) and classifies what
each does. Classes of input:

- ``layout``: shipped layouts with bytes flipped, cut short, or hostile snippets spliced in
  (package directives, ``hydra`` callbacks with ``_target_``, YAML tags and alias bombs,
  interpolations, ``../`` names, huge and non-finite numbers) -> ``run.py layout=FILE``;
- ``knowledge``: shipped knowledge files flipped, cut, unbalanced, with huge literals, deep
  nesting, unknown actions -> ``python -m icarus check`` and a kinematic run with the file;
- ``argv``: hostile overrides (``hydra.callbacks``, ``_target_`` in values, Hydra's
  config-dir flags, unknown keys with ``+``/``++``, bad simulator settings, unsafe run ids,
  interpolations in goals) -> ``run.py``;
- ``mcap``: a real recording with bytes flipped, cut, zeroed, or garbage appended at random
  offsets -> ``replay.py --verify`` (must never say identical) and ``compare.py`` (must call
  the run broken);
- ``concurrent``: two runs into one run folder at once -> the folder ends with one complete,
  verifiable recording.

Outcomes: ``ok`` (ran), ``refused`` (exit 1/2 with an ``error:``/usage line), ``caught``
(damage or divergence reported); failures: ``traceback``, ``hang`` (timeout), ``escaped`` (a
file written outside the output folder), ``code-ran`` (a canary a hostile input would create
exists), ``wrong`` (a verdict that contradicts the input, e.g. a damaged file called
identical). Prints a table; exit 1 when any failure was seen. The campaign is seeded: the same
``--seed`` tries the same inputs.
"""

from __future__ import annotations

import argparse
import random
import shutil
import sys
import tempfile
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from experiments.fuzz_core import FAILURES, Case, Result, Workspace, classify, run_case, snapshot
from experiments.fuzz_inputs import (
    argv_cases,
    knowledge_cases,
    layout_cases,
    mcap_cases,
    run_concurrent,
)


# -- the campaign ------------------------------------------------------------------------------
def campaign(cases_per_class: int, seed: int, base: Path, jobs: int, log=print) -> list[Result]:
    rng = random.Random(seed)
    ws = Workspace(base)
    cases = (layout_cases(ws, rng, cases_per_class) + knowledge_cases(ws, rng, cases_per_class // 2)
             + argv_cases(ws, rng, cases_per_class) + mcap_cases(ws, rng, cases_per_class // 2))
    results: list[Result] = []
    done = 0

    def one(case: Case) -> Result:
        before = snapshot(case, ws)
        rc, out, err = run_case(case, ws)
        return classify(case, ws, rc, out, err, before, snapshot(case, ws))

    start = time.monotonic()
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        for r in pool.map(one, cases):
            results.append(r)
            done += 1
            if r.outcome in FAILURES:
                log(f"  FAIL {r.case.cls:<10} {r.outcome:<9} {r.case.label}: {r.detail}")
            if done % 25 == 0:
                log(f"  {done}/{len(cases)} cases, {time.monotonic() - start:.0f} s")
    for r in run_concurrent(ws, rng, max(2, cases_per_class // 10)):
        results.append(r)
        if r.outcome in FAILURES:
            log(f"  FAIL {r.case.cls:<10} {r.outcome:<9} {r.case.label}: {r.detail}")
    return results


def table(results: list[Result]) -> str:
    outcomes = ["ok", "refused", "caught", *FAILURES]
    counts = Counter((r.case.cls, r.outcome) for r in results)
    classes = list(dict.fromkeys(r.case.cls for r in results))
    lines = ["| class | cases | " + " | ".join(outcomes) + " |",
             "|---|---:|" + "---:|" * len(outcomes)]
    for c in classes:
        n = sum(counts[(c, o)] for o in outcomes)
        lines.append(f"| {c} | {n} | " + " | ".join(str(counts[(c, o)]) for o in outcomes) + " |")
    total = len(results)
    lines.append(f"| **all** | {total} | " + " | ".join(
        str(sum(counts[(c, o)] for c in classes)) for o in outcomes) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Randomized safety campaign (see the module doc).")
    ap.add_argument("--cases", type=int, default=40, help="cases per input class (default 40)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2, help="cases run at once (default 2)")
    ap.add_argument("--keep", type=Path, help="keep the workspace in this (new) folder")
    args = ap.parse_args(argv)
    if args.cases < 2:
        ap.error("--cases must be at least 2")
    base = args.keep or Path(tempfile.mkdtemp(prefix="icarus-fuzz-"))
    if args.keep:
        if args.keep.exists():
            ap.error(f"--keep {args.keep}: already exists")
        args.keep.mkdir(parents=True)
    print(f"fuzz: seed {args.seed}, {args.cases} cases per class, workspace {base}", flush=True)
    t0 = time.monotonic()
    try:
        results = campaign(args.cases, args.seed, base, args.jobs,
                           log=lambda s: print(s, flush=True))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 1
    finally:
        if not args.keep:
            shutil.rmtree(base, ignore_errors=True)
    print(table(results))
    bad = [r for r in results if r.outcome in FAILURES]
    print(f"{len(results)} cases in {time.monotonic() - t0:.0f} s; {len(bad)} failures")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
