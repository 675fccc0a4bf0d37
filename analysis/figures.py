"""Figures for a paper, from the analysis' tables (nothing is read or run here).

Every figure is written twice, ``NAME.pdf`` (vector) and ``NAME.png`` (``DPI`` dots per inch),
at a fixed size in inches (``SIZES``; a two-column paper's full width is about 7 in), with the
solvers' human labels, every bar labelled with its value (a zero is drawn as a marker with
``0``, a solver without a successful run as ``fails`` at its bar position), the number of runs
stated, and the legend outside the axes. :func:`overlaps` lists the texts that collide (tick
labels, bar labels, title, legend) and legend boxes over bars; the tests call it on every
figure.
"""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from . import tables

DPI = 300
FONT = 8  # [pt]
SIZES = {"moves": (7.0, 3.2), "gap_random": (7.0, 3.0), "learning": (7.0, 3.4)}  # [in]
FORMATS = ("pdf", "png")
COLORS = {"original": "#b0b0b0", "original-name": "#6f8fbf", "original-random": "#9fb9df",
          "extended": "#d9822b", "optimal": "#3f8f5f"}
OTHER_COLORS = ["#8c6bb1", "#c44e52", "#55a868", "#64b5cd", "#ccb974"]


def plt():
    # deferred: matplotlib (heavy): only when a figure is drawn
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as pyplot  # deferred: after choosing the Agg backend

    pyplot.rcParams.update({"font.size": FONT, "axes.titlesize": FONT + 1,
                            "legend.fontsize": FONT - 0.5, "pdf.fonttype": 42,
                            "svg.fonttype": "none", "axes.spines.top": False,
                            "axes.spines.right": False})
    return pyplot


def color(solver: str, i: int) -> str:
    return COLORS.get(solver, OTHER_COLORS[i % len(OTHER_COLORS)])


def save(fig, stem: Path) -> list[Path]:
    """``stem.pdf`` and ``stem.png`` at the figure's size (no tight crop: the size is fixed)."""
    out = []
    for ext in FORMATS:
        p = stem.with_suffix("." + ext)
        fig.savefig(p, dpi=DPI, metadata={"CreationDate": None} if ext == "pdf" else None)
        out.append(p)
    plt().close(fig)
    return out


def write(fig, stem: Path) -> list[Path]:
    """Save ``fig`` (see :func:`save`), or with no figure (no data) remove a stale one."""
    remove(stem)
    return save(fig, stem) if fig is not None else []


def remove(stem: Path) -> None:
    for ext in FORMATS:
        stem.with_suffix("." + ext).unlink(missing_ok=True)


# -- drawing helpers -----------------------------------------------------------------------------
def bar_texts(ax, xs, heights, texts, top: float, above=None) -> None:
    """A label above each bar (vertical, so narrow bars keep them apart), or above its
    whisker (``above``: the whisker's top); a zero-height bar gets a marker on the axis, a
    missing one (``nan``) its text alone at the bar position."""
    pad = 0.015 * top
    above = above or [math.nan] * len(xs)
    for x, h, t, a in zip(xs, heights, texts, above, strict=True):
        if t is None:
            continue
        missing = h is None or math.isnan(h)
        y = 0.0 if missing else float(h)
        if y == 0 and not missing:
            ax.plot([x], [0], marker="D", ms=3.5, color="black", clip_on=False, zorder=4
                    )[0].set_in_layout(False)
        y = max(y, 0.0 if math.isnan(a) else a)
        ax.text(x, y + pad * (2.5 if y == 0 else 1), t, ha="center", va="bottom",
                rotation=90, fontsize=FONT - 1.5, zorder=5).set_in_layout(False)


def legend_below(fig, ax, handles=None, labels=None, ncol: int | None = None):
    h, lab = (handles, labels) if handles is not None else ax.get_legend_handles_labels()
    return fig.legend(h, lab, loc="outside lower center", ncol=ncol or min(len(lab), 5),
                      frameon=False)


def fit_top(fig, ax) -> None:
    """Raise the y limit until every label drawn in the axes ends below its top (the labels
    are kept out of the layout, so the axes keep their size)."""
    for _ in range(3):
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        inv = ax.transData.inverted()
        tops = [inv.transform((0, t.get_window_extent(r).y1))[1] for t in ax.texts]
        lo, hi = ax.get_ylim()
        if not tops or max(tops) <= hi:
            return
        ax.set_ylim(lo, lo + (max(tops) - lo) * 1.04)


