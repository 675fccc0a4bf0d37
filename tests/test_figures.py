"""The comparison in one command and the figures for a paper: solver presets (same config
hash as the overrides they name), meaningless solver combinations refused before a run, the
layout x solver table of ``compare.py`` (Markdown, LaTeX, CSV) on a small real kinematic
sweep, and every figure in PDF and PNG at print size, with failures, zeros and n visible and
no text over text or legend over bars."""

from __future__ import annotations

import io
import re
from pathlib import Path

import pandas as pd
import pytest
from PIL import Image

from analysis import compare, figures, learning, tables, writeup
from experiments import schemacheck, spec, standard_sweep
from tests.exp_helpers import compose_cfg, run_cli

BASE = ["sim=kinematic", "recording.rrd=false"]
T = standard_sweep.goal_override("T")
RANDOM = ["layout=random", "layout.generator.count=8", "seed=3"]
PRESETS = ["solver=original", "solver=original_grounded", "solver=extended", "solver=optimal"]
JOBS = ([[T, "layout=partial_L", p] for p in PRESETS] + [[T, "layout=complete_T", p] for p in
        ("solver=original", "solver=extended")] + [[T, *RANDOM, p] for p in PRESETS])


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("cmp")
    results = standard_sweep.run_jobs(JOBS, BASE + [f"output_root={root}"], n_workers=1)
    assert not [r for r in results if "error" in r]
    return root


@pytest.fixture(scope="module")
def seq(tmp_path_factory) -> Path:
    tasks = [("T", ["layout=partial_L"], "partial_L"),
             ("I", ["layout=scattered", "layout.generator.count=5"], "scattered/5")]
    return standard_sweep.run_learning(tmp_path_factory.mktemp("learn"), tasks, 2, BASE)


# -- presets and refused combinations -------------------------------------------------------------
def test_presets_are_the_overrides_they_name():
    """``solver=original_grounded`` composes to exactly ``solver=original
    solver.grounding=name`` (so the config hash and the recordings are those of before)."""
    def solver(*ov):
        return spec.to_plain(compose_cfg(["layout=partial_L", "sim=kinematic", *ov]))["solver"]

    assert solver("solver=original_grounded") == solver("solver=original",
                                                        "solver.grounding=name")
    assert solver("solver=original_random") == solver("solver=original",
                                                      "solver.grounding=random")
    for name in ("original", "extended", "optimal"):
        assert solver(f"solver={name}") == {"variant": name, "grounding": "none",
                                            "depth_limit": 12}
    labels = {tables.label(f"{s['variant']}-{s['grounding']}" if s["grounding"] != "none"
                           else s["variant"]) for s in (solver(p) for p in PRESETS)}
    assert labels == {"original", "original, grounded by name", "extended", "optimal"}


def test_grounding_with_a_choosing_solver_is_refused(tmp_path):
    assert schemacheck.solver_errors({"variant": "original", "grounding": "name"}) == []
    assert schemacheck.solver_errors({"variant": "optimal", "grounding": "none"}) == []
    for variant in ("extended", "optimal"):
        for g in ("name", "random"):
            (msg,) = schemacheck.solver_errors({"variant": variant, "grounding": g})
            assert msg.startswith(f"solver.grounding: {g!r} is only for solver.variant original")
            assert variant in msg and "original_grounded" in msg
    out = tmp_path / "out"
    r = run_cli("experiments/run.py", "layout=partial_L", "sim=kinematic", "solver=extended",
                "solver.grounding=name", f"output_root={out}")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert r.stderr.startswith("error: solver.grounding: 'name' is only for solver.variant "
                               "original (the extended solver")
    assert not out.exists()  # refused before anything ran or was written


# -- the table -----------------------------------------------------------------------------------
def test_compare_prints_the_layout_by_solver_table(sweep, tmp_path):
    r = run_cli("analysis/compare.py", str(sweep), "--out", str(tmp_path / "a"))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == ("| layout | original | original, grounded by name | extended | "
                        "optimal |")
    assert "| complete_T (7 blocks) | fails (1/1) | – | 0 (n=1) | – |" in lines
    assert "| partial_L (7 blocks) | fails (1/1) | 9 (n=1) | 3 (n=1) | 3 (n=1) |" in lines
    row = next(x for x in lines if x.startswith("| random (8 blocks) |"))
    assert row.split(" | ")[1] == "fails (1/1)"
    assert re.fullmatch(r"\| random \(8 blocks\) \| fails \(1/1\)( \| \d+ \(n=1\)){3} \|", row)
    assert lines.index(row) == 4  # shipped layouts by name, then random
    for bad in ("nan", "NaN", "<NA>", "None"):
        assert bad not in r.stdout, bad
    assert "wrote" in r.stderr and "runs, 0 broken" in r.stderr
    assert (tmp_path / "a" / "comparison.md").read_text() == r.stdout


