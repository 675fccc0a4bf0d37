"""Faults x solvers: does the letter still get built, with how many extra moves and cycles?

    python experiments/faults_table.py              # kinematic, every fault x solver
    python experiments/faults_table.py --mujoco     # also MuJoCo push, slip, noise on partial_L
    python experiments/faults_table.py --noise      # completion vs noise std (kinematic)

Each row is a real run through ``pipeline.execute`` (no recording); "extra" is moves over the
fault-free partial_L run with the same solver (the unreachable layouts are partial_L with
a block or a spot out of reach). Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback
from experiments import pipeline, schema, spec

ROOT = Path(__file__).resolve().parents[1]

SOLVERS = {
    "extended": ["solver=extended"],
    "optimal": ["solver=optimal"],
    "original, grounding=name": ["solver=original", "solver.grounding=name"],
}
PARTIAL_L = [("b1", -0.05, 0.10), ("b2", 0.00, 0.10), ("b3", 0.00, 0.05), ("b4", 0.00, 0.00)]

# Out of reach: b7 (x 0.35) lies beyond reach-xmax 0.32; b8 is there to replace it.
UNREACHABLE_BLOCK = {
    "name": "unreachable_block",
    "blocks": [*PARTIAL_L, ("b5", 0.30, -0.15), ("b6", -0.30, -0.15), ("b7", 0.35, 0.15),
               ("b8", -0.35, 0.20)],
    "reach": {"xmin": -0.6, "xmax": 0.32, "ymin": -0.3, "ymax": 0.3},
}
# Out of reach: the cell x+ of b2 (0.05, 0.10), where the cheapest T would put a block.
UNREACHABLE_SPOT = {
    "name": "unreachable_spot",
    "blocks": [*PARTIAL_L, ("b5", -0.30, -0.15), ("b6", -0.40, -0.15), ("b7", -0.30, 0.20)],
    "reach": {"xmin": -0.6, "xmax": 0.03, "ymin": -0.3, "ymax": 0.3},
}

FAULTS = {  # label -> (overrides, layout: None = partial_L)
    "none": ([], None),
    "push after move 1": (["faults=push", "faults.move=1"], None),
    "push after move 2": (["faults=push", "faults.move=2"], None),
    "push at cycle 4": (["faults=push", "faults.at_cycle=4"], None),
    "slip, move 1": (["faults=slip", "faults.move=1"], None),
    "slip, 2 carries in a row": (["faults=slip", "faults.move=1", "faults.times=2"], None),
    "noise 1 mm": (["faults=noise", "faults.noise_std=0.001"], None),
    "noise 2 mm": (["faults=noise", "faults.noise_std=0.002"], None),
    "unreachable block": ([], UNREACHABLE_BLOCK),
    "unreachable spot": ([], UNREACHABLE_SPOT),
}
MUJOCO_FAULTS = ("none", "push after move 1", "slip, move 1", "noise 1 mm")
NOISE_STDS = (0.0005, 0.001, 0.0015, 0.002, 0.003, 0.004)  # [m] for --noise
NOISE_SEEDS = range(5)


def layout_yaml(layout: dict) -> str:
    lines = [f"name: {layout['name']}", "block_width: 0.05", "blocks:"]
    lines += [f"  - {{name: {n}, x: {x}, y: {y}}}" for n, x, y in layout["blocks"]]
    r = layout["reach"]
    lines.append(f"reach: {{xmin: {r['xmin']}, xmax: {r['xmax']}, ymin: {r['ymin']}, "
                 f"ymax: {r['ymax']}}}")
    return "\n".join(lines) + "\n"


def layout_overrides(layout: dict | None, tmp: Path) -> list[str]:
    """Overrides selecting a layout dict (written to ``tmp/layout/``) or partial_L."""
    if layout is None:
        return ["layout=partial_L"]
    (tmp / "layout").mkdir(exist_ok=True)
    (tmp / "layout" / f"{layout['name']}.yaml").write_text(layout_yaml(layout))
    return [f"hydra.searchpath=[file://{tmp}]", f"layout={layout['name']}"]


def run_one(overrides: list[str], out: Path, **kw) -> dict:
    """Compose ``overrides`` (a ``hydra.searchpath`` among them is honoured) and execute."""
    dirs = tuple(o.split("=", 1)[1].strip("[]") for o in overrides
                 if o.startswith("hydra.searchpath="))
    cfg = schema.compose(overrides)
    kw = {"record": False, "rrd": False, **kw}
    return pipeline.execute(spec.make_spec(cfg, dirs), out, **kw)


def table(sims: list[str], faults: dict = FAULTS, solvers: dict = SOLVERS,
          progress=print) -> list[dict]:
    rows: list[dict] = []
    base: dict[tuple, int] = {}  # (sim, solver) -> moves without a fault
    with tempfile.TemporaryDirectory(prefix="faults-table-") as d:
        tmp = Path(d)
        for sim in sims:
            for label, (fault_ov, layout) in faults.items():
                if sim == "mujoco" and label not in MUJOCO_FAULTS:
                    continue
                for sname, solver_ov in solvers.items():
                    if sim == "mujoco" and sname != "extended":
                        continue
                    ov = [f"sim={sim}", *layout_overrides(layout, tmp), *solver_ov, *fault_ov]
                    s = run_one(ov, tmp / f"run{len(rows)}")
                    if label == "none":
                        base[(sim, sname)] = s["moves"]
                    row = {"sim": sim, "fault": label, "solver": sname,
                           "completed": bool(s["success"]), "moves": s["moves"],
                           "extra": s["moves"] - base.get((sim, sname), s["moves"]),
                           "cycles": s["cycles"], "end": s["end_cause"],
                           "injected": "; ".join(describe(f) for f in s["faults_injected"])}
                    rows.append(row)
                    progress(f"{sim:9} {label:20} {sname:25} completed={row['completed']} "
                             f"moves={row['moves']} cycles={row['cycles']} end={row['end']}")
    return rows


def describe(f: dict) -> str:
    """One injected fault, short: ``push b5 4.9 cm @c3``."""
    if f["kind"] == "push":
        what = f"push {f['block']} {f['distance'] * 100:.1f} cm" if "block" in f else "push skipped"
    elif f["kind"] == "slip":
        what = f"slip {f['block']}"
    else:
        return f"noise {f['std'] * 1000:g} mm"
    return f"{what} @c{f['cycle']}"


def markdown(rows: list[dict]) -> str:
    out = ["| sim | fault | solver | completed | moves (extra) | cycles | end | injected |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        extra = f"{r['extra']:+d}" if r["fault"] != "none" else "—"
        out.append(f"| {r['sim']} | {r['fault']} | {r['solver']} | "
                   f"{'yes' if r['completed'] else 'no'} | {r['moves']} ({extra}) | "
                   f"{r['cycles']} | {r['end']} | {r['injected'] or '—'} |")
    return "\n".join(out)


def noise_sweep(progress=print) -> str:
    """Kinematic partial_L: runs completed out of len(NOISE_SEEDS) seeds, per noise std and
    solver (mean moves of the completed runs in brackets)."""
    head = ["| noise std | " + " | ".join(SOLVERS) + " |", "|---" * (len(SOLVERS) + 1) + "|"]
    lines = []
    with tempfile.TemporaryDirectory(prefix="faults-noise-") as d:
        for std in NOISE_STDS:
            cells = []
            for sname, solver_ov in SOLVERS.items():
                done = []
                for seed in NOISE_SEEDS:
                    s = run_one(["sim=kinematic", "layout=partial_L", *solver_ov, "faults=noise",
                                 f"faults.noise_std={std}", f"seed={seed}"], Path(d) / "run")
                    if s["success"]:
                        done.append(s["moves"])
                mean = f" ({sum(done) / len(done):.1f})" if done else ""
                cells.append(f"{len(done)}/{len(NOISE_SEEDS)}{mean}")
                progress(f"noise {std * 1000:.1f} mm {sname:25} {cells[-1]}")
            lines.append(f"| {std * 1000:.1f} mm | " + " | ".join(cells) + " |")
    return "\n".join(head + lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mujoco", action="store_true", help="also MuJoCo push and slip (slow)")
    ap.add_argument("--noise", action="store_true",
                    help="instead: completion vs perception noise std, seeds 0-4 (kinematic)")
    args = ap.parse_args(argv)
    progress = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    if args.noise:
        print(noise_sweep(progress))
        return 0
    sims = ["kinematic", *(["mujoco"] if args.mujoco else [])]
    print(markdown(table(sims, progress=progress)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
