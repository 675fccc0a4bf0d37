"""A run owns its folder; no run destroys another (issue 11).

A second run into a folder being written fails at once; a folder holding another config's run
is refused unless force=true, and a forced run removes the old run's files (only those); a run
is skipped as complete only over intact files; run ids, layout names and sweep names are safe
folder names inside output_root; every distinct job config of a sweep has its own folder and
every sweep its own table; I/O errors end a run with one line naming the file."""

from __future__ import annotations

import json
import resource
import signal
import subprocess
import time
from pathlib import Path

import pandas as pd
import pytest

from experiments import mcapio, pipeline, rundir, spec, sweepdirs
from tests.exp_helpers import PY, ROOT, cli_env, compose_cfg, run_cli

KIN = ["sim=kinematic", "layout=partial_L"]


def _cfg(root: Path, *extra: str):
    return compose_cfg([*KIN, f"output_root={root}", *extra])


def _error_lines(r: subprocess.CompletedProcess) -> list[str]:
    assert r.returncode == 1, r.stdout + r.stderr
    assert "Traceback" not in r.stderr, r.stderr
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr
    return lines


# -- 1. the lock ------------------------------------------------------------------------------
_PAUSED_RUN = """
import sys, time
from pathlib import Path
from tests.exp_helpers import compose_cfg
from experiments import pipeline
root, gate = Path(sys.argv[1]), Path(sys.argv[2])
real = pipeline.episode
def paused(agent, world, max_cycles):
    for rec in real(agent, world, max_cycles):
        yield rec
        if rec["cycle"] == 2:
            (gate / "ready").touch()
            while not (gate / "go").exists():
                time.sleep(0.05)
        if rec["cycle"] == 3 and sys.argv[3] == "die":
            import os; os._exit(9)
pipeline.episode = paused
s = pipeline.run(compose_cfg(["sim=kinematic", "layout=partial_L", f"output_root={root}",
                              "run_id=shared"]))
print("first:", s["complete"], s["moves"])
"""


