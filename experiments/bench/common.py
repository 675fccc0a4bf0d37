"""What every benchmark section shares: timing, power-law slopes, the seeded block worlds,
number formatting and the log-log plot frame."""

from __future__ import annotations

import math
import random
import statistics
import sys
import time
from pathlib import Path

from domains.blocks.layout import BlockSpec, Layout, Reach, Table
from domains.blocks.world import KinematicWorld

ROOT = Path(__file__).resolve().parents[2]
K = [ROOT / "conf/knowledge" / f for f in ("blocks.lisp", "moves.lisp", "letters.lisp")]
TOL = 0.005  # [m] the interpreter's default numeric tolerance
SMALL_WORLD, SMALL_GRID = 100, (23, 11)  # up to 100 blocks: the grid (cells) of old
LETTER_T = ("holding", "hand-empty", "next-on-x-axis", "next-on-y-axis", "letter-t")


def progress(section: str, text: str) -> None:
    print(f"[{section}] {text}", file=sys.stderr, flush=True)


def call(fn) -> tuple[float, float]:
    """One call of ``fn``: (CPU time, wall time) [s]. CPU time (``time.process_time``) leaves
    out the time the process waits for a core, which a shared machine makes erratic."""
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.process_time() - c, time.perf_counter() - w


def times(fn, repeats: int, budget_s: float | None = None):
    """Warm up once (plans, caches), then up to ``repeats`` timed calls; with a budget [s],
    as many as fit in it (at least one). Returns (CPU times, wall times, warm-up wall time)."""
    first = call(fn)[1]
    if budget_s is not None:
        repeats = max(1, min(repeats, int(budget_s / max(first, 1e-9))))
    cpu, wall = zip(*(call(fn) for _ in range(repeats)), strict=True)
    return list(cpu), list(wall), first


def median_ms(values) -> float:
    return statistics.median(values) * 1e3


def slope(points) -> float | None:
    """Least-squares slope of log(time) over log(blocks): the growth exponent (1 = linear)."""
    pts = [(math.log(n), math.log(t)) for n, t in points if n > 0 and t > 0]
    if len(pts) < 2:
        return None
    mx = statistics.fmean(x for x, _ in pts)
    my = statistics.fmean(y for _, y in pts)
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    return sum((x - mx) * (y - my) for x, y in pts) / sxx if sxx else None


def predict(curve: list[tuple[int, float]], n: int) -> float:
    """Time [s] at ``n`` blocks extrapolated from the last two points of ``curve`` (power law
    through them; never below the last time)."""
    if len(curve) < 2:
        return curve[-1][1] if curve else 0.0
    (n0, t0), (n1, t1) = curve[-2:]
    k = math.log(t1 / t0) / math.log(n1 / n0) if t0 > 0 and t1 > 0 and n1 > n0 else 0.0
    return t1 * (n / n1) ** max(k, 0.0)


def world(n: int, seed: int = 1, with_t: bool = True) -> KinematicWorld:
    """n blocks: a partial T (the paper's L) plus seeded random blocks around it, on a 5 cm
    grid of 23 x 11 cells (1.1 m x 0.5 m) up to 100 blocks, beyond on one grown with n, and
    the table with it (about 6 cells a block: 1,000 blocks on 78 x 39 cells)."""
    base = [(-0.05, 0.10), (0.0, 0.10), (0.0, 0.05), (0.0, 0.0)] if with_t else []
    specs = [BlockSpec(f"b{i + 1}", x, y) for i, (x, y) in enumerate(base)]
    rng = random.Random(seed)
    if n <= SMALL_WORLD:
        nx, ny = SMALL_GRID
    else:
        nx = math.ceil(math.sqrt(6 * n))
        ny = math.ceil(nx / 2)
    cells = [(round(-0.025 * (nx - 1) + 0.05 * i + rng.uniform(-0.004, 0.004), 4),
              round(-0.025 * (ny - 1) + 0.05 * j + rng.uniform(-0.004, 0.004), 4))
             for i in range(nx) for j in range(ny)]
    rng.shuffle(cells)
    for x, y in cells:
        if len(specs) >= n:
            break
        if all(abs(x - o.x) >= 0.05 or abs(y - o.y) >= 0.05 for o in specs):
            specs.append(BlockSpec(f"b{len(specs) + 1}", x, y))
    if len(specs) < n:
        raise SystemExit(f"could not place {n} blocks")
    if n <= SMALL_WORLD:  # the table these worlds always had
        return KinematicWorld(Layout(f"bench{n}", tuple(specs)))
    hx, hy = 0.025 * nx + 0.03, 0.025 * ny + 0.03  # [m] the grid with a margin
    return KinematicWorld(Layout(f"bench{n}", tuple(specs), table=Table(-hx, hx, -hy, hy),
                                 reach=Reach(-hx, hx, -hy, hy)))


# -- formatting ----------------------------------------------------------------------------
def g3(v: float) -> str:
    """3 significant figures, no exponent for the ranges here."""
    if v == 0:
        return "0"
    digits = max(0, 2 - int(math.floor(math.log10(abs(v)))))
    return f"{v:.{digits}f}"


def slope_text(s: float | None) -> str:
    return f"slope {s:.2f}" if s is not None else "slope n/a"


def mb(b: float) -> str:
    return f"{b / 1e6:.2f} MB" if b >= 1e5 else f"{b / 1e3:.1f} KB"


def markdown(rows, header=("benchmark", "case", "result")) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


# -- plots ---------------------------------------------------------------------------------
def pyplot():
    """matplotlib's pyplot on the Agg backend (deferred: only the plots need it)."""
    # deferred: matplotlib (heavy), only when a figure is drawn
    import matplotlib

    matplotlib.use("Agg")
    # deferred: matplotlib (heavy), only when a figure is drawn
    import matplotlib.pyplot as plt

    return plt


def loglog(ax, title: str, unit: str) -> None:
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("blocks on the table")
    ax.set_ylabel(f"time [{unit}], median")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)


def save(fig, path: Path) -> str:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
    return path.name