def test_compare_latex_and_csv(sweep, tmp_path):
    tex = run_cli("analysis/compare.py", str(sweep), "--latex", "--out", str(tmp_path / "a"))
    assert tex.returncode == 0, tex.stderr
    assert tex.stdout.startswith("\\begin{table}") and "\\toprule" in tex.stdout
    assert "partial\\_L (7 blocks) & fails (1/1) & 9 (n=1) & 3 (n=1) & 3 (n=1) \\\\" in tex.stdout
    assert "nan" not in tex.stdout.lower().replace("\\end", "")
    csv = run_cli("analysis/compare.py", str(sweep), "--csv", "--out", str(tmp_path / "b"))
    assert csv.returncode == 0, csv.stderr
    t = pd.read_csv(io.StringIO(csv.stdout))
    got = {(r.layout, r.solver): (r.runs, r.successes, r.failures, r.broken, r.mean_moves)
           for r in t.itertuples()}
    assert got["partial_L", "original"][:4] == (1, 0, 1, 0)
    assert pd.isna(got["partial_L", "original"][4])
    assert got["partial_L", "extended"] == (1, 1, 0, 0, 3)
    assert got["partial_L", "original-name"] == (1, 1, 0, 0, 9)
    assert got["complete_T", "extended"] == (1, 1, 0, 0, 0)
    assert set(t["label"]) == {"original", "original, grounded by name", "extended", "optimal"}
    assert len(t) == len(JOBS)


def test_cells_show_failures_broken_runs_and_n():
    def c(runs, successes, failures, broken=0, mean=float("nan")):
        return tables.cell({"runs": runs, "successes": successes, "failures": failures,
                            "broken": broken, "mean_moves": mean})

    assert c(50, 39, 11, mean=6.1234) == "6.12 (n=50, 11 fail)"
    assert c(3, 3, 0, mean=0.0) == "0 (n=3)"
    assert c(3, 0, 3) == "fails (3/3)"
    assert c(3, 0, 2, broken=1) == "fails (2/3, 1 broken)"
    assert c(2, 0, 0, broken=2) == "broken (2/2)"
    assert c(4, 2, 1, broken=1, mean=7.5) == "7.50 (n=4, 1 fail, 1 broken)"
    assert tables.label("optimal-random") == "optimal, grounded at random"
    assert tables.latex_escape("a_b & 50% {x}") == r"a\_b \& 50\% \{x\}"


def test_problem_solving_per_task_not_averaged_in_sequence_order(seq):
    ps = compare.ps_table(compare.load(seq.parent))
    assert list(ps["task"]) == ["T partial_L/7 s0", "I scattered/5 s0"]  # not alphabetical
    i = ps.set_index("task").loc["I scattered/5 s0"]
    # round 1 carries only the T skill (4 cycles), round 2 the I skill too (0): not "2"
    assert i["with learned"] == "4, 0" and i["without"] == "4, 4"


# -- the figures ---------------------------------------------------------------------------------
def _size(png: Path) -> tuple[tuple[int, int], tuple[float, float]]:
    with Image.open(png) as im:
        return im.size, im.info.get("dpi", (0, 0))


def _pdf_box(pdf: Path) -> list[float]:
    m = re.search(rb"/MediaBox\s*\[\s*([\d.\s]+)\]", pdf.read_bytes())
    assert m, pdf
    return [float(x) for x in m.group(1).split()]


def test_every_figure_in_pdf_and_png_at_print_size(sweep, seq, tmp_path):
    res = compare.analyse(compare.load(sweep), tmp_path)
    written = {p.name for ps in res["plots"].values() for p in ps}
    written |= {p.name for p in learning.plot_learning(learning.learning_table(seq),
                                                       tmp_path / "learning")}
    assert written == {f"{n}.{e}" for n in ("moves", "gap_random", "learning")
                       for e in ("pdf", "png")}
    assert not list(tmp_path.glob("ps_cycles.*g"))  # the averaging plot is gone
    for name, (w, h) in figures.SIZES.items():
        (px, dpi) = _size(tmp_path / f"{name}.png")
        assert px == (round(w * figures.DPI), round(h * figures.DPI)), name
        assert dpi == pytest.approx((figures.DPI, figures.DPI), abs=0.5), name
        assert _pdf_box(tmp_path / f"{name}.pdf") == pytest.approx([0, 0, w * 72, h * 72]), name


def _texts(fig) -> list[str]:
    return [t.get_text() for t in fig.axes[0].texts]


def _clean(fig) -> None:
    for dpi in (100, figures.DPI):
        fig.set_dpi(dpi)
        assert figures.overlaps(fig) == [], dpi