def _paused(root: Path, gate: Path, how: str = "finish") -> subprocess.Popen:
    gate.mkdir()
    p = subprocess.Popen([PY, "-c", _PAUSED_RUN, str(root), str(gate), how], cwd=ROOT,
                         env=cli_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    t0 = time.monotonic()
    while not (gate / "ready").exists():
        assert p.poll() is None, p.communicate()
        assert time.monotonic() - t0 < 120
        time.sleep(0.05)
    return p


def test_second_run_into_a_folder_being_written_fails_at_once(tmp_path):
    """While a run writes recordings/shared, a second run into it (same config or another,
    in-process or from the command line) fails at once with one line naming the folder; the
    first run's recording is untouched and complete afterwards."""
    root = tmp_path / "rec"
    first = _paused(root, tmp_path / "gate")
    out = root / "shared"
    try:
        mcap_before = (out / "run.mcap").read_bytes()
        for extra in ((), ("seed=1",), ("force=true",)):
            t0 = time.monotonic()
            with pytest.raises(rundir.RunDirError, match="another run is writing it") as e:
                pipeline.run(_cfg(root, "run_id=shared", *extra))
            assert time.monotonic() - t0 < 30 and str(out) in str(e.value)
        r = run_cli("experiments/run.py", *KIN, f"output_root={root}", "run_id=shared")
        (line,) = _error_lines(r)
        assert str(out) in line and "another run is writing it" in line, line
        assert (out / "run.mcap").read_bytes()[: len(mcap_before)] == mcap_before
    finally:
        (tmp_path / "gate" / "go").touch()
        so, se = first.communicate(timeout=120)
    assert first.returncode == 0 and "first: True 3" in so, so + se
    summary = json.loads((out / "summary.json").read_text())
    rec = mcapio.read(out / "run.mcap")
    assert summary["complete"] and not rec.truncated
    assert summary["mcap_sha256"] == rundir.sha256_file(out / "run.mcap")
    assert summary["file_sizes"]["run.mcap"] == (out / "run.mcap").stat().st_size


def test_lock_is_released_when_the_writer_dies(tmp_path):
    """A run killed mid-episode (no cleanup) leaves no lock: the next run redoes it."""
    root = tmp_path / "rec"
    first = _paused(root, tmp_path / "gate", how="die")
    (tmp_path / "gate" / "go").touch()
    first.communicate(timeout=120)
    assert first.returncode == 9
    s = pipeline.run(_cfg(root, "run_id=shared"))
    assert s["complete"] and not s.get("skipped") and s["moves"] == 3


# -- 2. another config, force, intact ----------------------------------------------------------
def test_other_config_refused_unless_forced_and_forced_run_clears_the_old_files(tmp_path):
    root = tmp_path / "rec"
    out = root / "mine"
    first = pipeline.run(_cfg(root, "run_id=mine"))
    (out / "notes.txt").write_text("the user's own file")
    old_mcap = (out / "run.mcap").read_bytes()
    r = run_cli("experiments/run.py", *KIN, f"output_root={root}", "run_id=mine", "seed=1")
    (line,) = _error_lines(r)
    assert first["config_hash"][:12] in line and "force=true" in line and str(out) in line
    assert (out / "run.mcap").read_bytes() == old_mcap  # untouched
    again = pipeline.run(_cfg(root, "run_id=mine", "seed=1", "force=true", "recording.mcap=false"))
    assert again["complete"] and again["files"] == ["learned_skills.lisp"]
    assert not (out / "run.mcap").exists() and not (out / "run.rrd").exists()
    assert (out / "notes.txt").read_text() == "the user's own file"  # not a run file: kept
    # run files without a summary.json: whose they are is unknown, refused unless forced
    (out / "summary.json").unlink()
    with pytest.raises(rundir.RunDirError, match="no summary.json; force=true"):
        pipeline.run(_cfg(root, "run_id=mine"))


@pytest.mark.parametrize("damage", ["append", "truncate", "flip", "delete_rrd"])
def test_complete_run_is_skipped_only_over_intact_files(tmp_path, damage):
    """Same config, complete summary: skipped only if run.mcap's size and sha256 (and the
    other files' sizes) match what summary.json recorded; otherwise recorded again, to the
    same bytes."""
    root = tmp_path / "rec"
    pipeline.run(_cfg(root, "run_id=r"))
    out = root / "r"
    good = (out / "run.mcap").read_bytes()
    assert pipeline.run(_cfg(root, "run_id=r")).get("skipped")
    if damage == "append":
        (out / "run.mcap").write_bytes(good + b"\0" * 7)
    elif damage == "truncate":
        (out / "run.mcap").write_bytes(good[: len(good) // 2])
    elif damage == "flip":
        (out / "run.mcap").write_bytes(good[:100] + bytes([good[100] ^ 1]) + good[101:])
    else:
        (out / "run.rrd").unlink()
    s = pipeline.run(_cfg(root, "run_id=r"))
    assert not s.get("skipped") and s["complete"]
    assert (out / "run.mcap").read_bytes() == good


# -- 3. safe names ---------------------------------------------------------------------------
@pytest.mark.parametrize("run_id", ["../../x", "ABS", ".", "..", "a/b", "x/../../y",
                                    ".hidden", "a..b", "-x", "a b", "x" * 129])
def test_unsafe_run_ids_are_refused(tmp_path, run_id):
    """Nothing is written anywhere (ABS: an absolute path, here under tmp_path)."""
    root = tmp_path / "deep" / "rec"
    run_id = str(tmp_path / "abs" / "x") if run_id == "ABS" else run_id
    with pytest.raises(rundir.RunDirError, match="not a safe folder name"):
        pipeline.run(_cfg(root, f"run_id='{run_id}'"))
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_unsafe_names_on_the_command_line(tmp_path):
    """One error line each, nothing written: run_id, a layout file's name, a sweep name."""
    root = tmp_path / "rec"
    lay = tmp_path / "evil.yaml"
    lay.write_text("name: ../../escaped\nblocks:\n" + "".join(
        f"  - {{name: b{i}, x: {x}, y: {y}}}\n" for i, (x, y) in enumerate(
            ((0.30, 0.10), (0.35, 0.10), (0.35, 0.05), (0.35, 0.0), (0.0, 0.2), (-0.2, 0.2),
             (-0.3, -0.2)), 1)))
    for args in (["run_id='../../x'"], [f"layout={lay}"], ["seed=0,1", "sweep_name=../up"]):
        mode = ["-m"] if "seed=0,1" in args else []
        (line,) = _error_lines(run_cli("experiments/run.py", *mode, *KIN, f"output_root={root}",
                                       *args))
        # a layout file's name is refused already where the file is read as data
        assert "not a safe folder name" in line or "no '..'" in line, line
    assert not root.exists() and not (tmp_path / "escaped").exists()
    assert not (tmp_path / "up").exists()


def test_run_folder_must_resolve_inside_output_root(tmp_path):
    """A run_id that is a symlink out of output_root is refused before anything is written."""
    root, elsewhere = tmp_path / "rec", tmp_path / "elsewhere"
    root.mkdir()
    elsewhere.mkdir()
    (root / "link").symlink_to(elsewhere)
    with pytest.raises(rundir.RunDirError, match="not inside output_root"):
        pipeline.run(_cfg(root, "run_id=link"))
    assert list(elsewhere.iterdir()) == []


# -- 6. I/O errors -----------------------------------------------------------------------------
def _limit_file_size(limit: int):
    def pre():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return pre


def test_file_too_large_ends_the_run_with_one_line_and_is_recorded(tmp_path):
    """run.mcap hits the file-size limit (EFBIG) mid-run: one error line naming run.mcap and
    the reason, exit 1, summary.json (small enough to be written) says incomplete and why."""
    root = tmp_path / "rec"
    r = subprocess.run([PY, "experiments/run.py", *KIN, f"output_root={root}", "run_id=big"],
                       cwd=ROOT, env=cli_env(), capture_output=True, text=True, timeout=240,
                       preexec_fn=_limit_file_size(16_000))
    (line,) = _error_lines(r)
    mcap = root / "big" / "run.mcap"
    assert f"cannot write {mcap}" in line and "File too large" in line, line
    s = json.loads((root / "big" / "summary.json").read_text())
    assert s["complete"] is False and s["io_error"]["file"] == str(mcap)
    assert "File too large" in s["failure_reason"] and s["end"] == "failure"
    assert mcapio.read(mcap).truncated  # what fitted is kept (cut at the limit)
    # the next run (without the limit) redoes it
    assert pipeline.run(_cfg(root, "run_id=big"))["complete"]


def test_run_folder_that_cannot_be_made_is_one_line(tmp_path):
    """The run folder's place holds a file: one line naming it and the reason, no traceback,
    the file untouched."""
    root = tmp_path / "rec"
    root.mkdir()
    (root / "blocked").write_text("not a folder")
    (line,) = _error_lines(run_cli("experiments/run.py", *KIN, f"output_root={root}",
                                   "run_id=blocked"))
    assert line.startswith(f"error: cannot write {root / 'blocked'}") and "exists" in line, line
    assert (root / "blocked").read_text() == "not a folder"


# -- 4. sweep folders (unit level) ------------------------------------------------------------
def test_job_folders_are_single_components_and_distinct_per_config():
    exclude = ["sweep_name", "output_root", "run_id", "force", "knowledge.files"]
    a = sweepdirs.job_subdir("seed=0", ["seed=0", "knowledge.files=[blocks.lisp]"], exclude)
    b = sweepdirs.job_subdir("seed=0", ["seed=0", "knowledge.files=[letters.lisp]"], exclude)
    c = sweepdirs.job_subdir("seed=0", ["seed=0", "sweep_name=x", "force=true"], exclude)
    assert len({a, b, c}) == 3 and c == "seed=0"
    evil = sweepdirs.job_subdir("goal=(a/../../b)", ["goal='(a/../../b)'"], exclude)
    assert "/" not in evil and Path(evil).name == evil
    long = sweepdirs.job_subdir("g=" + "x" * 400, ["g=" + "x" * 400], exclude)
    assert len(long.encode()) <= sweepdirs.MAX_NAME and "/" not in long
    one = sweepdirs.sweep_name("", ["seed=range(2)", "layout=a,b"])
    assert one == sweepdirs.sweep_name(None, ["layout=a,b", "seed=range(2)", "force=true"])
    assert one != sweepdirs.sweep_name("", ["seed=range(3)", "layout=a,b"])
    assert spec.make_spec(compose_cfg(KIN)).run_id.startswith("partial_L-")


# -- 4, 5. sweeps (command line) ---------------------------------------------------------------
def _multirun(root: Path, *args: str) -> subprocess.CompletedProcess:
    return run_cli("experiments/run.py", "-m", "sim=kinematic", "recording=off",
                   f"output_root={root}", *args)


@pytest.mark.slow
def test_sweep_over_knowledge_files_has_a_folder_per_job(tmp_path):
    """knowledge.files is left out of the folder names (paths): its jobs still get a folder
    each (a hash of the value), and the table one distinct row per job."""
    r = _multirun(tmp_path, "layout=partial_L", "sweep_name=k",
                  "knowledge.files=[blocks.lisp,moves.lisp,letters.lisp],[blocks.lisp,letters.lisp]")
    assert r.returncode == 0, r.stdout + r.stderr
    table = pd.read_csv(tmp_path / "sweeps" / "k" / "summary.csv")
    assert len(table) == 2 and table["job"].nunique() == 2
    assert table["config_hash"].nunique() == 2 and table["complete"].all()


def test_sweep_layout_checks():
    sweepdirs.check_distinct(["seed=0", "seed=1"])
    with pytest.raises(sweepdirs.SweepError, match="2 jobs .* share the folder 'seed=1'"):
        sweepdirs.check_distinct(["seed=1", "seed=0", "seed=1"])
    sweepdirs.check_overrides(["seed=0,1", "sweep_name=x", "output_root=/tmp/o"])
    for bad in ("sweep_name=a,b", "output_root=range(2)", "run_id=a,b"):
        with pytest.raises(sweepdirs.SweepError, match="cannot vary"):
            sweepdirs.check_overrides(["seed=0,1", bad])


@pytest.mark.parametrize("args", [("seed=1,1",), ("seed=0", "sweep_name=a,b")])
def test_sweep_that_cannot_have_a_folder_per_job_is_refused_before_any_job(tmp_path, args):
    """A repeated value would run two jobs into one folder (at once, with two workers); a
    sweep over sweep_name would put both names' jobs under the first: one line, nothing made."""
    line = _error_lines(_multirun(tmp_path, "layout=partial_L", *args))[0]
    assert ("share the folder" in line) if args[0] == "seed=1,1" else ("cannot vary" in line)
    assert not (tmp_path / "sweeps").exists() or not any((tmp_path / "sweeps").iterdir())


@pytest.mark.slow
def test_two_unnamed_sweeps_keep_their_tables(tmp_path):
    """Without sweep_name, each sweep gets a folder named after its arguments: the second
    sweep leaves the first's table alone; the same command again resumes into its folder."""
    r1 = _multirun(tmp_path, "layout=partial_L", "seed=0,1")
    r2 = _multirun(tmp_path, "layout=scattered", "seed=0,1")
    assert r1.returncode == 0 and r2.returncode == 0, r1.stderr + r2.stderr
    tables = sorted((tmp_path / "sweeps").glob("*/summary.csv"))
    assert len(tables) == 2
    layouts = sorted(tuple(sorted(set(pd.read_csv(t)["layout"]))) for t in tables)
    assert layouts == [("partial_L",), ("scattered",)]
    r3 = _multirun(tmp_path, "layout=partial_L", "seed=0,1")
    assert "0 run, 2 skipped (already complete)" in r3.stdout, r3.stdout
    assert len(list((tmp_path / "sweeps").glob("*/summary.csv"))) == 2


@pytest.mark.slow
@pytest.mark.parametrize("launcher", ["basic", "joblib"])
def test_sweep_prints_one_line_per_job_and_counts_crashes_apart(tmp_path, launcher):
    """One line per job (folder, end, moves) and a counter that is right under either
    launcher: a goal reached = succeeded, a run that ended without it = failed, a run that
    could not run (an unknown fault block: a bad input) = crashed."""
    extra = ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"] if launcher == "joblib" else []
    r = _multirun(tmp_path, "layout=partial_L", "solver=original,extended", "sweep_name=c",
                  "faults=none,push", "faults.block=zz", *extra)
    assert r.returncode == 0, r.stdout + r.stderr
    lines = [x for x in r.stdout.splitlines() if "| progress: " in x]
    assert len(lines) == 4 and not any(x.strip() in ("{", "}") for x in r.stdout.splitlines())
    seen = set()
    for x in lines:
        k = int(x.split("| progress: ")[1].split("/")[0])
        counts = [int(x.split(f" {w}")[0].split()[-1]) for w in ("succeeded,", "failed,",
                                                                   "crashed;")]
        assert sum(counts) == k, x  # never a running job counted as done or failed
        seen.add(k)
    assert seen == {1, 2, 3, 4}
    assert sum("crashed: " in x for x in lines) == 2
    assert any("recorded: " in x and "success (goal-achieved), 3 moves" in x for x in lines)
    assert "4/4 done: 1 succeeded, 1 failed, 2 crashed" in r.stdout, r.stdout


_INTERRUPT = """
import os, signal, subprocess, sys
p = subprocess.Popen(sys.argv[1:], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                     preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
for line in p.stdout:
    if "| progress: 2/" in line:
        p.send_signal(signal.SIGINT)
        break
out, err = p.communicate(timeout=200)
sys.stdout.write(f"rc={p.returncode}\\n")
sys.stderr.write(err)
"""


@pytest.mark.slow
def test_ctrl_c_during_a_sweep_is_one_line_and_keeps_what_ran(tmp_path):
    r = run_cli("-c", _INTERRUPT, PY, "experiments/run.py", "-m", "sim=kinematic",
                "recording=off", f"output_root={tmp_path}", "layout=random", "seed=range(12)",
                "sweep_name=i")
    assert "rc=0" not in r.stdout, r.stdout
    assert "Traceback" not in r.stderr, r.stderr
    ours = [x for x in r.stderr.splitlines() if x.strip() and "[HYDRA]" not in x]
    assert len(ours) == 1 and ours[0].startswith("interrupted: sweep stopped at "), r.stderr
    table = pd.read_csv(tmp_path / "sweeps" / "i" / "summary.csv")
    assert len(table) == 12 and (table["sweep_status"] == "succeeded").sum() >= 2
    assert (table["sweep_status"] == "not run").sum() >= 1