def fit_ticks(fig, ax) -> None:
    """Tick labels that would collide are turned (30°, then 60°, then 90°, anchored at their
    tick) until they are apart."""
    for angle in (0, 30, 60, 90):
        if angle:
            for t in ax.get_xticklabels():
                t.set(rotation=angle, ha="right", rotation_mode="anchor")
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        boxes = [_corners(t, r) for t in ax.get_xticklabels() if t.get_text()]
        if not any(_collide(a, b) for a, b in zip(boxes, boxes[1:], strict=False)):
            return


def _headroom(ax, top: float, factor: float = 1.45) -> float:
    """Room above the highest bar for its vertical label; returns the new top."""
    top = max(top, 1.0) * factor
    ax.set_ylim(0, top)
    return top


# -- the figures ---------------------------------------------------------------------------------
def plot_moves(moves: pd.DataFrame, stem: Path) -> list[Path]:
    """``moves.pdf``/``.png`` (:func:`draw_moves`); nothing when no run succeeded."""
    return write(draw_moves(moves), stem)


def draw_moves(moves: pd.DataFrame):
    """Grouped bars: layouts on x, one bar per solver = mean moves of its successful runs,
    whiskers min..max; labels ``mean`` or ``mean (s/n)``; ``fails (k/n)`` where none succeeded."""
    if moves.empty or moves["successes"].sum() == 0:
        return None
    p = plt()
    rows = [c for c in ("layout", "faults") if c in moves.columns]
    groups = list(moves.groupby(rows, sort=False))
    solvers = tables.solvers_in_order(moves["solver"])
    width = 0.8 / len(solvers)
    fig, ax = p.subplots(figsize=SIZES["moves"], layout="constrained")
    top = float(moves["max_moves"].max())
    top = _headroom(ax, top if not math.isnan(top) else 1.0, 1.3)
    for i, s in enumerate(solvers):
        xs, hs, lo, hi, texts = [], [], [], [], []
        for j, (_, g) in enumerate(groups):
            r = g[g["solver"] == s]
            if r.empty:
                continue
            r = r.iloc[0]
            x = j + (i - (len(solvers) - 1) / 2) * width
            mean = float(r["mean_moves"]) if r["successes"] else math.nan
            xs.append(x), hs.append(mean)
            lo.append(0 if math.isnan(mean) else mean - float(r["min_moves"]))
            hi.append(0 if math.isnan(mean) else float(r["max_moves"]) - mean)
            texts.append(_bar_text(r))
        ax.bar(xs, [0 if math.isnan(h) else h for h in hs], width * 0.92, label=tables.label(s),
               color=color(s, i), edgecolor="black", linewidth=0.4,
               yerr=[lo, hi] if any(lo) or any(hi) else None, capsize=2,
               error_kw={"elinewidth": 0.6, "capthick": 0.6})
        failed = [x for x, h in zip(xs, hs, strict=True) if math.isnan(h)]
        if failed:  # a solver without a successful run: a cross in its colour, on the axis
            ax.plot(failed, [0] * len(failed), ls="none", marker="X", ms=5,
                    color=color(s, i), markeredgecolor="black", markeredgewidth=0.4,
                    clip_on=False, zorder=4)[0].set_in_layout(False)
        bar_texts(ax, xs, hs, texts, top, [h + e for h, e in zip(hs, hi, strict=True)])
    ax.set_xticks(range(len(groups)))
    ax.set_xticklabels([_group_label(g) for _, g in groups])
    ax.set_xlim(-0.5, len(groups) - 0.5)
    fit_ticks(fig, ax)
    ax.set_ylabel("moves")
    ax.set_title("Moves to build the letter (bar: mean of the successful runs, "
                 "whiskers: min–max)", loc="left")
    legend_below(fig, ax)
    fit_top(fig, ax)
    return fig


def _bar_text(r) -> str:
    n, s = int(r["runs"]), int(r["successes"])
    if s == 0:
        return f"fails ({int(r['failures'])}/{n})" if r["failures"] else f"broken ({n}/{n})"
    v = tables.number(float(r["mean_moves"]))
    return v if s == n else f"{v} ({s}/{n})"


