"""Load: many recorded jobs in one process keep memory flat; 100 blocks still work.
(``python experiments/load.py sweep --jobs 500`` and ``... blocks`` give the full figures.)"""

from __future__ import annotations

from experiments import load


def test_sweep_of_random_layouts_keeps_memory_flat(tmp_path):
    """60 recorded kinematic jobs on random layouts through pipeline.run: every one
    completes, and the resident set grows by under 5 MB from job 20 to job 60."""
    res = load.sweep(60, every=10, out=tmp_path, log=lambda _line: None)
    rows = {r["job"]: r for r in res["rows"]}
    assert sorted(rows) == [10, 20, 30, 40, 50, 60]
    assert res["success"] == 60 and rows[60]["moves"] > 0
    growth = rows[60]["rss_mb"] - rows[20]["rss_mb"]
    assert growth < 5.0, res["rows"]
    assert not any(tmp_path.iterdir())  # each job's folder was removed after its summary


def test_hundred_blocks_inference_solvers_and_episode():
    """100 blocks (the partial L plus a grid of 96): inference derives the relations, and
    every solver builds the T in a kinematic episode."""
    res = load.blocks(100, repeats=1, log=lambda _line: None)
    assert res["blocks"] == 100 and res["beliefs"] > 500
    by = {e["solver"]: e for e in res["episodes"]}
    assert set(by) == {"extended", "optimal", "original+name", "original+random"}
    assert all(e["success"] for e in by.values()), res["episodes"]
    assert by["extended"]["moves"] == 3 and by["optimal"]["moves"] == 3
    assert all(3 <= e["moves"] <= 12 for e in by.values())


def test_hydra_multirun_keeps_memory_flat(tmp_path):
    """A Hydra multirun of 60 kinematic jobs in one process: the sweep callback's progress
    line reports the process's resident memory, which stays flat from job 15 to job 60 (the
    launcher's per-job config copies are dropped; they grew ~0.17 MB per job)."""
    import re

    from tests.exp_helpers import run_cli

    r = run_cli("experiments/run.py", "-m", "sim=kinematic", "layout=random", "recording=off",
                f"output_root={tmp_path}", "seed=range(0,60)", timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    rss = {int(m.group(1)): float(m.group(2)) for m in re.finditer(
        r"progress: (\d+)/60 done: \d+ succeeded, 0 failed, 0 crashed; this process (\d+) MB "
        r"resident", r.stdout)}
    assert sorted(rss) == list(range(1, 61))
    assert rss[60] - rss[15] < 3.0, rss
    assert "sweep finished: 60/60 done: 60 succeeded, 0 failed, 0 crashed; 60 run, 0 skipped" in r.stdout
