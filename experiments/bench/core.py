"""Benchmark sections of the cognitive core: inference per cycle and binding selection, each
against the block count (log-log, with the power-law slope)."""

from __future__ import annotations

from pathlib import Path

from domains.blocks import free_order as _free_order
from domains.blocks import select_extended
from domains.blocks.optimal import select_optimal
from experiments.bench import common as cm
from icarus.infer import Inference
from icarus.knowledge import load_knowledge
from icarus.match import PerceptIndex

# Sizes and budgets: (full, quick).
INFERENCE_BLOCKS = ((7, 10, 15, 25, 35, 50, 70, 100, 200, 500, 1000), (7, 15, 30))
BINDING_BLOCKS = ((15, 25, 35, 50, 70, 100, 200, 500, 1000), (20,))  # plus the letter's size
BINDING_LETTERS = (None, ("i", "t", "u"))  # None: every shipped letter
BINDING_BUDGET_S = (2.0, 0.3)  # time per point; a point slower than it ends its curve
BIG_REPEATS = 2  # timed repeats at most beyond 100 blocks (optimal: ~0.6 s a call at 1,000)


def inference(quick: bool, repeats: int) -> dict:
    k = load_knowledge(cm.K)
    sets = {
        "letter_T": Inference([c for c in k.concepts if c.head.pred in cm.LETTER_T]),
        "shipped": Inference(k.concepts),
    }
    percepts = {n: cm.world(n).percepts() for n in INFERENCE_BLOCKS[quick]}
    times: dict[tuple[int, str], list[float]] = {}
    rows = [{"blocks": n, **{f"{name}_beliefs": len(inf.infer(p).sorted_items())
                             for name, inf in sets.items()}} for n, p in percepts.items()]
    # Round robin over sizes and concept sets: a burst of load from elsewhere on the machine
    # then hits every point alike instead of bending one part of the curve.
    for i in range(repeats):
        for n, p in percepts.items():
            for name, inf in sets.items():
                times.setdefault((n, name), []).append(cm.call(lambda i=inf, p=p: i.infer(p)))
        if (i + 1) % max(1, repeats // 3) == 0 or i + 1 == repeats:
            cm.progress("inference", f"repeat {i + 1}/{repeats} of {len(percepts)} sizes")
    for row in rows:
        for name in sets:
            cpu, wall = zip(*times[(row["blocks"], name)], strict=True)
            row[f"{name}_ms"], row[f"{name}_wall_ms"] = cm.median_ms(cpu), cm.median_ms(wall)
        cm.progress("inference", f"{row['blocks']} blocks: letter-T {row['letter_T_ms']:.3f} ms, "
                 f"shipped {row['shipped_ms']:.3f} ms")
    return {"unit": "ms CPU time per inference (one cycle); *_wall_ms: wall time",
            "repeats": repeats, "rows": rows,
            "slope": {s: cm.slope((r["blocks"], r[f"{s}_ms"]) for r in rows) for s in sets},
            "note": "letter_T = Table I's concepts plus next-on-y-axis; shipped = every "
                    "concept of blocks.lisp + letters.lisp (what a run infers)"}


def bindings(quick: bool, repeats: int) -> dict:
    """Binding selection for an underspecified letter goal, per solver, letter and block count.
    A curve stops when a point, or the next extrapolated from the last two, exceeds the budget
    (the extended solver grows steeply with blocks for the 11-cell letters)."""
    k = load_knowledge(cm.K)
    inf = Inference(k.concepts)
    concepts = {c.head.pred: c for c in k.concepts if c.head.pred.startswith("letter-")}
    wanted = BINDING_LETTERS[quick]
    letters = sorted((c.head.arity, p.removeprefix("letter-")) for p, c in concepts.items()
                     if wanted is None or p.removeprefix("letter-") in wanted)
    budget = BINDING_BUDGET_S[quick]
    sizes = sorted({n for n, _ in letters} | set(BINDING_BLOCKS[quick]))
    worlds = {}
    rows, stopped = [], []
    solvers = {
        "extended": lambda c, pi, bi, f: select_extended(c, {}, pi, bi, f, cm.TOL),
        "optimal": lambda c, pi, bi, f: select_optimal(c, {}, pi, cm.TOL, f),
    }
    # Letter by letter, size by size, the two solvers back to back on the same world (so
    # their ratio is measured under the same load); a solver's curve ends at the budget.
    for cells, letter in letters:
        c = concepts[f"letter-{letter}"]
        active = dict(solvers)
        for n in (n for n in sizes if n >= cells):
            if n not in worlds:
                pi = PerceptIndex(cm.world(n).percepts())
                bi = inf.infer(pi)
                worlds[n] = (pi, bi, _free_order(pi, bi))
            pi, bi, free = worlds[n]
            for solver, select in list(active.items()):
                times, wall, first = cm.times(
                    lambda c=c, pi=pi, bi=bi, f=free, s=select: s(c, pi, bi, f),
                    repeats if n <= cm.SMALL_WORLD else min(repeats, BIG_REPEATS), budget)
                ms = cm.median_ms(times)
                rows.append({"solver": solver, "letter": letter.upper(), "cells": cells,
                             "blocks": n, "ms": ms, "wall_ms": cm.median_ms(wall),
                             "repeats": len(times)})
                cm.progress("bindings", f"{letter.upper()} ({cells} cells), {n} blocks, {solver}: "
                         f"{ms:.3f} ms (median of {len(times)})")
                later = [m for m in sizes if m > n]
                curve = [(r["blocks"], r["ms"] / 1e3) for r in rows
                         if r["solver"] == solver and r["letter"] == letter.upper()]
                guess = cm.predict(curve, later[0]) if later else 0.0
                if later and max(first, guess) > budget:
                    stopped.append({"solver": solver, "letter": letter.upper(), "blocks": n,
                                    "not_measured": later, "predicted_next_s": guess})
                    del active[solver]
            if not active:
                break
    by_point = {(r["letter"], r["blocks"], r["solver"]): r["ms"] for r in rows}
    ratios = [{"letter": le, "blocks": n, "optimal_over_extended": by_point[(le, n, "optimal")] / ms}
              for (le, n, solver), ms in by_point.items()
              if solver == "extended" and (le, n, "optimal") in by_point]
    curves = {}
    for r in rows:
        curves.setdefault(f"{r['solver']} {r['letter']}", []).append((r["blocks"], r["ms"]))
    return {"unit": "ms CPU time per selection; wall_ms: wall time", "repeats_max": repeats,
            "budget_s": budget,
            "rows": rows, "stopped": stopped, "ratios": ratios,
            "slope": {name: cm.slope(pts) for name, pts in curves.items()},
            "note": "worlds of n blocks: the paper's partial T plus seeded random blocks; a "
                    "curve stops when a point, or the next one extrapolated from the last two "
                    "(power law), is slower than budget_s"}


def inference_rows(d: dict) -> list[tuple[str, str, str]]:
    out = []
    ns = "/".join(str(r["blocks"]) for r in d["rows"])
    for s, label in (("letter_T", "letter-T concepts"), ("shipped", "all shipped concepts")):
        out.append((f"inference per cycle, {label}", f"CPU ms at {ns} blocks",
                    " / ".join(cm.g3(r[f"{s}_ms"]) for r in d["rows"])
                    + f" ({cm.slope_text(d['slope'][s])})"))
    return out


def bindings_rows(d: dict) -> list[tuple[str, str, str]]:
    out = []
    stopped = {(s["solver"], s["letter"]): s for s in d["stopped"]}
    curves: dict = {}
    for r in d["rows"]:
        curves.setdefault((r["solver"], r["letter"], r["cells"]), []).append(r)
    for (solver, letter, cells), rs in sorted(curves.items(), key=lambda kv: kv[0][0]):
        text = ", ".join(f"{r['blocks']}: {cm.g3(r['ms'])}" for r in rs)
        text += f" ({cm.slope_text(d['slope'][f'{solver} {letter}'])})"
        if (solver, letter) in stopped:
            st = stopped[(solver, letter)]
            text += (f"; not run at {', '.join(map(str, st['not_measured']))} blocks "
                     f"(predicted {cm.g3(st['predicted_next_s'])} s or more)")
        out.append((f"binding selection, {solver}", f"{letter} ({cells} cells): CPU ms at blocks",
                    text))
    ratios: dict = {}
    for r in d["ratios"]:
        ratios.setdefault(r["letter"], []).append(r)
    for letter, rs in ratios.items():
        out.append(("binding selection, optimal / extended", f"{letter}: ratio at blocks",
                    ", ".join(f"{r['blocks']}: {cm.g3(r['optimal_over_extended'])}"
                              for r in rs)))
    return out


def inference_figures(d: dict) -> dict[str, float]:
    """Before/after figures: CPU ms per cycle by concept set and block count."""
    return {f"inference {s} {r['blocks']} blocks [ms]": r[f"{s}_ms"]
            for r in d["rows"] for s in ("letter_T", "shipped")}


def bindings_figures(d: dict) -> dict[str, float]:
    """Before/after figures: CPU ms per selection by solver, letter and block count."""
    return {f"bindings {r['solver']} {r['letter']} {r['blocks']} blocks [ms]": r["ms"]
            for r in d["rows"]}


def inference_plot(inf: dict, out: Path) -> list[str]:
    plt = cm.pyplot()
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for s, label in (("letter_T", "letter-T concepts"), ("shipped", "all shipped concepts")):
        ax.plot([r["blocks"] for r in inf["rows"]], [r[f"{s}_ms"] for r in inf["rows"]],
                "o-", label=f"{label} ({cm.slope_text(inf['slope'][s])})")
    cm.loglog(ax, "inference per cycle", "ms CPU")
    return [cm.save(fig, out / "inference.png")]


def bindings_plot(bnd: dict, out: Path) -> list[str]:
    plt = cm.pyplot()
    solvers = list(dict.fromkeys(r["solver"] for r in bnd["rows"]))
    fig, axes = plt.subplots(1, len(solvers) + 1, figsize=(6 * (len(solvers) + 1), 4.5),
                             squeeze=False)
    axes[0][1].sharey(axes[0][0])
    ratio_ax = axes[0][-1]
    ratios: dict = {}
    for r in bnd["ratios"]:
        ratios.setdefault(r["letter"], []).append(r)
    for letter, rs in ratios.items():
        ratio_ax.plot([r["blocks"] for r in rs], [r["optimal_over_extended"] for r in rs],
                      "o-", label=letter)
    ratio_ax.axhline(1.0, color="grey", lw=0.8)
    cm.loglog(ratio_ax, "optimal / extended (same world, back to back)", "ratio")
    ratio_ax.set_ylabel("CPU time ratio, medians")
    for ax, solver in zip(axes[0], solvers, strict=False):
        curves: dict = {}
        for r in bnd["rows"]:
            if r["solver"] == solver:
                curves.setdefault((r["letter"], r["cells"]), []).append(r)
        for (letter, cells), rs in curves.items():
            ax.plot([r["blocks"] for r in rs], [r["ms"] for r in rs], "o-",
                    label=f"{letter} ({cells} cells, "
                          f"{cm.slope_text(bnd['slope'][f'{solver} {letter}'])})")
        cm.loglog(ax, f"binding selection, {solver}", "ms CPU")
    return [cm.save(fig, out / "bindings.png")]