def _group_label(g: pd.DataFrame) -> str:
    r = g.iloc[0]
    ns = sorted(set(int(n) for n in g["runs"]))
    n = f"n={ns[0]}" if len(ns) == 1 else f"n={ns[0]}–{ns[-1]}"
    head = tables.layout_label({"layout": r["layout"], "layouts": g["layouts"].max(),
                                "blocks_min": g["blocks_min"].min(),
                                "blocks_max": g["blocks_max"].max()})
    name, _, rest = head.partition(" (")
    faults = f"\n{r['faults']}" if "faults" in g.columns and r["faults"] != "none" else ""
    return f"{name}{faults}\n({rest}\n{n} per solver"


def plot_gaps(pairs: pd.DataFrame, stem: Path) -> list[Path]:
    """``gap_random.pdf``/``.png`` (:func:`draw_gaps`); nothing without random layouts."""
    return write(draw_gaps(pairs), stem)


def draw_gaps(pairs: pd.DataFrame):
    """Over random layouts: per solver, how many layouts had gap 0, 1, ... moves above
    ``optimal``, and how many failed where ``optimal`` succeeded; every count labelled."""
    dist = tables.gap_distribution(pairs)
    if dist.empty:
        return None
    p = plt()
    cats = [c for c in dist.columns if c != "solver"]
    solvers = list(dist["solver"])
    width = 0.8 / len(solvers)
    fig, ax = p.subplots(figsize=SIZES["gap_random"], layout="constrained")
    top = _headroom(ax, float(dist[cats].to_numpy().max()), 1.3)
    for i, s in enumerate(solvers):
        counts = [float(v) for v in dist.loc[dist["solver"] == s, cats].iloc[0]]
        xs = [j + (i - (len(solvers) - 1) / 2) * width for j in range(len(cats))]
        ax.bar(xs, counts, width * 0.92, color=color(s, i), edgecolor="black", linewidth=0.4,
               label=f"{tables.label(s)} (n={int(sum(counts))})")
        bar_texts(ax, xs, counts, [f"{int(c)}" for c in counts], top)
    ax.set_xticks(range(len(cats)))
    ax.set_xticklabels([c.removeprefix("gap ") if c != "failed" else "fails" for c in cats])
    ax.set_xlim(-0.5, len(cats) - 0.5)
    ax.set_xlabel("moves above optimal (fails: no success where optimal succeeded)")
    ax.set_ylabel("random layouts")
    n = pairs.loc[pairs["layout"] == tables.RANDOM, "layout_key"].nunique() \
        if "layout_key" in pairs.columns else None
    ax.set_title("Optimality gap over the random layouts"
                 + (f" (n={n})" if n else ""), loc="left")
    legend_below(fig, ax)
    fit_top(fig, ax)
    return fig


def plot_learning(table: pd.DataFrame, stem: Path) -> list[Path]:
    """``learning.pdf``/``.png`` (:func:`draw_learning`); nothing without tasks."""
    return write(draw_learning(table), stem)


def draw_learning(table: pd.DataFrame):
    """Per step of the learning sequence: problem-solving cycles fresh vs carry (one run
    each); zeros drawn as markers, failed or broken runs marked as such."""
    if table.empty:
        return None
    p = plt()
    fig, ax = p.subplots(figsize=SIZES["learning"], layout="constrained")
    vals = {m: [_num(v) for v in table[f"ps_{m}"]] for m in ("fresh", "carry")}
    top = _headroom(ax, max([v for vs in vals.values() for v in vs if not math.isnan(v)],
                            default=1.0), 1.35)
    names = {"fresh": "fresh: shipped knowledge", "carry": "carry: + skills learned so far"}
    for i, (mode, off) in enumerate((("fresh", -0.2), ("carry", 0.2))):
        xs = [k + off for k in range(len(table))]
        hs = vals[mode]
        ax.bar(xs, [0 if math.isnan(h) else h for h in hs], 0.38, label=names[mode],
               color=("#9fb9df", "#d9822b")[i], edgecolor="black", linewidth=0.4)
        texts = [_learn_text(table.iloc[k], mode) for k in range(len(table))]
        bar_texts(ax, xs, hs, texts, top)
    ax.set_xticks(range(len(table)))
    ax.set_xticklabels([f"{s}. {t}" + (f"\n{int(c)} skill{'s' * (c != 1)} carried" if c else "")
                        for s, t, c in zip(table["step"], table["task"],
                                           table["skills_carried"].fillna(0), strict=True)],
                       rotation=35, ha="right", rotation_mode="anchor")
    ax.set_xlim(-0.5, len(table) - 0.5)
    ax.set_ylabel("problem-solving cycles")
    ax.set_title("Learning: problem solving per task of the sequence, one run per bar "
                 f"(n={len(table)} tasks × 2 conditions)", loc="left")
    legend_below(fig, ax)
    fit_top(fig, ax)
    return fig


