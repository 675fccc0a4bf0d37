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

Core timings (inference, bindings, kinematic episodes) are CPU time (``time.process_time``;
wall time too in the JSON): on a shared machine it does not count the waits for a core.
The full run (DIR defaults to recordings/benchmark/) runs each section in its own process
(so its peak memory, ``ru_maxrss``, is its own), prints progress to stderr and the table to
stdout. ``--quick``: few repeats and small sizes (one short MuJoCo episode) for the tests.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import random
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from domains.blocks import DOMAIN as BLOCKS  # noqa: E402
from domains.blocks import free_order as _free_order  # noqa: E402
from domains.blocks import select_extended  # noqa: E402
from domains.blocks.layout import BlockSpec, Layout, from_mapping  # noqa: E402
from domains.blocks.optimal import select_optimal  # noqa: E402
from domains.blocks.world import KinematicWorld  # noqa: E402
from experiments.paths import recordings_dir  # noqa: E402
from icarus.agent import Agent, AgentConfig, SolverConfig  # noqa: E402
from icarus.infer import Inference  # noqa: E402
from icarus.knowledge import load_knowledge, parse_goal  # noqa: E402
from icarus.match import PerceptIndex  # noqa: E402
from icarus.runner import run_episode  # noqa: E402

K = [ROOT / "conf/knowledge" / f for f in ("blocks.lisp", "moves.lisp", "letters.lisp")]
DEFAULT_OUT = recordings_dir() / "benchmark"
TOL = 0.005  # [m] the interpreter's default numeric tolerance

# Sizes, repeats and pairs: (full, quick).
INFERENCE_BLOCKS = ((7, 10, 15, 25, 35, 50, 70, 100), (7, 15, 30))
BINDING_BLOCKS = ((15, 25, 35, 50, 70, 100), (20,))  # plus the letter's own size
BINDING_LETTERS = (None, ("i", "t", "u"))  # None: every shipped letter
BINDING_BUDGET_S = (2.0, 0.3)  # time per point; a point slower than it ends its curve
REPEATS = {"inference": (21, 3), "bindings": (11, 3), "episode": (21, 3), "mujoco": (3, 1)}
# (sim, pairs): a kinematic episode is ~30 ms, so it takes more pairs for a stable ratio.
RECORDING_SIMS = ((("kinematic", 9), ("mujoco", 5)), (("kinematic", 1),))


def progress(section: str, text: str) -> None:
    print(f"[{section}] {text}", file=sys.stderr, flush=True)


def _call(fn) -> tuple[float, float]:
    """One call of ``fn``: (CPU time, wall time) [s]. CPU time (``time.process_time``) leaves
    out the time the process waits for a core, which a shared machine makes erratic."""
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.process_time() - c, time.perf_counter() - w


def _times(fn, repeats: int, budget_s: float | None = None):
    """Warm up once (plans, caches), then up to ``repeats`` timed calls; with a budget [s],
    as many as fit in it (at least one). Returns (CPU times, wall times, warm-up wall time)."""
    first = _call(fn)[1]
    if budget_s is not None:
        repeats = max(1, min(repeats, int(budget_s / max(first, 1e-9))))
    cpu, wall = zip(*(_call(fn) for _ in range(repeats)), strict=True)
    return list(cpu), list(wall), first


def _median_ms(times) -> float:
    return statistics.median(times) * 1e3


def slope(points) -> float | None:
    """Least-squares slope of log(time) over log(blocks): the growth exponent (1 = linear)."""
    pts = [(math.log(n), math.log(t)) for n, t in points if n > 0 and t > 0]
    if len(pts) < 2:
        return None
    mx = statistics.fmean(x for x, _ in pts)
    my = statistics.fmean(y for _, y in pts)
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    return sum((x - mx) * (y - my) for x, y in pts) / sxx if sxx else None


def _predict(curve: list[tuple[int, float]], n: int) -> float:
    """Time [s] at ``n`` blocks extrapolated from the last two points of ``curve`` (power law
    through them; never below the last time)."""
    if len(curve) < 2:
        return curve[-1][1] if curve else 0.0
    (n0, t0), (n1, t1) = curve[-2:]
    k = math.log(t1 / t0) / math.log(n1 / n0) if t0 > 0 and t1 > 0 and n1 > n0 else 0.0
    return t1 * (n / n1) ** max(k, 0.0)


