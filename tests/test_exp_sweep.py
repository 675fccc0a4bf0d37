"""Sweeps: joblib (2 workers) over layouts x solvers x seeds writes one table; a rerun does no
work; an incomplete job is redone; submitit_local runs a sweep and a failing job does not
stop it."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from tests.exp_helpers import run_cli

pytestmark = pytest.mark.slow


def _sweep(tmp, *extra):
    return run_cli(
        "experiments/run.py", "-m", "layout=partial_L,scattered", "solver=original,extended",
        "seed=range(2)", "sim=kinematic", "recording=off", f"output_root={tmp}",
        "sweep_name=t", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", *extra,
    )


def _stamps(sweep, jobs):
    return {j: (sweep / j / "summary.json").stat().st_mtime_ns for j in jobs}


def test_joblib_sweep_table_and_resume(tmp_path):
    """8 jobs on 2 workers -> one table of 8 rows; a rerun skips all 8 (summaries untouched);
    after one job's summary is made incomplete, a rerun redoes exactly that job."""
    r = _sweep(tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "sweep: 8 jobs" in r.stdout
    assert "progress: 8/8 done: 4 succeeded, 4 failed, 0 crashed" in r.stdout
    assert "8 run, 0 skipped" in r.stdout
    sweep = tmp_path / "sweeps" / "t"
    table = pd.read_csv(sweep / "summary.csv")
    assert len(table) == 8 and set(table["layout"]) == {"partial_L", "scattered"}
    assert set(table["solver"]) == {"original", "extended"} and set(table["seed"]) == {0, 1}
    assert table["complete"].all()
    assert table.loc[table["solver"] == "extended", "success"].all()
    assert len(pd.read_parquet(sweep / "summary.parquet")) == 8
    jobs = list(table["job"])
    assert all("seed=" in j and "layout=" in j for j in jobs)  # a stable path per job
    before = _stamps(sweep, jobs)

    r2 = _sweep(tmp_path)
    assert r2.returncode == 0, r2.stderr
    assert "0 run, 8 skipped (already complete)" in r2.stdout
    assert r2.stdout.count("skipped (already complete): ") == 8
    assert _stamps(sweep, jobs) == before  # no job was redone

    redo = jobs[3]
    s = json.loads((sweep / redo / "summary.json").read_text())
    (sweep / redo / "summary.json").write_text(json.dumps(dict(s, complete=False)))
    before = _stamps(sweep, jobs)
    r3 = _sweep(tmp_path)
    assert r3.returncode == 0, r3.stderr
    assert "1 run, 7 skipped (already complete)" in r3.stdout
    after = _stamps(sweep, jobs)
    assert [j for j in jobs if after[j] != before[j]] == [redo]
    assert json.loads((sweep / redo / "summary.json").read_text())["complete"] is True


def test_submitit_local_sweep_survives_a_failing_job(tmp_path):
    """hydra/launcher=submitit_local runs a sweep; a job with a bad layout fails, the sweep
    goes on, its summary says why, and the table has both rows."""
    (tmp_path / "conf" / "layout").mkdir(parents=True)
    (tmp_path / "conf" / "layout" / "offtable.yaml").write_text(
        "name: offtable\nblocks:\n  - {name: a, x: 5.0, y: 0.0}\n")
    r = run_cli(
        "experiments/run.py", "-m", "layout=partial_L,offtable", "sim=kinematic",
        "recording=off", f"output_root={tmp_path}", "sweep_name=s",
        f"hydra.searchpath=[file://{tmp_path / 'conf'}]",
        "hydra/launcher=submitit_local", "hydra.launcher.timeout_min=5",
    )
    assert r.returncode == 0, r.stdout + r.stderr
    sweep = tmp_path / "sweeps" / "s"
    table = pd.read_csv(sweep / "summary.csv")
    assert len(table) == 2
    bad = table[table["job"].str.contains("offtable")].iloc[0]
    good = table[table["job"].str.contains("partial_L")].iloc[0]
    assert not bad["complete"] and "off the table" in bad["failure_reason"]
    assert good["complete"] and good["success"]
    assert "2/2 done: 1 succeeded, 0 failed, 1 crashed" in r.stdout  # a bad input: crashed
