"""``run.py viewer=spawn``: the run streamed live to a Rerun viewer. Headless here: the
"viewer" is the real ``rerun`` binary as a gRPC server saving what it receives
(``--serve-grpc --save``), or an in-memory sink; a viewer that cannot start (no display) is one
``error:`` line before the run starts."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import time
from pathlib import Path

import pytest
import rerun as rr
from rerun.chunk import RrdReader

from experiments import pipeline, spec
from experiments.live import LiveView
from robot.scene import FINGER_MIMIC
from tests.exp_helpers import PY, ROOT, cli_env, compose_cfg

REAL_RERUN = Path(PY).with_name("rerun")
PORT = 9876  # the live viewer's gRPC port (rerun's default)


def _fake_rerun(tmp: Path, body: str) -> dict[str, str]:
    bin_dir = tmp / "bin"
    bin_dir.mkdir()
    fake = bin_dir / "rerun"
    fake.write_text(f"#!/bin/sh\n{body}\n")
    fake.chmod(0o755)
    return dict(cli_env(), PATH=f"{bin_dir}{os.pathsep}{os.environ['PATH']}")


def _entities(rrd: Path, component: str = "") -> dict[str, int]:
    """Entity -> temporal rows (of chunks with ``component`` columns, if given); static
    entities with 0."""
    rows: dict[str, int] = {}
    for c in RrdReader(rrd).stream().to_chunks():
        if c.is_static:
            rows.setdefault(c.entity_path, 0)
        elif not component or any(f.name.startswith(component)
                                  for f in c.to_record_batch().schema):
            rows[c.entity_path] = rows.get(c.entity_path, 0) + c.num_rows
    return rows


def _port_free(port: int) -> bool:
    with socket.socket() as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def test_viewer_that_cannot_start_is_one_line(tmp_path):
    """No display: the viewer exits at once; run.py says so in one line (with the viewer's
    own reason), exit 1, and the run does not start."""
    env = _fake_rerun(tmp_path, 'echo "Error: neither WAYLAND_DISPLAY nor DISPLAY is set" >&2\n'
                                "exit 1")
    r = subprocess.run([PY, "experiments/run.py", "sim=kinematic", "layout=partial_L",
                        f"output_root={tmp_path / 'out'}", "viewer=spawn"], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.strip().splitlines() == [
        "error: rerun exited with status 1: Error: neither WAYLAND_DISPLAY nor DISPLAY is set "
        "(no display? try viewer=serve-web)"], r.stderr
    assert not (tmp_path / "out").exists()
    r = subprocess.run([PY, "experiments/run.py", "sim=kinematic", "viewer=nonsense",
                        f"output_root={tmp_path / 'out'}"], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and r.stderr.strip() == (
        "error: viewer=nonsense: expected one of none, spawn, serve-web"), r.stderr


def test_spawn_streams_the_run_to_a_headless_server(tmp_path):
    """The real rerun binary, headless (a gRPC server that saves what it receives), stands in
    for the viewer: the run's cycles, mind, events and blocks arrive while the run runs."""
    if not REAL_RERUN.exists():
        pytest.skip(f"rerun CLI missing ({REAL_RERUN})")
    if not _port_free(PORT):
        pytest.skip(f"port {PORT} is in use (a viewer running?)")
    saved = tmp_path / "live.rrd"
    env = _fake_rerun(tmp_path, f'exec "{REAL_RERUN}" --serve-grpc --save "{saved}" "$@"')
    r = subprocess.run([PY, "experiments/run.py", "sim=kinematic", "layout=partial_L",
                        f"output_root={tmp_path / 'out'}", "viewer=spawn", "quiet=true"],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=180)
    try:
        assert r.returncode == 0, r.stderr
        assert "streaming the run live to the Rerun viewer (pid " in r.stdout
        pid = int(r.stdout.split("(pid ")[1].split(")")[0])
        (summary,) = (tmp_path / "out").glob("*/summary.json")
        cycles = json.loads(summary.read_text())["cycles"]
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:  # the server writes what it received so far
            rows = _entities(saved) if saved.exists() else {}
            if rows.get("/metrics/moves", 0) >= cycles:
                break
            time.sleep(0.5)
    finally:
        if "pid" in locals():
            try:
                os.killpg(pid, signal.SIGTERM)  # the server this test started (its session)
            except ProcessLookupError:
                pass
    assert rows.get("/metrics/moves", 0) == cycles > 0, rows
    assert {"/mind/beliefs", "/mind/goal_stack", "/log/problem_solving", "/world/blocks/b5",
            "/world/targets"} <= set(rows), sorted(rows)


@pytest.mark.slow
def test_live_mujoco_robot_every_tick(tmp_path):
    """MuJoCo: the live stream carries the robot (URDF links, static) and its 13 joints and
    the blocks at every recorded tick, like the derived run.rrd."""
    sinks = []

    def connect(stream):
        sinks.append(rr.binary_stream(stream))

    live = LiveView(connect)
    s = spec.make_spec(compose_cfg(["sim=mujoco", "layout=partial_L"]))
    summary = pipeline.execute(s, tmp_path / "run", rrd=False, live=live)
    assert summary["success"]
    out = tmp_path / "live.rrd"
    out.write_bytes(sinks[0].read(flush=True) or b"")
    rows = _entities(out)
    poses = _entities(out, "Transform3D:")
    from experiments import mcapio

    ticks = len(mcapio.read(tmp_path / "run" / "run.mcap").topic("/mujoco/state"))
    joints = [e for e in rows if e.startswith("/world/talos/joints/")]
    assert len(joints) == 13 + len(FINGER_MIMIC)  # the URDF's moving joints and the fingers
    assert all(poses[e] == ticks for e in joints), (ticks, poses)
    assert poses["/world/blocks/b7"] == ticks
    assert any(e.startswith("/world/talos/visual_geometries/") for e in rows)
    assert rows["/metrics/moves"] == summary["cycles"]