def _world(n: int, seed: int = 1, with_t: bool = True) -> KinematicWorld:
    """n blocks: a partial T (the paper's L) plus seeded random blocks around it."""
    base = [(-0.05, 0.10), (0.0, 0.10), (0.0, 0.05), (0.0, 0.0)] if with_t else []
    specs = [BlockSpec(f"b{i + 1}", x, y) for i, (x, y) in enumerate(base)]
    rng = random.Random(seed)
    cells = [(round(-0.55 + 0.05 * i + rng.uniform(-0.004, 0.004), 4),
              round(-0.25 + 0.05 * j + rng.uniform(-0.004, 0.004), 4))
             for i in range(23) for j in range(11)]
    rng.shuffle(cells)
    for x, y in cells:
        if len(specs) >= n:
            break
        if all(abs(x - o.x) >= 0.05 or abs(y - o.y) >= 0.05 for o in specs):
            specs.append(BlockSpec(f"b{len(specs) + 1}", x, y))
    if len(specs) < n:
        raise SystemExit(f"could not place {n} blocks")
    return KinematicWorld(Layout(f"bench{n}", tuple(specs)))


LETTER_T = ("holding", "hand-empty", "next-on-x-axis", "next-on-y-axis", "letter-t")


# -- sections: each returns JSON-able data -------------------------------------------------
def inference(quick: bool, repeats: int) -> dict:
    k = load_knowledge(K)
    sets = {
        "letter_T": Inference([c for c in k.concepts if c.head.pred in LETTER_T]),
        "shipped": Inference(k.concepts),
    }
    percepts = {n: _world(n).percepts() for n in INFERENCE_BLOCKS[quick]}
    times: dict[tuple[int, str], list[float]] = {}
    rows = [{"blocks": n, **{f"{name}_beliefs": len(inf.infer(p).sorted_items())
                             for name, inf in sets.items()}} for n, p in percepts.items()]
    # Round robin over sizes and concept sets: a burst of load from elsewhere on the machine
    # then hits every point alike instead of bending one part of the curve.
    for i in range(repeats):
        for n, p in percepts.items():
            for name, inf in sets.items():
                times.setdefault((n, name), []).append(_call(lambda i=inf, p=p: i.infer(p)))
        if (i + 1) % max(1, repeats // 3) == 0 or i + 1 == repeats:
            progress("inference", f"repeat {i + 1}/{repeats} of {len(percepts)} sizes")
    for row in rows:
        for name in sets:
            cpu, wall = zip(*times[(row["blocks"], name)], strict=True)
            row[f"{name}_ms"], row[f"{name}_wall_ms"] = _median_ms(cpu), _median_ms(wall)
        progress("inference", f"{row['blocks']} blocks: letter-T {row['letter_T_ms']:.3f} ms, "
                 f"shipped {row['shipped_ms']:.3f} ms")
    return {"unit": "ms CPU time per inference (one cycle); *_wall_ms: wall time",
            "repeats": repeats, "rows": rows,
            "slope": {s: slope((r["blocks"], r[f"{s}_ms"]) for r in rows) for s in sets},
            "note": "letter_T = Table I's concepts plus next-on-y-axis; shipped = every "
                    "concept of blocks.lisp + letters.lisp (what a run infers)"}


def bindings(quick: bool, repeats: int) -> dict:
    """Binding selection for an underspecified letter goal, per solver, letter and block count.
    A curve stops when a point, or the next extrapolated from the last two, exceeds the budget
    (the extended solver grows steeply with blocks for the 11-cell letters)."""
    k = load_knowledge(K)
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
        "extended": lambda c, pi, bi, f: select_extended(c, {}, pi, bi, f, TOL),
        "optimal": lambda c, pi, bi, f: select_optimal(c, {}, pi, TOL, f),
    }
    # Letter by letter, size by size, the two solvers back to back on the same world (so
    # their ratio is measured under the same load); a solver's curve ends at the budget.
    for cells, letter in letters:
        c = concepts[f"letter-{letter}"]
        active = dict(solvers)
        for n in (n for n in sizes if n >= cells):
            if n not in worlds:
                pi = PerceptIndex(_world(n).percepts())
                bi = inf.infer(pi)
                worlds[n] = (pi, bi, _free_order(pi, bi))
            pi, bi, free = worlds[n]
            for solver, select in list(active.items()):
                times, wall, first = _times(
                    lambda c=c, pi=pi, bi=bi, f=free, s=select: s(c, pi, bi, f), repeats, budget)
                ms = _median_ms(times)
                rows.append({"solver": solver, "letter": letter.upper(), "cells": cells,
                             "blocks": n, "ms": ms, "wall_ms": _median_ms(wall),
                             "repeats": len(times)})
                progress("bindings", f"{letter.upper()} ({cells} cells), {n} blocks, {solver}: "
                         f"{ms:.3f} ms (median of {len(times)})")
                later = [m for m in sizes if m > n]
                curve = [(r["blocks"], r["ms"] / 1e3) for r in rows
                         if r["solver"] == solver and r["letter"] == letter.upper()]
                guess = _predict(curve, later[0]) if later else 0.0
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
            "slope": {name: slope(pts) for name, pts in curves.items()},
            "note": "worlds of n blocks: the paper's partial T plus seeded random blocks; a "
                    "curve stops when a point, or the next one extrapolated from the last two "
                    "(power law), is slower than budget_s"}