def _num(v) -> float:
    return math.nan if v is None or pd.isna(v) else float(v)


def _learn_text(r, mode: str) -> str:
    if r[f"status_{mode}"] != "ok":
        return "broken"
    v = _num(r[f"ps_{mode}"])
    text = "–" if math.isnan(v) else f"{int(v)}"
    return text if r[f"success_{mode}"] else f"{text}, fails"


# -- checks ----------------------------------------------------------------------------------------
def _corners(t, renderer) -> list[tuple[float, float]]:
    """The corners of a text's (possibly rotated) box in display units: its unrotated size,
    turned by its angle about the centre of its drawn extent (the same for either
    ``rotation_mode``: a rotated box and its axis-aligned hull share their centre)."""
    box = t.get_window_extent(renderer)
    cx, cy = (box.x0 + box.x1) / 2, (box.y0 + box.y1) / 2
    angle = t.get_rotation()
    t.set_rotation(0)
    flat = t.get_window_extent(renderer)
    t.set_rotation(angle)
    w, h, a = flat.width / 2, flat.height / 2, math.radians(angle)
    c, s = math.cos(a), math.sin(a)
    return [(cx + x * c - y * s, cy + x * s + y * c) for x, y in ((-w, -h), (w, -h), (w, h), (-w, h))]


def _collide(p: list, q: list) -> bool:
    """Two convex polygons intersect (separating axis theorem; touching is not colliding)."""
    for poly in (p, q):
        for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1], strict=True):
            nx, ny = y0 - y1, x1 - x0
            a = [nx * x + ny * y for x, y in p]
            b = [nx * x + ny * y for x, y in q]
            if max(a) <= min(b) + 1e-6 or max(b) <= min(a) + 1e-6:
                return False
    return True


def _rect(b) -> list[tuple[float, float]]:
    return [(b.x0, b.y0), (b.x1, b.y0), (b.x1, b.y1), (b.x0, b.y1)]


def _texts(fig) -> list:
    """The texts a viewer sees: non-empty, visible, tick labels only for ticks in view."""
    # deferred: matplotlib (heavy), as plt()
    from matplotlib.text import Text

    ticks = {}
    for ax in fig.axes:
        for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            lo, hi = min(lo, hi), max(lo, hi)
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                inside = lo - 1e-9 <= tick.get_loc() <= hi + 1e-9
                for t in (tick.label1, tick.label2):
                    ticks[id(t)] = inside and t.get_visible()
    return [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()
            and ticks.get(id(t), True)]


def overlaps(fig) -> list[str]:
    """Pairs of visible texts whose (rotated) boxes intersect, legends over bars or texts,
    and texts outside the figure, as readable lines (``[]`` = a clean figure)."""
    # deferred: matplotlib (heavy), as plt()
    from matplotlib.patches import Rectangle

    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    texts = _texts(fig)
    polys = [(t.get_text().replace("\n", " "), _corners(t, r)) for t in texts]
    out = []
    for i, (a, pa) in enumerate(polys):
        out += [f"text {a!r} overlaps text {b!r}" for b, pb in polys[i + 1:] if _collide(pa, pb)]
    w, h = fig.bbox.width, fig.bbox.height
    out += [f"text {a!r} outside the figure" for a, pa in polys
            if any(x < -1 or x > w + 1 or y < -1 or y > h + 1 for x, y in pa)]
    bars = [_rect(p.get_window_extent(r)) for ax in fig.axes for p in ax.patches
            if isinstance(p, Rectangle) and p.get_height() > 0]
    for leg in fig.legends + [ax.get_legend() for ax in fig.axes if ax.get_legend()]:
        lb = _rect(leg.get_window_extent(r))
        if any(_collide(lb, b) for b in bars):
            out.append("legend over bars")
        own = {id(t) for t in leg.get_texts()}
        out += [f"legend over text {t.get_text()!r}" for t, (_, pa) in zip(texts, polys,
                strict=True) if id(t) not in own and _collide(pa, lb)]
    return out
