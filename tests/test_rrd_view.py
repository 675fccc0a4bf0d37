"""The Rerun view, read back structurally (no display): the robot from its URDF moved by joint
transforms, beliefs with their changes, the nested goal stack, leveled events, block roles and
target cells, one plot per metric; and ``replay.py RUN --spawn / --serve-web``."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from experiments import mcapio
from experiments.mujoco_view import RobotView, RobotViewError
from experiments.rrd_mind import ROLE_COLORS, event_level, roles_and_targets
from tests.exp_helpers import PY, ROOT, cli_env, execute, run_cli
from tests.test_exp_mujoco import mujoco_rec, mujoco_runs  # noqa: F401 - shared fixtures

KIN = ["sim=kinematic", "layout=partial_L"]
MOVING = ("base_x", "base_y", "base_yaw", "torso_1_joint", "torso_2_joint",
          *(f"arm_right_{i}_joint" for i in range(1, 8)), "gripper_right_joint")


def _chunks(rrd: Path):
    from rerun.chunk import RrdReader

    return RrdReader(rrd).stream().to_chunks()


def _rows(chunks, entity: str, column: str) -> list:
    """``column``'s values on ``entity``, in (cycle, row) order, temporal rows only."""
    out = []
    for c in chunks:
        if c.entity_path == entity and not c.is_static:
            d = c.to_record_batch().to_pydict()
            if column in d:
                out += list(zip(d.get("cycle", [0] * c.num_rows), d["rerun.controls.RowId"],
                                d[column], strict=True))
    return [v for _, _, v in sorted(out, key=lambda x: (x[0], x[1]))]


def _rgb(packed: int) -> tuple[int, int, int]:
    return ((packed >> 24) & 255, (packed >> 16) & 255, (packed >> 8) & 255)


@pytest.fixture(scope="module")
def kin_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("view") / "run"
    execute(out, KIN, rrd=False)
    return out


# -- the robot, from the URDF and the recorded states ----------------------------------------
def test_qpos_layout_is_mujocos():
    """The joint order derived from the URDF alone is the compiled scene's qpos order, for a
    scene without robot collisions (whose fingers are fixed, as in the URDF; with them,
    tests/test_rrd_scene_joints.py)."""

    from domains.blocks.layout import from_mapping
    from robot.assets import talos_urdf
    from robot.scene import SceneConfig, build_spec

    layout = from_mapping({"name": "t", "blocks": [
        {"name": n, "x": x, "y": 0.0} for n, x in (("zz", 0.2), ("a1", -0.2), ("m", 0.0))]})
    model = build_spec(layout, SceneConfig(collisions=False)).compile()
    view = RobotView(talos_urdf(), ["zz", "a1", "m"])
    assert view.joints == MOVING and view.nq == model.nq and view.nv == model.nv
    for i, name in enumerate(view.joints):
        assert int(model.jnt_qposadr[model.joint(name).id]) == i
    for k, b in enumerate(view.blocks):
        assert int(model.jnt_qposadr[model.joint(f"{b}_joint").id]) == len(MOVING) + 7 * k


def test_bad_states_are_refused_by_name():
    from robot.assets import talos_urdf

    view = RobotView(talos_urdf(), ["b1"])
    good = [0.0] * (1 + view.nq + view.nv)
    with pytest.raises(RobotViewError, match="tick 1: 3 values, expected at least"):
        view.qpos([good, [0.0, 1.0, 2.0]])
    with pytest.raises(RobotViewError, match="tick 0: a value is not finite"):
        view.qpos([[0.0, float("nan"), *good[2:]]])
    with pytest.raises(RobotViewError, match="tick 0: dict"):
        view.qpos([{"x": 1}])