def episode(quick: bool, repeats: int) -> dict:
    import yaml

    k = load_knowledge(K)
    lay = from_mapping(yaml.safe_load((ROOT / "conf/layout/partial_L.yaml").read_text()))
    goal = parse_goal("(letter-t ?b1 ?b2 ?b3 ?b4 ?b5 ?b6 ?b7)")
    rows = []
    for variant, grounding in (("extended", "none"), ("optimal", "none"), ("original", "name")):
        out = {}

        def run(v=variant, g=grounding, out=out):
            a = Agent(k, goal, AgentConfig(SolverConfig(v, g)), BLOCKS)
            for _ in run_episode(a, KinematicWorld(lay), 400):
                pass
            out["a"] = a

        cpu, wall, _ = _times(run, repeats)
        ms = _median_ms(cpu)
        a = out["a"]
        rows.append({"solver": variant, "grounding": grounding, "ms": ms,
                     "wall_ms": _median_ms(wall),
                     "episodes_per_s": 1e3 / ms, "moves": a.moves, "cycles": a.cycle,
                     "ms_per_cycle": ms / a.cycle, "success": bool(a.success)})
        progress("episode", f"{variant} grounding={grounding}: {ms:.2f} ms "
                 f"({1e3 / ms:.1f} episodes/s)")
    return {"layout": "partial_L", "repeats": repeats, "rows": rows,
            "unit": "ms CPU time per episode (agent + kinematic world); wall_ms: wall time"}


def mujoco(quick: bool, repeats: int) -> dict:
    from robot.benchmark import EPISODE_FIELDS, episode_row
    from robot.letters import partial_l, run

    layout = partial_l()
    runs = []
    for i in range(repeats):
        c0 = time.process_time()
        e = run("t", layout, "mujoco")
        cpu = time.process_time() - c0
        if not e.success:
            raise RuntimeError(f"MuJoCo partial_L episode {i + 1} failed: {e.failure_reason}")
        runs.append(dict(episode_row(e), cpu_s=cpu, moves=e.moves, cycles=e.cycles))
        progress("mujoco", f"episode {i + 1}/{repeats}: wall {e.wall:.2f} s, sim "
                 f"{e.sim_time:.1f} s, RTF {e.rtf:.1f}")
    median = {f: statistics.median(r[f] for r in runs) for f in (*EPISODE_FIELDS, "cpu_s")}
    share = {f: median[f] / median["wall_s"] for f in ("physics_s", "ik_s", "cognition_s",
                                                       "other_s")}
    return {"layout": "partial_L", "letter": "T", "repeats": repeats, "runs": runs,
            "median": median, "share_of_wall": share,
            "note": "times [s] are wall time (rtf = sim_s / wall_s); cpu_s = CPU time of the "
                    "whole call, world construction included"}


def recording(quick: bool, repeats: int) -> dict:
    from experiments.bench_recording import bench

    rows = [bench(sim, repeats or pairs, ["layout=partial_L"],
                  lambda t: progress("recording", t)) for sim, pairs in RECORDING_SIMS[quick]]
    return {"layout": "partial_L", "rows": rows,
            "note": "ratio = median over interleaved off/on pairs of on/off episode wall "
                    "time (writing run.mcap); cpu_ratio the same for CPU time, setup "
                    "included; times are medians; run.rrd is derived after the episode (rrd_s)"}


