"""A kinematic run and a kinematic sweep's joblib workers import no simulator (mujoco,
pinocchio, rerun); the workers unpickle the launcher's shared state once each and run every
job as a sweep with one worker does; a job that changes the ConfigStore makes its worker
unpickle the state again."""

from __future__ import annotations

import json
import subprocess

import pytest
from hydra.core.config_store import ConfigStore

from experiments import jobstate
from tests.exp_helpers import PY, ROOT, cli_env, run_cli

HEAVY = ("mujoco", "pinocchio", "rerun", "robot.world", "robot.render")

# Written to a folder put first on PYTHONPATH: every process of the sweep (the main one, the
# loky workers) writes, at exit, which heavy modules it imported and the worker statistics.
SITE = """
import atexit, json, os, sys
def _dump():
    js = sys.modules.get("experiments.jobstate")
    with open(os.path.join({out!r}, f"{{os.getpid()}}.json"), "w") as f:
        json.dump({{"heavy": [m for m in {heavy!r} if m in sys.modules],
                   "jobstate": dict(js.stats) if js else None}}, f)
atexit.register(_dump)
"""


def test_kinematic_run_imports_no_simulator(tmp_path):
    """``experiments.run`` (schema with the sim fields) and a kinematic episode through the
    pipeline load none of mujoco, pinocchio or rerun."""
    code = ("import sys, json\n"
            "import experiments.run\n"
            "from experiments import pipeline, schema, spec\n"
            "cfg = schema.compose(['sim=kinematic', 'recording.rrd=false', 'layout=partial_L'])\n"
            f"s = pipeline.execute(spec.make_spec(cfg), {str(tmp_path / 'run')!r})\n"
            f"print(json.dumps([s['success'], [m for m in {HEAVY!r} if m in sys.modules]]))\n")
    done = subprocess.run([PY, "-c", code], cwd=ROOT, env=cli_env(), capture_output=True,
                          text=True, timeout=240)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1]) == [True, []]


def _sweep(tmp_path, name: str, workers: int):
    site, stats = tmp_path / f"site-{name}", tmp_path / f"stats-{name}"
    site.mkdir()
    stats.mkdir()
    (site / "sitecustomize.py").write_text(SITE.format(out=str(stats), heavy=HEAVY))
    r = run_cli("experiments/run.py", "-m", "sim=kinematic", "recording=off",
                "layout=partial_L", "seed=range(6)", f"output_root={tmp_path / name}",
                "sweep_name=t", "hydra/launcher=joblib", f"hydra.launcher.n_jobs={workers}",
                env={"PYTHONPATH": f"{site}:{ROOT}"})
    assert r.returncode == 0, r.stdout + r.stderr
    summaries = {p.parent.name: json.loads(p.read_text())
                 for p in (tmp_path / name / "sweeps" / "t").glob("*/summary.json")}
    return summaries, [json.loads(p.read_text()) for p in stats.glob("*.json")]


@pytest.mark.slow
def test_joblib_workers_share_state_and_import_no_simulator(tmp_path):
    one, _ = _sweep(tmp_path, "one", 1)
    two, procs = _sweep(tmp_path, "two", 2)
    assert len(one) == 6 and one.keys() == two.keys()
    for job, s in one.items():  # the same runs, whichever process ran them
        t = two[job]
        assert (s["config_hash"], s["final_state_hash"], s["moves"], s["success"]) == \
               (t["config_hash"], t["final_state_hash"], t["moves"], t["success"])
    assert all(p["heavy"] == [] for p in procs), procs
    workers = [p["jobstate"] for p in procs if p["jobstate"] and
               p["jobstate"]["unpickled"] + p["jobstate"]["reused"]]
    assert 1 <= len(workers) <= 2
    assert sum(w["unpickled"] + w["reused"] for w in workers) == 6
    assert all(w["unpickled"] == 1 and w["dropped"] == 0 for w in workers), workers


def _fake_state(store):
    class Singletons(dict):
        pass

    return (None, None, None, {"instances": Singletons({ConfigStore: store})})


def test_a_job_that_changes_the_store_drops_the_kept_state(monkeypatch):
    """Kept while the ConfigStore's content is as sent (an entry stored again with the same
    data included); dropped once a job stored other data."""
    store = ConfigStore.instance()
    store.store(group="icarus_test_jobstate", name="a", node={"x": 1})
    state = _fake_state(store)
    kept = (state, jobstate._signature(store))
    monkeypatch.setattr(jobstate, "_kept", type(jobstate._kept)())
    jobstate._keep("d1", kept)
    assert "d1" in jobstate._kept
    store.store(group="icarus_test_jobstate", name="a", node={"x": 1})  # same data again
    jobstate._keep("d1", kept)
    assert "d1" in jobstate._kept
    store.store(group="icarus_test_jobstate", name="a", node={"x": 2})
    jobstate._keep("d1", kept)
    assert "d1" not in jobstate._kept
    store.repo.pop("icarus_test_jobstate")


def test_other_calls_go_through_unchanged():
    calls = []

    def original(fn):
        return lambda *a, **k: calls.append((fn, a, k)) or (fn, a, k)

    def execute_job(*a):
        return a

    delayed = jobstate._wrap(original, execute_job, lambda obj: repr(obj).encode())
    other = delayed(print)(1, 2)
    assert other == (print, (1, 2), {})
    short = delayed(execute_job)(1, 2)  # not the launcher's six arguments
    assert short == (execute_job, (1, 2), {})
    shared = [object()] * 4
    a = delayed(execute_job)(0, ["seed=0"], *shared)
    b = delayed(execute_job)(1, ["seed=1"], *shared)
    assert a[0] is jobstate.run_shared and a[1][2] is b[1][2]  # one Shared per batch
    c = delayed(execute_job)(2, ["seed=2"], *shared[:3], object())
    assert c[1][2] is not b[1][2]

