"""Benchmarks: the cognitive core, MuJoCo episodes, recording. Not timed tests: figures are
medians over repeats on whatever machine runs them; compare ratios rather than absolutes.

    python experiments/benchmark.py [--quick] [--out DIR]   # everything: one table,
                                                            # DIR/benchmark.json, DIR/*.png
    python experiments/benchmark.py inference   # inference time per cycle vs block count
    python experiments/benchmark.py bindings    # binding selection per solver, letter, blocks
    python experiments/benchmark.py episode     # kinematic partial_L episodes per second
    python experiments/benchmark.py mujoco      # MuJoCo partial_L: wall, RTF, physics/IK/cognition
    python experiments/benchmark.py recording   # recording on/off ratio, run.mcap/run.rrd bytes
    python experiments/benchmark.py moves       # move counts: solvers x layouts x letters
    python experiments/benchmark.py sweep       # Hydra multirun: per-job overhead, 1 vs 2 workers

Core timings (inference, bindings, kinematic episodes) are CPU time (``time.process_time``;
wall time too in the JSON): on a shared machine it does not count the waits for a core.
The full run (DIR defaults to recordings/benchmark/) runs each section in its own process
(so its peak memory, ``ru_maxrss``, is its own), prints progress to stderr and the table to
stdout. ``--quick``: few repeats and small sizes (one short MuJoCo episode) for the tests.

Before/after: after the table, every figure of the run beside the same figure of a baseline
``benchmark.json`` (``--baseline FILE``; default the previous run's DIR/benchmark.json, read
before it is overwritten, else docs/benchmark.json; ``--baseline none``: no comparison), and
the ratios a section measured in the same run against an old code path it keeps as an option.
Sections are registered in experiments/bench/registry.py (one line each).
"""

from __future__ import annotations

import argparse
import importlib.metadata as md
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from experiments.bench import common as cm
from experiments.bench import compare
from experiments.bench.registry import SECTIONS
from experiments.paths import recordings_dir

ROOT = cm.ROOT
SCRIPT = ROOT / "experiments/benchmark.py"
DEFAULT_OUT = recordings_dir() / "benchmark"
DOCS_BASELINE = ROOT / "docs/benchmark.json"


def machine() -> dict:
    """What the figures are attributable to (not part of any run)."""
    def version(pkg: str) -> str | None:
        try:
            return md.version(pkg)
        except md.PackageNotFoundError:
            return None

    def git(*args: str) -> str | None:
        try:
            r = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                               timeout=10)
        except OSError:
            return None
        return r.stdout.strip() if r.returncode == 0 else None

    status = git("status", "--porcelain", "--untracked-files=no")
    return {"python": platform.python_version(), "implementation": platform.python_implementation(),
            "platform": platform.platform(), "machine": platform.machine(),
            "processor": platform.processor() or None, "cpu_count": os.cpu_count(),
            "load_average_1_5_15": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
            "versions": {p: version(p) for p in ("mujoco", "numpy", "pin", "pin-pink", "mcap",
                                                  "rerun-sdk", "hydra-core", "matplotlib")},
            "git_commit": git("rev-parse", "HEAD"),
            "git_dirty": bool(status) if status is not None else None}


def _maxrss_mb() -> float:
    """This process's peak resident set [MB] (Linux reports KiB, macOS bytes)."""
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / (1 << 20) if sys.platform == "darwin" else r / 1024


def _maxrss_mb() -> float:
    """This process's peak resident set [MB] (Linux reports KiB, macOS bytes)."""
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / (1 << 20) if sys.platform == "darwin" else r / 1024


def run_section(name: str, quick: bool, repeats: int | None) -> dict:
    """Run one section here; its data plus wall time and this process's peak memory."""
    sec = SECTIONS[name]
    fn = sec.part()
    base = _maxrss_mb()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    t = time.perf_counter()
    data = fn(quick, repeats or sec.repeats[quick])
    data["wall_s"] = time.perf_counter() - t
    data["load_average_1min"] = {"start": load, "end": os.getloadavg()[0] if load is not None
                                 else None}
    peak = _maxrss_mb()
    data["memory"] = {"maxrss_mb": peak, "work_mb": peak - base,
                      "what": "ru_maxrss of the section's own process (peak resident set, "
                              "interpreter and libraries included); work_mb = peak minus the "
                              "high-water mark after the imports"}
    return data


def table_rows(name: str, data: dict) -> list[tuple[str, str, str]]:
    return SECTIONS[name].part("_rows")(data)


def memory_rows(sections: dict) -> list[tuple[str, str, str]]:
    out = []
    for name, sec in sections.items():
        m = sec.get("memory")
        if m:
            out.append(("peak memory (own process)", name,
                        f"{m['maxrss_mb']:.0f} MB max RSS (+{m['work_mb']:.0f} MB in the "
                        f"section); section took {sec['wall_s']:.1f} s"
                        + _load_text(sec.get("load_average_1min"))))
    return out


