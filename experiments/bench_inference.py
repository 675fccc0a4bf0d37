"""Incremental inference against full recomputation, and the 1,000-block scale (issue 16).

    python experiments/bench_inference.py [--quick] [--out DIR]

:func:`bench` returns the figures (a dict for ``benchmark.json``): all shipped concepts, one
cycle, at 7, 100 and 1,000 blocks, for three cases ("nothing changed", "one block moved",
"every block moved"), incremental vs full (``icarus.infer.Inference(incremental=...)``) in
one run, with their ratios; at 1,000 blocks also binding selection for letter T and one
letter-T kinematic episode per solver, with incremental inference on and off. Times are CPU
time (``time.process_time``), medians; a cycle includes indexing its percepts.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from domains.blocks import DOMAIN as BLOCKS  # noqa: E402
from domains.blocks import free_order, select_extended  # noqa: E402
from domains.blocks.layout import Layout, from_mapping  # noqa: E402
from domains.blocks.optimal import select_optimal  # noqa: E402
from domains.blocks.world import KinematicWorld  # noqa: E402
from experiments.bench import common as cm  # noqa: E402
from icarus.agent import Agent, AgentConfig, SolverConfig  # noqa: E402
from icarus.env import Percept  # noqa: E402
from icarus.infer import Inference  # noqa: E402
from icarus.knowledge import load_knowledge, parse_goal  # noqa: E402
from icarus.match import PerceptIndex  # noqa: E402
from icarus.runner import run_episode  # noqa: E402

K = [ROOT / "conf/knowledge" / f for f in ("blocks.lisp", "moves.lisp", "letters.lisp")]
SIZES = ((7, 100, 1000), (7, 30))  # (full, quick)
SCALE = ((7, 100, 1000), (7, 60))  # blocks for binding selection and the episodes
CYCLES = (15, 3)  # timed cycles per case
WARM = 3  # untimed cycles first
CASES = ("nothing changed", "one block moved", "every block moved")
T_GOAL = "(letter-t ?b1 ?b2 ?b3 ?b4 ?b5 ?b6 ?b7)"
# the three solvers; original grounded by name (underspecified, it fails on partial_L)
SOLVERS = (("extended", "none"), ("optimal", "none"), ("original", "name"))
L_CELLS = ((-0.05, 0.10), (0.0, 0.10), (0.0, 0.05), (0.0, 0.0))  # the paper's partial T
TOL = 0.005  # [m] the interpreter's default numeric tolerance


def big_layout(n: int, seed: int = 0) -> Layout:
    """``n`` blocks: the paper's partial T, the cells the T still needs kept free, and seeded
    random blocks on a 5 cm grid (jittered by 4 mm: some touch) on a table grown to hold
    them at most half full."""
    cells_x = max(24, math.ceil(math.sqrt(6 * n)))
    cells_y = max(12, math.ceil(cells_x / 2))
    half_x, half_y = cells_x * 0.025, cells_y * 0.025
    rng = random.Random(seed)
    cells = [(round(-half_x + 0.05 * (i + 0.5) + rng.uniform(-0.004, 0.004), 4),
              round(-half_y + 0.05 * (j + 0.5) + rng.uniform(-0.004, 0.004), 4))
             for i in range(cells_x) for j in range(cells_y)]
    rng.shuffle(cells)
    xy = list(L_CELLS)
    for x, y in cells:
        if len(xy) >= n:
            break
        if -0.13 < x < 0.13 and -0.18 < y < 0.18:  # the T's cells and room around them
            continue
        if all(abs(x - a) >= 0.05 or abs(y - b) >= 0.05 for a, b in xy):
            xy.append((x, y))
    if len(xy) < n:
        raise ValueError(f"big_layout: placed {len(xy)} of {n} blocks")
    table = {"xmin": -half_x, "xmax": half_x, "ymin": -half_y, "ymax": half_y}
    return from_mapping({"name": f"big{n}", "table": table, "blocks": [
        {"name": f"b{i + 1}", "x": x, "y": y} for i, (x, y) in enumerate(xy[:n])]})


def _moved(p: Percept, x: float, y: float) -> Percept:
    return Percept(p.type, p.name, tuple((k, round(x, 4) if k == "x" else round(y, 4)
                                          if k == "y" else v) for k, v in p.attrs))


def move_block(ps, rng: random.Random) -> list[Percept]:
    """The percepts with one block moved next to another (relations appear and vanish)."""
    ps = list(ps)
    blocks = [i for i, p in enumerate(ps) if p.type == "block"]
    i, j = rng.choice(blocks), rng.choice(blocks)
    dx, dy = rng.choice(((0.05, 0.0), (-0.05, 0.0), (0.0, 0.05), (0.0, -0.05)))
    ps[i] = _moved(ps[i], ps[j].get("x") + dx, ps[j].get("y") + dy)
    return ps


def move_all(ps, rng: random.Random) -> list[Percept]:
    """Every block moved by up to 2 mm (every percept of a block changes)."""
    return [_moved(p, p.get("x") + rng.uniform(-0.002, 0.002), p.get("y")
                   + rng.uniform(-0.002, 0.002)) if p.type == "block" else p for p in ps]


def _cpu_ms(fn) -> float:
    c = time.process_time()
    fn()
    return (time.process_time() - c) * 1e3


def _case(concepts, start, step, cycles: int, incremental: bool) -> tuple[float, int]:
    """Median CPU ms of one cycle (after a first full one) over ``cycles`` steps of the
    trace ``step`` makes from ``start`` (the same trace for both modes); the beliefs of the
    last cycle (checked equal between the modes by the caller)."""
    inf = Inference(concepts, incremental=incremental)
    rng = random.Random(7)
    ps = list(start)
    inf.infer(ps)
    for _ in range(WARM):  # the plans a change needs are compiled on first use
        ps = step(ps, rng)
        inf.infer(ps)
    times = []
    for _ in range(cycles):
        ps = step(ps, rng)
        times.append(_cpu_ms(lambda p=ps: inf.infer(p)))
    return statistics.median(times), len(inf.infer(ps).sorted_items())


def inference(quick: bool, log=print) -> dict:
    k = load_knowledge(K)
    steps = {"nothing changed": lambda ps, rng: [Percept(p.type, p.name, p.attrs) for p in ps],
             "one block moved": move_block, "every block moved": move_all}
    rows = []
    for n in SIZES[quick]:
        lay = big_layout(n)
        start = KinematicWorld(lay).percepts()
        cycles = max(3, CYCLES[quick] // (3 if n >= 1000 else 1))
        for case in CASES:
            full, bf = _case(k.concepts, start, steps[case], cycles, False)
            inc, bi = _case(k.concepts, start, steps[case], cycles, True)
            if bf != bi:
                raise RuntimeError(f"{n} blocks, {case}: {bi} beliefs incremental, {bf} full")
            rows.append({"blocks": len(lay.blocks), "case": case, "beliefs": bf, "full_ms": full,
                         "incremental_ms": inc, "speedup": full / inc if inc else None})
            log(f"[inference] {n} blocks, {case}: full {full:.3f} ms, incremental "
                f"{inc:.3f} ms (x{full / max(inc, 1e-9):.0f})")
    return {"unit": "ms CPU time per cycle (all shipped concepts), median", "rows": rows,
            "slope": _slopes(rows, ("full_ms", "incremental_ms")),
            "targets_ms": {"7 blocks, one block moved": 0.3, "100 blocks, one block moved": 5.0}}


def _slopes(rows, fields) -> dict:
    """Per case and field: the slope of log(ms) over log(blocks)."""
    return {f"{case} {f}": cm.slope([(r["blocks"], r[f]) for r in rows if r["case"] == case])
            for case in CASES for f in fields}


def scale(quick: bool, log=print) -> dict:
    """Binding selection for letter T and one letter-T episode per solver (incremental
    inference off and on) at each size up to 1,000 blocks, with slopes."""
    k = load_knowledge(K)
    c = next(c for c in k.concepts if c.head.pred == "letter-t")
    rows = []
    for n in SCALE[quick]:
        lay = big_layout(n)
        pi = PerceptIndex(KinematicWorld(lay).percepts())
        bi = Inference(k.concepts).infer(pi)
        free = free_order(pi, bi)
        row = {"blocks": len(lay.blocks),
               "select_extended_ms": _cpu_ms(
                   lambda pi=pi, bi=bi, free=free: select_extended(c, {}, pi, bi, free, TOL)),
               "select_optimal_ms": _cpu_ms(
                   lambda pi=pi, free=free: select_optimal(c, {}, pi, TOL, free))}
        for variant, grounding in SOLVERS:
            for incremental in (False, True):
                a = Agent(k, parse_goal(T_GOAL), AgentConfig(SolverConfig(variant, grounding),
                                                             incremental=incremental), BLOCKS)
                ms = _cpu_ms(lambda a=a, lay=lay: [None for _ in run_episode(
                    a, KinematicWorld(lay), 400)])
                key = f"episode_{variant}_{'incremental' if incremental else 'full'}"
                row[f"{key}_ms"] = ms
                row[f"{key}_cycles"] = a.cycle
                row[f"{key}_success"] = bool(a.success)
        rows.append(row)
        log(f"[scale] {n} blocks: " + ", ".join(
            f"{k} {v:.0f}" for k, v in row.items() if k.endswith("_ms")))
    fields = [f for f in rows[0] if f.endswith("_ms")]
    return {"rows": rows, "unit": "ms CPU time", "slope": {f: cm.slope(
        [(r["blocks"], r[f]) for r in rows]) for f in fields},
        "note": "episode_*: one letter-T kinematic episode from the partial T among n blocks, "
                "incremental inference off (full) and on; episode_original: grounding=name"}


def bench(quick: bool = False, log=print) -> dict:
    """Both parts: ``{"inference": ..., "scale": ...}``."""
    return {"inference": inference(quick, log), "scale": scale(quick, log)}


def table_rows(d: dict, fmt=lambda v: f"{v:.3g}") -> list[tuple[str, str, str]]:
    """(benchmark, case, result) rows for the benchmark's table."""
    out = []
    inf = d["inference"]
    for case in CASES:
        rs = [r for r in inf["rows"] if r["case"] == case]
        ns = "/".join(str(r["blocks"]) for r in rs)
        out.append((f"incremental inference, {case}", f"CPU ms at {ns} blocks: full -> "
                    "incremental (speed-up)", ", ".join(
                        f"{fmt(r['full_ms'])} -> {fmt(r['incremental_ms'])} "
                        f"(x{fmt(r['speedup'])})" for r in rs)
                    + f"; slopes {inf['slope'][f'{case} full_ms'] or 0:.2f} -> "
                      f"{inf['slope'][f'{case} incremental_ms'] or 0:.2f}"))
    sc = d["scale"]
    ns = "/".join(str(r["blocks"]) for r in sc["rows"])
    for f, slope in sc["slope"].items():
        out.append((f"scale: {f.removesuffix('_ms').replace('_', ' ')}",
                    f"CPU ms at {ns} blocks", " / ".join(fmt(r[f]) for r in sc["rows"])
                    + (f" (slope {slope:.2f})" if slope is not None else "")))
    return out