@pytest.mark.slow
def test_rrd_robot_by_links_and_joints(mujoco_runs, mujoco_rec, monkeypatch, tmp_path):  # noqa: F811
    """Named link meshes with their URDF material, static; 13 joint transforms per tick; no
    MuJoCo world is built to write it (build_world and MjModel refused)."""
    import mujoco

    from experiments import pipeline
    from experiments.rrd import mcap_to_rrd

    def refuse(*a, **k):
        raise AssertionError("a MuJoCo world was built")

    monkeypatch.setattr(pipeline, "build_world", refuse)
    monkeypatch.setattr(mujoco.MjModel, "from_xml_string", refuse)
    monkeypatch.setattr(mujoco.MjSpec, "compile", refuse)
    mcap = mujoco_runs[0] / "run.mcap"
    before = mcap.read_bytes()
    rrd = mcap_to_rrd(mcap, tmp_path / "view.rrd")
    assert mcap.read_bytes() == before
    chunks = _chunks(rrd)
    ticks = len(mujoco_rec.topic("/mujoco/state"))
    static = {c.entity_path: c for c in chunks if c.is_static}
    for link in ("base_link", "torso_2_link", *(f"arm_right_{i}_link" for i in range(1, 8))):
        e = f"/world/talos/visual_geometries/{link}/visual_0"
        cols = {f.name for c in chunks if c.entity_path == e for f in c.to_record_batch().schema}
        assert {"Asset3D:blob", "Asset3D:albedo_factor"} <= cols, (e, cols)
    assert not any("collision" in e or e.startswith("/world/robot/") for e in static)
    assert not [c for c in chunks if "/visual_geometries/" in c.entity_path and not c.is_static]
    for j in MOVING:
        e = f"/world/talos/joints/{j}"
        frames = _rows(chunks, e, "Transform3D:child_frame")
        assert len(frames) == ticks and len(_rows(chunks, e, "Transform3D:quaternion")) == ticks
    assert _rows(chunks, "/world/talos/joints/arm_right_4_joint",
                 "Transform3D:child_frame")[0] == ["arm_right_4_link"]
    root = static["/world/talos/world_link"].to_record_batch().to_pydict()
    assert root["Transform3D:parent_frame"] == [["tf#/world"]]
    # the joint values are the recorded ones: base_x's translation follows qpos[0]
    qx = [m.json()["state"][1] for m in mujoco_rec.topic("/mujoco/state")]
    tx = [t[0][0] for t in _rows(chunks, "/world/talos/joints/base_x", "Transform3D:translation")]
    assert np.allclose(tx, qx, atol=1e-5) and np.ptp(qx) > 0.05


# -- the mind: beliefs, goal stack, events, roles, targets ------------------------------------
@pytest.mark.slow
def test_rrd_mind_structured(mujoco_runs, mujoco_rec):  # noqa: F811
    chunks = _chunks(mujoco_runs[0] / "run.rrd")
    cycles = [m.json() for m in mujoco_rec.topic("/icarus/cycle")]
    # beliefs: per cycle, with exactly the set differences of consecutive cycles
    added = _rows(chunks, "/mind/beliefs", "added")
    removed = _rows(chunks, "/mind/beliefs", "removed")
    assert len(added) == len(removed) == len(cycles)
    prev: set[str] = set()
    for c, a, r in zip(cycles, added, removed, strict=True):
        cur = set(c["beliefs"])
        assert (a, r) == (sorted(cur - prev), sorted(prev - cur))
        prev = cur
    assert any(removed) and _rows(chunks, "/mind/beliefs", "count")[-1] == [len(prev)]
    # the goal stack, nested: the first subgoal one level under the goal
    stack = cycles[0]["goal_stack"]
    assert _rows(chunks, "/mind/goal_stack/g0", "goal")[0] == [stack[0]]
    assert _rows(chunks, "/mind/goal_stack/g0/g1", "goal")[0] == [stack[1]]
    # events: one TextLog per recorded event, level by kind
    kinds = [m.json()["event"]["kind"] for m in mujoco_rec.topic("/icarus/events")]
    levels = [v[0] for v in _rows(chunks, "/log/problem_solving", "TextLog:level")]
    assert levels == [event_level(k) for k in kinds] and "INFO" in levels
    texts = [v[0] for v in _rows(chunks, "/log/problem_solving", "TextLog:text")]
    assert any(t.startswith("bindings (letter-t") and "anchors b1 b2 b3 b4" in t for t in texts)
    # roles by colour: the chosen binding's anchors vs its free blocks, read from the events
    ev = next(m.json()["event"] for m in mujoco_rec.topic("/icarus/events")
              if m.json()["event"]["kind"] == "bindings")
    anchors = set(ev["chosen"]["anchors"])
    bound = set(ev["chosen"]["bindings"].values())
    assert anchors and bound - anchors
    for b in sorted(bound):
        colour = _rgb(_rows(chunks, f"/world/blocks/{b}", "Boxes3D:colors")[-1][0])
        assert colour == ROLE_COLORS["anchored" if b in anchors else "free"], b
    # target cells: where the moved blocks were released (independent of the binding maths)
    centers = _rows(chunks, "/world/targets", "Boxes3D:centers")[0]
    labels = _rows(chunks, "/world/targets", "Boxes3D:labels")[0]
    releases = {}
    for m in mujoco_rec.topic("/icarus/action/start"):
        parts = m.json()["action"].strip("()").split()
        if parts[0] == "*release":
            releases[parts[1]] = (float(parts[2]), float(parts[3]))
    assert sorted(label.split()[0] for label in labels) == sorted(bound - anchors)
    for label, (x, y, _) in zip(labels, centers, strict=True):
        rx, ry = releases[label.split()[0]]
        assert abs(x - rx) < 0.003 and abs(y - ry) < 0.003, (label, x, y, rx, ry)


