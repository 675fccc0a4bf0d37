"""analysis/: compare on a small real sweep (kinematic), broken runs, the learning experiment,
the report command on a reduced size, and that the analysis only reads."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pandas as pd
import pytest

from analysis import compare, learning
from experiments import standard_sweep
from tests.exp_helpers import ROOT, run_cli

BASE = ["sim=kinematic", "recording.rrd=false"]
T = standard_sweep.goal_override("T")
JOBS = [
    [T, "layout=partial_L", "solver=original"],
    [T, "layout=partial_L", "solver=original", "solver.grounding=name"],
    [T, "layout=partial_L", "solver=extended"],
    [T, "layout=partial_L", "solver=optimal"],
    [T, "layout=scattered", "solver=extended"],
    [T, "layout=scattered", "solver=optimal"],
    [T, "layout=random", "layout.generator.count=8", "seed=3", "solver=extended"],
    [T, "layout=random", "layout.generator.count=8", "seed=3", "solver=optimal"],
    [T, "layout=random", "layout.generator.count=8", "seed=3", "solver=original",
     "solver.grounding=name"],
]


@pytest.fixture(scope="module")
def sweep(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("sweep")
    results = standard_sweep.run_jobs(JOBS, BASE + [f"output_root={root}"], n_workers=1)
    assert not [r for r in results if "error" in r]
    return root


@pytest.fixture(scope="module")
def analysed(sweep, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("analysis")
    assert compare.main([str(sweep), "--out", str(out)]) == 0
    return out


def _row(t: pd.DataFrame, layout: str, solver: str) -> pd.Series:
    r = t[(t["layout"] == layout) & (t["solver"] == solver)]
    assert len(r) == 1, (layout, solver, t)
    return r.iloc[0]


def test_moves_table_extended_three_original_fails(analysed):
    moves = pd.read_csv(analysed / "moves.csv")
    ext = _row(moves, "partial_L", "extended")
    assert (ext["mean_moves"], ext["min_moves"], ext["max_moves"]) == (3, 3, 3)
    assert ext["success_rate"] == 1 and ext["broken"] == 0
    orig = _row(moves, "partial_L", "original")
    assert (orig["runs"], orig["successes"], orig["success_rate"]) == (1, 0, 0)
    assert pd.isna(orig["mean_moves"])
    runs = pd.read_csv(analysed / "runs.csv")
    reason = _row(runs, "partial_L", "original")["failure_reason"]
    assert "goal unsatisfiable" in reason and "?b1" in reason
    assert set(runs["status"]) == {"ok"} and len(runs) == len(JOBS)


def test_gap_against_optimal(analysed):
    runs = pd.read_csv(analysed / "runs.csv")
    gaps = pd.read_csv(analysed / "gaps.csv")
    for layout in ("partial_L", "random"):
        opt = _row(runs, layout, "optimal")["moves"]
        for solver in ("extended", "original-name"):
            r = _row(runs, layout, solver)
            g = _row(gaps, layout, solver)
            if r["success"]:
                assert g["mean_gap"] == r["moves"] - opt, (layout, solver)
            else:
                assert g["failed"] == 1 and pd.isna(g["mean_gap"])
    assert _row(gaps, "partial_L", "extended")["mean_gap"] == 0
    assert _row(gaps, "partial_L", "original-name")["mean_gap"] > 0
    assert _row(gaps, "partial_L", "original")["failed"] == 1
    dist = pd.read_csv(analysed / "gap_random.csv")
    assert set(dist["solver"]) == {"extended", "original-name"}


def test_markdown_csv_and_plots_written(analysed):
    md = (analysed / "moves.md").read_text()
    assert "| partial_L | extended | 1 | 0 | 1 | 1 | 3 | 3 | 3 |" in md
    assert "| layout | solver |" in (analysed / "gaps.md").read_text()
    for name in ("moves", "gap_random"):
        data = (analysed / f"{name}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, name
    # No run with learned skills in this sweep: no problem-solving plot, an empty table.
    assert not (analysed / "ps_cycles.png").exists()


def test_broken_runs_counted_and_salvaged(sweep, tmp_path, capsys):
    root = tmp_path / "sweep"
    shutil.copytree(sweep, root)
    runs = pd.read_csv(tmp_path_runs(sweep, tmp_path))
    d = {(r.layout, r.solver): root / r.run for r in runs.itertuples()}
    # 1. a truncated run.mcap beside a good summary
    mcap = d["partial_L", "extended"] / "run.mcap"
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    # 2. a corrupt summary.json, the MCAP intact: salvaged from icarus.result
    (d["scattered", "optimal"] / "summary.json").write_text('{"layout": "scatt')
    # 3. no summary.json and a truncated MCAP: salvaged from the readable cycles
    (d["partial_L", "optimal"] / "summary.json").unlink()
    mcap = d["partial_L", "optimal"] / "run.mcap"
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])  # before icarus.result
    # 4. a sweep job listed but never run
    (root / "jobs.json").write_text(json.dumps(["layout=complete_T,solver=extended"]))
    out = tmp_path / "out"
    assert compare.main([str(root), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"warning: {d['partial_L', 'extended']}: broken run: run.mcap truncated" in err
    assert "summary.json unparseable" in err and "job did not run" in err
    df = pd.read_csv(out / "runs.csv")
    broken = df[df["status"] == "broken"].set_index("run")
    assert len(broken) == 4
    s = broken.loc[str(d["scattered", "optimal"].relative_to(root))]
    assert s["source"] == "mcap-result" and s["moves"] == 6 and s["layout"] == "scattered"
    c = broken.loc[str(d["partial_L", "optimal"].relative_to(root))]
    assert c["source"] == "mcap-cycles" and c["solver"] == "optimal"
    assert 0 < c["cycles"] < _row(runs, "partial_L", "optimal")["cycles"]
    moves = pd.read_csv(out / "moves.csv")
    ext = _row(moves, "partial_L", "extended")
    assert (ext["runs"], ext["broken"], ext["successes"]) == (1, 1, 0)
    assert _row(moves, "complete_T", "extended")["broken"] == 1  # from the job's overrides
    # the broken optimal runs give no reference: no gap rows for those layouts
    gaps = pd.read_csv(out / "gaps.csv")
    assert not set(gaps["layout"]) & {"partial_L", "scattered"}


def tmp_path_runs(sweep: Path, tmp_path: Path) -> Path:
    out = tmp_path / "clean"
    compare.analyse(compare.load(sweep), out)
    return out / "runs.csv"


def test_truncated_mcap_alone_is_an_error_with_salvage(sweep, tmp_path):
    runs = compare.load(sweep)
    src = sweep / _row(runs, "scattered", "extended")["run"] / "run.mcap"
    cut = tmp_path / "run.mcap"
    cut.write_bytes(src.read_bytes()[:20000])
    r = run_cli("analysis/compare.py", str(cut))
    assert r.returncode == 1
    assert "Traceback" not in r.stderr
    line = [x for x in r.stderr.splitlines() if x.startswith("error:")]
    assert line and f"{cut}: run.mcap truncated" in line[0] and "salvaged" in line[0]
    assert "scattered" in r.stdout and "extended" in r.stdout  # the salvaged row
    junk = tmp_path / "junk" / "run.mcap"
    junk.parent.mkdir()
    junk.write_bytes(b"not an mcap file at all" * 10)
    r = run_cli("analysis/compare.py", str(junk))
    assert r.returncode == 1 and "Traceback" not in r.stderr
    line = [x for x in r.stderr.splitlines() if x.startswith(f"error: {junk}: run.mcap ")]
    assert line and "corrupt" in line[0]
    assert compare.main([str(tmp_path / "nothing")]) == 1


def test_learning_carry_over_fewer_problem_solving_cycles(tmp_path):
    tasks = [("T", ["layout=partial_L"], "partial_L"),
             ("I", ["layout=scattered", "layout.generator.count=5"], "scattered/5")]
    seq = standard_sweep.run_learning(tmp_path, tasks, 2, BASE)
    t = learning.learning_table(seq)
    assert list(t["task"]) == ["T partial_L", "I scattered/5"] * 2
    assert (t["status_fresh"] == "ok").all() and (t["status_carry"] == "ok").all()
    assert t["success_fresh"].all() and t["success_carry"].all()
    # fresh runs do not learn across tasks: the repeat costs the same
    assert list(t["ps_fresh"][:2]) == list(t["ps_fresh"][2:]) and (t["ps_fresh"] > 0).all()
    # carried skills solve the repeats without problem solving
    assert t["ps_carry"][0] == t["ps_fresh"][0]
    assert list(t["ps_carry"][2:]) == [0, 0]
    assert t["ps_carry"].sum() < t["ps_fresh"].sum()
    assert t["skills_carried"][0] == 0 and (t["skills_carried"][1:] > 0).all()
    ps = compare.ps_table(compare.load(tmp_path))
    assert set(ps.columns) == {"task", "with learned", "without"}
    # the per-task figure averaged 4 and 0 into 2: dropped, the learning figure shows each step
    assert [p.stat().st_size > 5000 for p in learning.plot_learning(t, tmp_path / "l")] == [
        True, True]


def test_report_command_reduced(tmp_path):
    out = tmp_path / "report"
    r = run_cli("experiments/report.py", "--out", str(out), "--random", "2", "--rounds", "2",
                "--learning-tasks", "1", timeout=300)
    assert r.returncode == 0, r.stderr
    assert "[ 1/20]" in r.stdout or "[1/20]" in r.stdout.replace("[ ", "[")
    md = (out / "report.md").read_text()
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip()
    assert f"commit: `{commit}" in md
    for lib in ("| mujoco |", "| mcap |", "| pandas |", "| matplotlib |", "| python |"):
        assert lib in md, lib
    assert "--random 2" in md and '"sim": {' in md
    assert "| partial_L | extended | 1 | 0 | 1 | 1 | 3 | 3 | 3 |" in md
    assert "`original` on `partial_L`: 0/1 succeeded; failure: \"goal unsatisfiable" in md
    for png in ("moves", "gap_random", "learning"):
        assert (out / f"{png}.png").stat().st_size > 5000, png
        assert f"({png}.png)" in md and f"({png}.pdf)" in md
    assert not (out / "ps_cycles.png").exists()  # dropped: it averaged 4 and 0 into 2
    moves = pd.read_csv(out / "moves.csv")
    assert _row(moves, "random", "optimal")["runs"] == 2
    lt = pd.read_csv(out / "learning.csv")
    assert list(lt["ps_carry"]) == [lt["ps_fresh"][0], 0]
    cfg = json.loads((out / "config.json").read_text())
    assert len(cfg["jobs"]) == 20 and cfg["base_overrides"][0] == "sim=kinematic"
    # a run of an older config left in the folder (another hash) is not this report's run
    src = next((out / "runs").glob("partial_L-extended-*"))
    shutil.copytree(src, src.with_name(src.name[:-8] + "0badc0de"))
    again = run_cli("analysis/report.py", str(out), timeout=300)
    assert again.returncode == 0, again.stderr
    assert "| partial_L | extended | 1 | 0 | 1 | 1 | 3 | 3 | 3 |" in (out / "report.md").read_text()
    bad = run_cli("experiments/report.py", "--out", str(out), "--min-blocks", "9",
                  "--max-blocks", "7")
    assert bad.returncode == 2 and bad.stderr.startswith("error: --min-blocks 9")


def test_analysis_only_reads(sweep):
    code = (
        "import sys; from pathlib import Path; from analysis import compare, learning; "
        f"compare.analyse(compare.load(Path({str(sweep)!r})), Path({str(sweep)!r}) / 'a'); "
        "bad = [m for m in sys.modules if m.split('.')[0] in ('robot', 'mujoco', 'pinocchio')"
        " or m in ('experiments.pipeline', 'experiments.recorder', 'icarus.agent')]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    r = run_cli("-c", code)
    assert r.returncode == 0, r.stdout + r.stderr


def test_faulted_runs_are_a_condition_of_their_own(tmp_path):
    """A pushed-block run next to fault-free ones: the tables gain a ``faults`` column, the
    faulted extended run (4 moves) is not averaged with the fault-free one (3 moves), and it
    has no optimal partner (none ran with the same fault)."""
    jobs = [[T, "layout=partial_L", "solver=extended"],
            [T, "layout=partial_L", "solver=optimal"],
            [T, "layout=partial_L", "solver=extended", "faults=push", "faults.block=b5"]]
    results = standard_sweep.run_jobs(jobs, BASE + [f"output_root={tmp_path / 'runs'}"], n_workers=1)
    assert not [r for r in results if "error" in r]
    df = compare.load(tmp_path / "runs")
    assert set(df["faults"]) == {"none", "push b5 after move 1"}
    t = compare.moves_table(df)
    assert list(t.columns[:3]) == ["layout", "faults", "solver"]
    by = {(r.faults, r.solver): r.mean_moves for r in t.itertuples()}
    assert by == {("none", "extended"): 3, ("none", "optimal"): 3,
                  ("push b5 after move 1", "extended"): 4}
    pairs = compare.gaps(df)
    assert list(pairs["faults"]) == ["none"] and list(pairs["gap"]) == [0]