def moves(quick: bool, repeats: int) -> dict:
    """Move counts of the solver variants on the shipped layouts and letters (kinematic)."""
    import yaml

    k = load_knowledge(K)
    goal_t = "(letter-t ?b1 ?b2 ?b3 ?b4 ?b5 ?b6 ?b7)"

    def count(lay, goal, variant, grounding="none", seed=0):
        a = Agent(k, parse_goal(goal), AgentConfig(SolverConfig(variant, grounding, seed)), BLOCKS)
        for _ in run_episode(a, KinematicWorld(lay), 800):
            pass
        return a.moves if a.success else "fail"

    def lay_of(name, **gen):
        data = yaml.safe_load((ROOT / "conf/layout" / f"{name}.yaml").read_text())
        if gen:
            data["generator"] = {**data["generator"], **gen}
        return from_mapping(data, name)

    layouts = [("partial_L", lay_of("partial_L")), ("complete_T", lay_of("complete_T")),
               ("scattered (7)", lay_of("scattered"))]
    layouts += [(f"random (7, seed {s})", lay_of("random", seed=s)) for s in range(5)]
    variants = (("extended", "none"), ("optimal", "none"), ("original", "none"),
                ("original", "name"), ("original", "random"))
    t_rows = []
    for name, lay in layouts:
        t_rows.append({"layout": name, **{f"{v}/{g}": count(lay, goal_t, v, g)
                                          for v, g in variants}})
        progress("moves", f"T on {name}")
    letters = sorted((c.head.pred, c.head.arity) for c in k.concepts
                     if c.head.pred.startswith("letter-"))
    l_rows = []
    for pred, n in letters:
        lay = lay_of("scattered", count=n)
        goal = f"({pred} " + " ".join(f"?x{i}" for i in range(1, n + 1)) + ")"
        l_rows.append({"letter": pred, "blocks": n, **{
            f"{v}/{g}": count(lay, goal, v, g)
            for v, g in (("extended", "none"), ("optimal", "none"), ("original", "name"))}})
        progress("moves", f"{pred} from scattered")
    return {"letter_t": t_rows, "letters": l_rows,
            "note": "fail = run ended unsuccessful; original/none = the underspecified goal"}


def grasp(quick: bool, repeats: int) -> dict:
    from experiments.bench_grasp import section  # MuJoCo: imported only when run

    return section(quick, repeats)


SECTIONS = {"inference": inference, "bindings": bindings, "episode": episode, "mujoco": mujoco,
            "recording": recording, "moves": moves, "grasp": grasp}


# -- formatting ----------------------------------------------------------------------------
def _g(v: float) -> str:
    """3 significant figures, no exponent for the ranges here."""
    if v == 0:
        return "0"
    digits = max(0, 2 - int(math.floor(math.log10(abs(v)))))
    return f"{v:.{digits}f}"


def _slope_text(s: float | None) -> str:
    return f"slope {s:.2f}" if s is not None else "slope n/a"


def _mb(b: float) -> str:
    return f"{b / 1e6:.2f} MB" if b >= 1e5 else f"{b / 1e3:.1f} KB"