def test_roles_and_targets_from_an_event():
    ev = {"kind": "bindings", "chosen": {"anchors": ["a"], "bindings": {"?x": "a", "?y": "c"}},
          "satisfied": [], "left_out": ["(next-on-y-axis c a)", "(no-such x y)", "junk"]}
    pos = {"a": (0.1, 0.2), "c": (0.5, 0.5), "d": (0.0, 0.0)}
    roles, targets = roles_and_targets(ev, pos, 0.05)
    assert roles == {"a": "anchored", "c": "free", "d": "unbound"}
    assert targets == {"c": pytest.approx((0.1, 0.25))}
    assert event_level("action-failed") == "ERROR" and event_level("backtrack") == "WARN"
    assert event_level("push") == "INFO" and event_level("something-new") == "DEBUG"


def test_blueprint_plots_apart(kin_run, tmp_path):
    """One view per metric (moves and cycles never share axes), the scene and mind panels."""
    from rerun.chunk import RrdReader

    from experiments.rrd import mcap_to_rrd

    rrd = mcap_to_rrd(kin_run / "run.mcap", tmp_path / "k.rrd")
    reader = RrdReader(rrd)
    views = []
    for c in reader.stream(store=reader.blueprints()[0]).to_chunks():
        d = c.to_record_batch().to_pydict()
        if "ViewBlueprint:space_origin" in d:
            views.append((d["ViewBlueprint:class_identifier"][0][0],
                          d["ViewBlueprint:space_origin"][0][0]))
    series = sorted(o for k, o in views if k == "TimeSeries")
    assert series == ["metrics/cycles", "metrics/moves", "metrics/problem_solving_cycles"]
    assert ("3D", "world") in views and ("TextLog", "log") in views
    assert ("Dataframe", "mind/beliefs") in views


# -- replay.py RUN: a folder, --spawn, --serve-web --------------------------------------------
def _fake_rerun(tmp: Path, status: int = 0) -> dict[str, str]:
    bin_dir = tmp / "bin"
    bin_dir.mkdir(exist_ok=True)
    fake = bin_dir / "rerun"
    fake.write_text(f'#!/bin/sh\necho "$@" >> "{tmp}/calls"\nexit {status}\n')
    fake.chmod(0o755)
    return dict(cli_env(), PATH=f"{bin_dir}{os.pathsep}{os.environ['PATH']}")


def test_replay_takes_a_run_folder(kin_run):
    r = run_cli("experiments/replay.py", str(kin_run))
    assert r.returncode == 0 and "cycles: 1.." in r.stdout and "complete" in r.stdout