def _load_text(load: dict | None) -> str:
    if not load or load.get("start") is None:
        return ""
    return f", load average {load['start']:.1f} -> {load['end']:.1f}"


def plots(data: dict, out: Path) -> list[str]:
    written = []
    for name, sec in data["sections"].items():
        fn = SECTIONS[name].part("_plot") if name in SECTIONS else None
        if fn is not None and "error" not in sec:
            written += fn(sec, out)
    return written


def _run_subprocesses(names, quick: bool, repeats: int | None, data: dict, t0: float) -> list:
    """Each section in its own process (its own peak memory); the names that failed."""
    failed = []
    for i, name in enumerate(names):
        cm.progress("benchmark", f"section {i + 1}/{len(names)}: {name} "
                    f"({time.perf_counter() - t0:.0f} s so far)")
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"{name}.json"
            cmd = [sys.executable, str(SCRIPT), name, "--json", str(path), "--baseline", "none"]
            cmd += ["--quick"] if quick else []
            cmd += ["--repeats", str(repeats)] if repeats else []
            r = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL)
            if r.returncode != 0 or not path.exists():
                failed.append(name)
                data["sections"][name] = {"error": f"exit status {r.returncode}"}
                continue
            data["sections"][name] = json.loads(path.read_text())
    return failed


def run_all(quick: bool, repeats: int | None, out: Path, baseline: Path | None) -> int:
    started = time.time()
    t0 = time.perf_counter()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"error: --out {out}: cannot create the output directory ({exc.strerror})",
              file=sys.stderr)
        return 1
    base, why = compare.load_baseline(baseline)  # before the run overwrites it
    data = {"started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
            "quick": quick, "machine": machine(), "sections": {}}
    failed = _run_subprocesses(list(SECTIONS), quick, repeats, data, t0)
    data["duration_s"] = time.perf_counter() - t0
    rows = [row for name, sec in data["sections"].items() if "error" not in sec
            for row in table_rows(name, sec)]
    rows += memory_rows(data["sections"])
    data["table"] = cm.markdown(rows)
    ok = {n: s for n, s in data["sections"].items() if "error" not in s}
    before_after, data["before_after"] = compare.report(ok, base, str(baseline) if base else why)
    data["plots"] = plots(data, out)
    (out / "benchmark.json").write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
    m = data["machine"]
    print(f"benchmarks{' (quick)' if quick else ''}: {data['started_utc']}, commit "
          f"{(m['git_commit'] or '?')[:10]}{' (dirty)' if m['git_dirty'] else ''}, "
          f"python {m['python']}, mujoco {m['versions']['mujoco']}, {m['cpu_count']} cpus; "
          f"{data['duration_s']:.0f} s in all")
    print()
    print(data["table"])
    print()
    print(before_after)
    print()
    print(f"wrote {out / 'benchmark.json'} and {', '.join(data['plots'])}")
    for name in failed:
        print(f"error: section {name} failed (see its output above)", file=sys.stderr)
    return 1 if failed else 0


def default_baseline(out: Path) -> Path | None:
    """The previous run's ``OUT/benchmark.json``, else the committed ``docs/benchmark.json``."""
    for path in (out / "benchmark.json", DOCS_BASELINE):
        if path.is_file():
            return path
    return None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("what", nargs="?", default="all", choices=[*SECTIONS, "all"])
    p.add_argument("--quick", action="store_true", help="few repeats, small sizes (tests)")
    p.add_argument("--repeats", type=int, default=None,
                   help="repeats per point (default per section; --quick: fewer)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT,
                   help="all: where benchmark.json and the plots go (default %(default)s)")
    p.add_argument("--json", type=Path, default=None,
                   help="one section: write its data here instead of printing the table")
    p.add_argument("--baseline", default=None,
                   help="benchmark.json to compare against ('none': no comparison; default: "
                        "OUT/benchmark.json of the previous run, else docs/benchmark.json)")
    a = p.parse_args(argv)
    if a.repeats is not None and a.repeats < 1:
        p.error("--repeats must be at least 1")
    baseline = (None if a.baseline == "none" else
                Path(a.baseline) if a.baseline else default_baseline(a.out))
    if a.what == "all":
        return run_all(a.quick, a.repeats, a.out, baseline)
    base, why = compare.load_baseline(baseline)
    data = run_section(a.what, a.quick, a.repeats)
    if a.json is not None:
        a.json.write_text(json.dumps(data) + "\n")
        return 0
    text = SECTIONS[a.what].part("_text")
    print(text(data) if text else cm.markdown(table_rows(a.what, data)
                                              + memory_rows({a.what: data})))
    print()
    print(compare.report({a.what: data}, base, str(baseline) if base else why)[0])
    return 0