def table_rows(name: str, d: dict) -> list[tuple[str, str, str]]:
    """(benchmark, case, result) rows of one section's data."""
    out = []
    if name == "inference":
        ns = "/".join(str(r["blocks"]) for r in d["rows"])
        for s, label in (("letter_T", "letter-T concepts"), ("shipped", "all shipped concepts")):
            out.append((f"inference per cycle, {label}", f"CPU ms at {ns} blocks",
                        " / ".join(_g(r[f"{s}_ms"]) for r in d["rows"])
                        + f" ({_slope_text(d['slope'][s])})"))
    elif name == "bindings":
        stopped = {(s["solver"], s["letter"]): s for s in d["stopped"]}
        curves: dict = {}
        for r in d["rows"]:
            curves.setdefault((r["solver"], r["letter"], r["cells"]), []).append(r)
        for (solver, letter, cells), rs in sorted(curves.items(), key=lambda kv: kv[0][0]):
            text = ", ".join(f"{r['blocks']}: {_g(r['ms'])}" for r in rs)
            text += f" ({_slope_text(d['slope'][f'{solver} {letter}'])})"
            if (solver, letter) in stopped:
                st = stopped[(solver, letter)]
                text += (f"; not run at {', '.join(map(str, st['not_measured']))} blocks "
                         f"(predicted {_g(st['predicted_next_s'])} s or more)")
            out.append((f"binding selection, {solver}", f"{letter} ({cells} cells): CPU ms at blocks",
                        text))
        ratios: dict = {}
        for r in d["ratios"]:
            ratios.setdefault(r["letter"], []).append(r)
        for letter, rs in ratios.items():
            out.append(("binding selection, optimal / extended", f"{letter}: ratio at blocks",
                        ", ".join(f"{r['blocks']}: {_g(r['optimal_over_extended'])}"
                                  for r in rs)))
    elif name == "episode":
        for r in d["rows"]:
            g = "" if r["grounding"] == "none" else f", grounding={r['grounding']}"
            out.append(("kinematic episode, partial_L", f"{r['solver']}{g}",
                        f"{r['episodes_per_s']:.1f} episodes/s ({_g(r['ms'])} CPU ms, {r['moves']} "
                        f"moves, {r['cycles']} cycles, {_g(r['ms_per_cycle'])} ms/cycle)"))
    elif name == "mujoco":
        m, s = d["median"], d["share_of_wall"]
        out.append(("MuJoCo episode, partial_L", f"median of {d['repeats']}",
                    f"{m['wall_s']:.2f} s wall for {m['sim_s']:.1f} s sim, RTF {m['rtf']:.1f} "
                    f"(build {m['build_s']:.2f} s; CPU {m['cpu_s']:.2f} s with the build)"))
        out.append(("MuJoCo episode, partial_L", "split of wall",
                    ", ".join(f"{label} {100 * s[f]:.0f} %" for f, label in (
                        ("physics_s", "physics"), ("ik_s", "IK"), ("cognition_s", "cognition"),
                        ("other_s", "other")))))
    elif name == "recording":
        for r in d["rows"]:
            out.append((f"recording, {r['sim']} partial_L", f"on/off, {r['repeat']} pairs",
                        f"x{r['ratio']:.2f} episode wall ({r['off_s']:.3f} s -> "
                        f"{r['on_s']:.3f} s), x{r['cpu_ratio']:.2f} CPU with setup "
                        f"({r['cpu_off_s']:.3f} s -> {r['cpu_on_s']:.3f} s)"))
            out.append((f"recording, {r['sim']} partial_L", "bytes per run",
                        f"run.mcap {_mb(r['mcap_bytes'])}, run.rrd {_mb(r['rrd_bytes'])} "
                        f"(derived in {r['rrd_s']:.2f} s)"))
    elif name == "moves":
        keys = [k for k in d["letter_t"][0] if k != "layout"]
        for key in keys:
            fixed = [r for r in d["letter_t"] if not r["layout"].startswith("random")]
            rand = [r for r in d["letter_t"] if r["layout"].startswith("random")]
            text = ", ".join(f"{r['layout']} {r[key]}" for r in fixed)
            if rand:
                text += f", random (7, seeds 0-{len(rand) - 1}) " + "/".join(
                    str(r[key]) for r in rand)
            out.append(("moves, T (kinematic)", _variant(key), text))
        keys = [k for k in d["letters"][0] if k not in ("letter", "blocks")]
        for key in keys:
            out.append(("moves, letters from scattered", _variant(key),
                        ", ".join(f"{r['letter'].removeprefix('letter-').upper()} {r[key]}"
                                  for r in d["letters"])))
    return out


def _variant(key: str) -> str:
    """``original/name`` -> ``original, grounding=name``; ``original/none`` -> underspecified."""
    solver, grounding = key.split("/")
    if grounding != "none":
        return f"{solver}, grounding={grounding}"
    return "original (underspecified goal)" if solver == "original" else solver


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