def _label(f: str) -> str:
    """``episode_optimal_incremental_ms`` -> ``optimal, incremental inference``."""
    parts = f.removesuffix("_ms").split("_")
    if parts[0] == "select":
        return parts[1]
    mode = "incremental" if parts[-1] == "incremental" else "full"
    return f"{parts[1]}{' (by name)' if parts[1] == 'original' else ''}, {mode} inference"


def plot(data: dict, out: Path) -> str:
    """Log-log plots with slopes against blocks: per case, full and incremental ms per
    cycle; binding selection for letter T; one letter-T episode per solver, with incremental
    inference off and on (inference_incremental.png)."""
    plt = cm.pyplot()

    inf, sc = data["inference"], data["scale"]
    panels = [(f"inference per cycle: {case}",
               [(f, f"{case} {f}", f.removesuffix("_ms")) for f in ("full_ms", "incremental_ms")],
               [r for r in inf["rows"] if r["case"] == case], inf["slope"]) for case in CASES]
    for title, prefix in (("binding selection, letter T", "select_"),
                          ("one letter-T episode per solver", "episode_")):
        panels.append((title, [(f, f, _label(f)) for f in sc["slope"] if f.startswith(prefix)],
                       sc["rows"], sc["slope"]))
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 4.0))
    for ax, (title, fields, rows, slopes) in zip(axes, panels, strict=True):
        for f, key, label in fields:
            s = slopes.get(key)
            ax.plot([r["blocks"] for r in rows], [r[f] for r in rows], "o-",
                    label=f"{label} (slope {s:.2f})" if s is not None else label)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("blocks on the table")
        ax.set_ylabel("ms CPU, median" if title.startswith("inference") else "ms CPU")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        if title.startswith("one"):  # six curves: the legend beside the panel, not over them
            ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
        else:
            ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    path = out / "inference_incremental.png"
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return path.name


# The benchmark runner's section (experiments/bench/registry.py): ``incremental``.
def incremental(quick: bool, repeats: int | None) -> dict:
    """Incremental inference vs full recomputation, and the 1,000-block scale."""
    return bench(quick, lambda t: cm.progress("incremental", t))


def incremental_rows(d: dict) -> list[tuple[str, str, str]]:
    return table_rows(d, cm.g3)


def incremental_figures(d: dict) -> dict[str, float]:
    """Before/after figures: ms per cycle by case, mode and block count."""
    return {f"inference {r['case']} {mode} {r['blocks']} blocks [ms]": r[f"{mode}_ms"]
            for r in d["inference"]["rows"] for mode in ("full", "incremental")}


def incremental_plot(d: dict, out: Path) -> list[str]:
    return [plot(d, out)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args(argv)
    data = bench(args.quick, lambda t: print(t, file=sys.stderr, flush=True))
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        data["plot"] = plot(data, args.out)
        (args.out / "bench_inference.json").write_text(json.dumps(data, indent=1))
    print(json.dumps(data, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
