"""hydra/launcher=ray: a sweep on a local 2-CPU Ray instance gives the basic launcher's
recordings byte for byte; hydra/launcher=ray_cluster runs a sweep on an existing Ray cluster
(a head started here on loopback) given its address, and a rerun there skips complete jobs.

Ray is told to stay on loopback (RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0: node address
127.0.0.1), to report no usage statistics, to keep its auth token in the test's folder and its
sessions in a temporary folder of its own (short: it holds Unix sockets), removed after."""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from pathlib import Path

import pandas as pd
import pytest

from tests.exp_helpers import PY, run_cli

pytestmark = pytest.mark.slow

JOBS = ("layout=partial_L,scattered,random", "sim=kinematic")
VOLATILE = {"wall_clock"}  # the only summary field that may differ between two launchers


def ray_env(tmp: Path) -> dict[str, str]:
    token = tmp / "ray_auth_token"
    token.write_text("0123456789abcdef" * 4)
    return {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_USAGE_STATS_ENABLED": "0",
            "RAY_AUTH_TOKEN_PATH": str(token), "RAY_DEDUP_LOGS": "0"}


@pytest.fixture
def ray_tmp():
    d = tempfile.mkdtemp(prefix="ray")
    yield d
    shutil.rmtree(d, ignore_errors=True)


def sweep(root: Path, *extra: str, env: dict[str, str] | None = None):
    return run_cli("experiments/run.py", "-m", *JOBS, f"output_root={root}", "sweep_name=r",
                   *extra, env=env)


def job_dirs(root: Path) -> list[Path]:
    return sorted(p.parent for p in (root / "sweeps" / "r").glob("*/summary.json"))


def same_recordings(a: Path, b: Path) -> None:
    """Same jobs, same summaries (but wall clock), run.mcap and learned skills byte-identical."""
    ja, jb = job_dirs(a), job_dirs(b)
    assert [p.name for p in ja] == [p.name for p in jb] and len(ja) == 3
    for x, y in zip(ja, jb, strict=True):
        sx, sy = (json.loads((p / "summary.json").read_text()) for p in (x, y))
        assert sx["complete"] and sy["complete"], (x, sx, sy)
        for s in (sx, sy):  # run.rrd is not byte-stable (Rerun), so neither is its size
            s.get("file_sizes", {}).pop("run.rrd", None)
        assert {k: v for k, v in sx.items() if k not in VOLATILE} == \
            {k: v for k, v in sy.items() if k not in VOLATILE}, x.name
        for f in ("run.mcap", "learned_skills.lisp"):
            assert (x / f).read_bytes() == (y / f).read_bytes(), f"{x.name}/{f} differs"


@pytest.fixture(scope="module")
def basic(tmp_path_factory) -> Path:
    """The 3 jobs under Hydra's basic launcher (in this process's order, one at a time)."""
    root = tmp_path_factory.mktemp("basic")
    r = sweep(root)
    assert r.returncode == 0, r.stdout + r.stderr
    return root


def test_ray_local_sweep_is_the_basic_sweep(tmp_path, basic, ray_tmp):
    """3 kinematic jobs on a local Ray instance (2 CPUs, no dashboard): each job's summary.json,
    the sweep's summary.csv, and recordings byte-identical to the basic launcher's."""
    t0 = time.monotonic()
    r = sweep(tmp_path / "ray", "hydra/launcher=ray", "hydra.launcher.ray.init.address=local",
              "+hydra.launcher.ray.init.num_cpus=2", "+hydra.launcher.ray.init.include_dashboard=false",
              f"+hydra.launcher.ray.init._temp_dir={ray_tmp}", env=ray_env(tmp_path))
    took = time.monotonic() - t0
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "Started a local Ray instance" in out  # (Hydra's own launcher lines are silenced)
    assert out.count("(_run_job pid=") >= 3  # the jobs' output came from Ray workers
    assert "sweep: 3 jobs" in r.stdout and "3 run, 0 skipped" in r.stdout
    same_recordings(basic, tmp_path / "ray")
    tables = [pd.read_csv(root / "sweeps" / "r" / "summary.csv") for root in (basic, tmp_path / "ray")]
    assert len(tables[1]) == 3 and tables[1]["complete"].all()
    keep = [c for c in tables[0].columns if c.split(".")[0] not in VOLATILE]
    pd.testing.assert_frame_equal(tables[0][keep], tables[1][keep])
    print(f"ray sweep of 3 jobs: {took:.1f} s")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_port(port: int, proc: subprocess.Popen, log: Path, timeout: float = 90) -> None:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        assert proc.poll() is None, log.read_text()
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.5)
    raise AssertionError(f"no Ray head on port {port} after {timeout} s: {log.read_text()}")


@pytest.fixture
def ray_head(tmp_path, ray_tmp):
    """A Ray head (2 CPUs, loopback only) in its own process group: (GCS port, client port)."""
    env = dict(os.environ, **ray_env(tmp_path))
    gcs, client = _free_port(), _free_port()
    log = tmp_path / "ray_head.log"
    with log.open("w") as f:
        proc = subprocess.Popen(
            [str(Path(PY).with_name("ray")), "start", "--head", "--block",
             "--node-ip-address=127.0.0.1", f"--port={gcs}", f"--ray-client-server-port={client}",
             "--num-cpus=2", "--include-dashboard=false", "--disable-usage-stats",
             f"--temp-dir={ray_tmp}"],
            env=env, stdout=f, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        _wait_port(client, proc, log)
        yield gcs, client, env
    finally:
        # `ray start --block` may take long to act on SIGTERM: then its group is killed (its
        # session folder, ray_tmp, goes with the fixture)
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=3)
        except subprocess.TimeoutExpired:
            pass
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(timeout=10)


def test_ray_cluster_sweep_and_resume(tmp_path, ray_head, basic):
    """An existing cluster by its (GCS) address: the sweep's recordings equal the basic
    launcher's; the rerun skips all 3 complete jobs. (Ray Client's ray:// address works too,
    docs/cluster.md, but its client server sometimes fails to start on a loaded 2-core
    machine, so the test does not depend on it.)"""
    gcs, client, env = ray_head
    r = sweep(tmp_path / "ray", "hydra/launcher=ray_cluster",
              f"hydra.launcher.ray.init.address=127.0.0.1:{gcs}", env=env)
    out = r.stdout + r.stderr
    assert r.returncode == 0, out
    assert "Connected to Ray cluster" in out and "3 run, 0 skipped" in r.stdout
    same_recordings(basic, tmp_path / "ray")
    stamps = {p: (p / "summary.json").stat().st_mtime_ns for p in job_dirs(tmp_path / "ray")}

    r2 = sweep(tmp_path / "ray", "hydra/launcher=ray_cluster",
               f"hydra.launcher.ray.init.address=127.0.0.1:{gcs}", env=env)
    assert r2.returncode == 0, r2.stdout + r2.stderr
    assert "0 run, 3 skipped (already complete)" in r2.stdout
    assert {p: (p / "summary.json").stat().st_mtime_ns for p in stamps} == stamps