def test_figures_show_failures_zeros_and_n_without_overlaps(sweep, seq):
    df = compare.load(sweep)
    fig = figures.draw_moves(compare.moves_table(df))
    ax = fig.axes[0]
    assert [t.get_text() for t in fig.legends[0].get_texts()] == [
        "original", "original, grounded by name", "extended", "optimal"]
    texts = _texts(fig)
    assert texts.count("fails (1/1)") == 3  # original on each layout, at its bar position
    assert texts.count("0") == 1  # complete_T, extended: a zero-height bar, labelled
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert all("n=1 per solver" in t for t in ticks) and ticks[0].startswith("complete_T")
    fails = [t for t in ax.texts if t.get_text() == "fails (1/1)"]
    original = [ln for ln in ax.lines if ln.get_marker() == "X"]
    assert len(original) == 1 and sorted(original[0].get_xdata()) == pytest.approx(
        sorted(t.get_position()[0] for t in fails))
    _clean(fig)
    fig = figures.draw_gaps(compare.gaps(df))
    assert fig.axes[0].get_title(loc="left").endswith("random layouts (n=1)")
    _clean(fig)
    lt = learning.learning_table(seq)
    fig = figures.draw_learning(lt)
    assert _texts(fig).count("0") == 2  # the carried skills' zeros, both visible
    assert [t.get_text() for t in fig.legends[0].get_texts()][0].startswith("fresh")
    _clean(fig)


def _synthetic(layouts: int, solvers: list[str]) -> pd.DataFrame:
    rows = []
    for i in range(layouts):
        for j, s in enumerate(solvers):
            ok = (i + j) % 3
            rows.append({"layout": f"layout_with_a_long_name_{i}", "solver": s, "runs": 50,
                         "broken": j % 2, "successes": 0 if ok == 0 else 50 - ok - j % 2,
                         "failures": 50 if ok == 0 else ok, "mean_moves": 5.0 + i + j,
                         "min_moves": 3, "max_moves": 12 + i, "layouts": 50,
                         "blocks_min": 7, "blocks_max": 12, "success_rate": 0.5})
    return pd.DataFrame(rows)


@pytest.mark.parametrize("layouts", [1, 4, 9])
def test_moves_figure_stays_clean_with_many_layouts_and_solvers(layouts):
    solvers = ["original", "original-name", "original-random", "extended", "optimal"]
    fig = figures.draw_moves(_synthetic(layouts, solvers))
    assert len(fig.legends[0].get_texts()) == len(solvers)
    _clean(fig)


def test_overlap_check_finds_collisions():
    p = figures.plt()
    fig, ax = p.subplots(figsize=(3, 2))
    ax.bar([0, 1], [2, 2])
    ax.text(0.5, 0.5, "hello world", transform=ax.transAxes)
    ax.text(0.52, 0.52, "again", transform=ax.transAxes)
    ax.legend(["bars"], loc="upper left")
    found = figures.overlaps(fig)
    assert "text 'hello world' overlaps text 'again'" in found and "legend over bars" in found
    fig, ax = p.subplots(figsize=(3, 2), layout="constrained")
    ax.set_xticks(range(6))
    ax.set_xticklabels(["label"] * 6, rotation=90)  # vertical, apart: clean
    assert figures.overlaps(fig) == []
    ax.set_xticklabels(["a long label"] * 6, rotation=0)
    assert any("overlaps text 'a long label'" in x for x in figures.overlaps(fig))


# -- the results block ----------------------------------------------------------------------------
def test_results_block_replaced_between_markers(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text(f"# x\n\nbefore\n{writeup.BEGIN}\nold table\n{writeup.END}\nafter\n")
    assert writeup.replace_block(readme.read_text(), "new\n", "README.md") == (
        f"# x\n\nbefore\n{writeup.BEGIN}\nnew\n{writeup.END}\nafter\n")
    for text in ("no markers\n", f"{writeup.END}\n{writeup.BEGIN}\n",
                 f"{writeup.BEGIN}\n{writeup.BEGIN}\n{writeup.END}\n"):
        with pytest.raises(writeup.PublishError, match="expected one line"):
            writeup.replace_block(text, "new", "README.md")


def test_a_preset_job_that_never_ran_is_named_like_its_runs(tmp_path):
    (tmp_path / "jobs.json").write_text(
        '["layout=partial_L,solver=original_grounded", "layout=partial_L,solver=extended"]')
    df = compare.load(tmp_path)
    assert sorted(df["solver"]) == ["extended", "original-name"]
    assert (df["status"] == "broken").all()
    cells = compare.comparison(compare.moves_table(df)).iloc[0]
    assert cells["original, grounded by name"] == "broken (1/1)"