def test_spawn_derives_the_rrd_once(kin_run, tmp_path):
    env = _fake_rerun(tmp_path)
    rrd = kin_run / "run.rrd"
    rrd.unlink(missing_ok=True)

    def spawn():
        return subprocess.run([PY, "experiments/replay.py", str(kin_run), "--spawn"], cwd=ROOT,
                              env=env, capture_output=True, text=True, timeout=120)

    r = spawn()
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "calls").read_text().split() == [str(rrd)] and rrd.is_file()
    stamp = rrd.stat().st_mtime_ns
    assert spawn().returncode == 0 and rrd.stat().st_mtime_ns == stamp  # fresh: reused
    t = time.time() + 5
    os.utime(kin_run / "run.mcap", (t, t))  # the recording is newer: derived again
    assert spawn().returncode == 0 and rrd.stat().st_mtime_ns > stamp
    (tmp_path / "failing").mkdir()
    bad = subprocess.run([PY, "experiments/replay.py", str(kin_run), "--spawn"], cwd=ROOT,
                         env=_fake_rerun(tmp_path / "failing", 3), capture_output=True,
                         text=True, timeout=120)
    errors = [line for line in bad.stderr.splitlines() if line.startswith("error: ")]
    assert bad.returncode == 1 and "Traceback" not in bad.stderr
    assert errors == ["error: rerun exited with status 3 (no display? try --serve-web)"]


def test_no_run_in_folder(tmp_path):
    r = run_cli("experiments/replay.py", str(tmp_path), "--spawn")
    assert r.returncode == 1 and r.stderr == (f"error: {tmp_path}: a directory without "
                                              "run.mcap (expected a run folder or a recording "
                                              "file)\n")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def test_serve_web_answers_on_loopback_then_stops(kin_run):
    web, grpc = _free_port(), _free_port()
    proc = subprocess.Popen(
        [PY, "experiments/replay.py", str(kin_run), "--serve-web", "--web-port", str(web),
         "--grpc-port", str(grpc)], cwd=ROOT, env=cli_env(), stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    try:
        deadline, status = time.monotonic() + 90, None
        while time.monotonic() < deadline and proc.poll() is None:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=2) as resp:
                    status = resp.status
                    break
            except OSError:
                time.sleep(0.3)
        assert status == 200, proc.stderr.read() if proc.poll() is not None else "no answer"
        assert _listening(grpc)
    finally:
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0
    assert f"ssh -L {web}:localhost:{web} -L {grpc}:localhost:{grpc}" in out
    assert f"http://localhost:{web}/?url=rerun%2Bhttp%3A%2F%2Flocalhost%3A{grpc}%2Fproxy" in out
    time.sleep(0.5)
    assert not _listening(web) and not _listening(grpc)


def test_rrd_of_a_kinematic_run_has_roles(kin_run, tmp_path):
    from experiments.rrd import mcap_to_rrd

    rrd = mcap_to_rrd(kin_run / "run.mcap", tmp_path / "k.rrd")
    chunks = _chunks(rrd)
    rec = mcapio.read(kin_run / "run.mcap")
    names = [b["name"] for b in json.loads(rec.metadata["icarus.layout"]["blocks"])]
    for b in names:
        assert _rows(chunks, f"/world/blocks/{b}", "role"), b
    assert not any(c.entity_path.startswith("/world/talos") for c in chunks)


def test_joint_order_is_depth_first():
    """Siblings' subtrees come one after the other (MuJoCo's body order), not level by level."""
    from experiments.mujoco_view import moving_joints

    def joint(name, parent, child, kind="revolute"):
        return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
                f'<child link="{child}"/></joint>')

    links = "".join(f'<link name="{n}"/>' for n in ("r", "a", "a2", "b", "b2", "c"))
    text = (f'<robot name="x">{links}' + joint("ja", "r", "a") + joint("jb", "r", "b")
            + joint("ja2", "a", "a2") + joint("jb2", "b", "b2") + joint("jc", "a2", "c", "fixed")
            + "</robot>")
    assert moving_joints(text) == ("r", ("ja", "ja2", "jb", "jb2"))
    with pytest.raises(RobotViewError, match="type floating"):
        moving_joints(text.replace('name="jb" type="revolute"', 'name="jb" type="floating"'))