def markdown(rows) -> str:
    lines = ["| benchmark | case | result |", "|---|---|---|"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    return "\n".join(lines)


# -- plots ---------------------------------------------------------------------------------
def plots(data: dict, out: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    inf = data["sections"].get("inference")
    if inf and "rows" in inf:
        fig, ax = plt.subplots(figsize=(6, 4.5))
        for s, label in (("letter_T", "letter-T concepts"), ("shipped", "all shipped concepts")):
            ax.plot([r["blocks"] for r in inf["rows"]], [r[f"{s}_ms"] for r in inf["rows"]],
                    "o-", label=f"{label} ({_slope_text(inf['slope'][s])})")
        _loglog(ax, "inference per cycle", "ms CPU")
        written.append(_save(fig, out / "inference.png"))
    bnd = data["sections"].get("bindings")
    if bnd and "rows" in bnd:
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
        _loglog(ratio_ax, "optimal / extended (same world, back to back)", "ratio")
        ratio_ax.set_ylabel("CPU time ratio, medians")
        for ax, solver in zip(axes[0], solvers, strict=False):
            curves: dict = {}
            for r in bnd["rows"]:
                if r["solver"] == solver:
                    curves.setdefault((r["letter"], r["cells"]), []).append(r)
            for (letter, cells), rs in curves.items():
                ax.plot([r["blocks"] for r in rs], [r["ms"] for r in rs], "o-",
                        label=f"{letter} ({cells} cells, "
                              f"{_slope_text(bnd['slope'][f'{solver} {letter}'])})")
            _loglog(ax, f"binding selection, {solver}", "ms CPU")
        written.append(_save(fig, out / "bindings.png"))
    return written


def _loglog(ax, title: str, unit: str) -> None:
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("blocks on the table")
    ax.set_ylabel(f"time [{unit}], median")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)


def _save(fig, path: Path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return path.name


# -- machine, processes, main --------------------------------------------------------------
def machine() -> dict:
    """What the figures are attributable to (not part of any run)."""
    import importlib.metadata as md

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


def run_section(name: str, quick: bool, repeats: int | None) -> dict:
    """Run one section here; its data plus wall time and this process's peak memory."""
    base = _maxrss_mb()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    t = time.perf_counter()
    default = REPEATS[name][quick] if name in REPEATS else None
    data = SECTIONS[name](quick, repeats or default)
    data["wall_s"] = time.perf_counter() - t
    data["load_average_1min"] = {"start": load, "end": os.getloadavg()[0] if load is not None
                                 else None}
    peak = _maxrss_mb()
    data["memory"] = {"maxrss_mb": peak, "work_mb": peak - base,
                      "what": "ru_maxrss of the section's own process (peak resident set, "
                              "interpreter and libraries included); work_mb = peak minus the "
                              "high-water mark after the imports"}
    return data


def run_all(quick: bool, repeats: int | None, out: Path) -> int:
    started = time.time()
    t0 = time.perf_counter()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"error: --out {out}: cannot create the output directory ({exc.strerror})",
              file=sys.stderr)
        return 1
    data = {"started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(started)),
            "quick": quick, "machine": machine(), "sections": {}}
    failed = []
    names = list(SECTIONS)
    for i, name in enumerate(names):
        progress("benchmark", f"section {i + 1}/{len(names)}: {name} "
                 f"({time.perf_counter() - t0:.0f} s so far)")
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"{name}.json"
            cmd = [sys.executable, str(Path(__file__).resolve()), name, "--json", str(path)]
            cmd += ["--quick"] if quick else []
            cmd += ["--repeats", str(repeats)] if repeats else []
            r = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL)
            if r.returncode != 0 or not path.exists():
                failed.append(name)
                data["sections"][name] = {"error": f"exit status {r.returncode}"}
                continue
            data["sections"][name] = json.loads(path.read_text())
    data["duration_s"] = time.perf_counter() - t0
    rows = [row for name, sec in data["sections"].items() if "error" not in sec
            for row in table_rows(name, sec)]
    rows += memory_rows(data["sections"])
    data["table"] = markdown(rows)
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
    print(f"wrote {out / 'benchmark.json'} and {', '.join(data['plots'])}")
    for name in failed:
        print(f"error: section {name} failed (see its output above)", file=sys.stderr)
    return 1 if failed else 0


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
    a = p.parse_args(argv)
    if a.repeats is not None and a.repeats < 1:
        p.error("--repeats must be at least 1")
    if a.what == "all":
        return run_all(a.quick, a.repeats, a.out)
    data = run_section(a.what, a.quick, a.repeats)
    if a.json is not None:
        a.json.write_text(json.dumps(data) + "\n")
    elif a.what == "moves":
        print(moves_tables(data))
    else:
        print(markdown(table_rows(a.what, data) + memory_rows({a.what: data})))
    return 0


def moves_tables(d: dict) -> str:
    """The two move-count tables of the README."""
    lines = ["moves for the T (fail = run ended unsuccessful; original = underspecified goal)",
             "| layout | extended | optimal | original | original, grounding=name "
             "| original, grounding=random (seed 0) |", "|---|---|---|---|---|---|"]
    lines += ["| " + " | ".join(str(v) for v in r.values()) + " |" for r in d["letter_t"]]
    lines += ["", "| letter from scattered | blocks | extended | optimal | original, "
              "grounding=name |", "|---|---|---|---|---|"]
    lines += ["| " + " | ".join(str(v) for v in r.values()) + " |" for r in d["letters"]]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
