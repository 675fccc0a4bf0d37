"""The recording layer on the real MuJoCo world (robot.world): byte-identical run.mcap,
replay --verify on a real recording and on a doctored one, exact state restore and offscreen
render of a cycle, the per-tick Rerun view. One shared pair of recordings per session."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from experiments import mcapio, pipeline, replay
from robot.scene import FINGER_MIMIC
from tests.exp_helpers import execute, run_cli
from tests.test_exp_record import _doctor, rerun_cli_accepts

pytestmark = pytest.mark.slow
OVERRIDES = ["sim=mujoco", "layout=partial_L"]


@pytest.fixture(scope="session")
def mujoco_runs(tmp_path_factory) -> tuple[Path, Path]:
    """Two runs of one MuJoCo config (the first with its .rrd)."""
    tmp = tmp_path_factory.mktemp("mujoco")
    execute(tmp / "a", OVERRIDES)
    execute(tmp / "b", OVERRIDES, rrd=False)
    return tmp / "a", tmp / "b"


@pytest.fixture(scope="session")
def mujoco_rec(mujoco_runs) -> mcapio.Recording:
    return mcapio.read(mujoco_runs[0] / "run.mcap")


def _sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def test_same_config_same_bytes(mujoco_runs):
    a, b = mujoco_runs
    assert _sha(a / "run.mcap") == _sha(b / "run.mcap")
    s = json.loads((a / "summary.json").read_text())
    assert s["complete"] and s["sim"] == "mujoco" and s["cycles"] > 0


def test_ticks_and_effective_config(mujoco_rec):
    """Every control tick has its state and controls; the effective MujocoConfig is recorded."""
    from robot.world import MujocoConfig

    states = [m.json() for m in mujoco_rec.topic("/mujoco/state")]
    ctrls = [m.json() for m in mujoco_rec.topic("/mujoco/ctrl")]
    assert [s["tick"] for s in states] == list(range(len(states))) == [c["tick"] for c in ctrls]
    cfg = MujocoConfig()
    steps = {round(b["time"] - a["time"], 9) for a, b in zip(states, states[1:], strict=False)}
    assert steps == {round(cfg.control_dt, 9)}
    assert len(states) - 1 >= cfg.ticks_per_cycle * (len(mujoco_rec.topic("/icarus/cycle")) - 1)
    sim = mujoco_rec.config()["sim"]
    assert sim["ticks_per_cycle"] == cfg.ticks_per_cycle and sim["ik"]["solver"] == cfg.ik.solver
    assert all(v is not None for v in sim.values())


def test_verify_real_recording_cli(mujoco_runs, mujoco_rec):
    """replay.py --verify re-executes the MuJoCo run: exit 0, every message compared."""
    r = run_cli("experiments/replay.py", str(mujoco_runs[0] / "run.mcap"), "--verify")
    assert r.returncode == 0, r.stdout + r.stderr
    n = sum(1 for m in mujoco_rec.messages if m.topic in replay.DETERMINISTIC_TOPICS)
    assert f"identical: {n} messages compared" in r.stdout
    assert n > 2 * len(mujoco_rec.topic("/mujoco/state")) > 0


def test_verify_doctored_recording(mujoco_runs, tmp_path, capsys):
    """One number of one recorded MuJoCo state changed: exit 1 naming cycle, channel, field
    and both values."""
    bad = tmp_path / "bad.mcap"
    original = {}

    def nudge(d):
        original["v"] = d["state"][7]
        d["state"][7] = d["state"][7] + 1e-6

    _doctor(mujoco_runs[0] / "run.mcap", bad, topic="/mujoco/state", nth=300, change=nudge)
    assert replay.main([str(bad), "--verify"]) == 1
    line = capsys.readouterr().out
    assert "channel /mujoco/state" in line and "field state[7]" in line and "cycle " in line
    assert f"replayed {json.dumps(original['v'])}" in line


def test_restore_cycle_state_and_render(mujoco_runs, mujoco_rec, tmp_path, request):
    """The recorded state of cycle K restores the exact block positions that cycle perceived;
    --render K OUT.png draws it offscreen."""
    spec = replay.recorded_spec(mujoco_rec)
    world = pipeline.build_world(spec, pipeline.build_layout(spec))
    cycles = [m.json()["cycle"] for m in mujoco_rec.topic("/icarus/cycle")]
    for k in (cycles[0], cycles[len(cycles) // 2], cycles[-1]):
        import numpy as np

        world.restore_state(np.asarray(replay.state_at_cycle(mujoco_rec, k)))
        rec, _ = replay.cycle_record(mujoco_rec, k)
        seen = {p[1]: p[2] for p in rec["percepts"] if p[0] == "block"}
        for name, pos in world.block_positions().items():
            assert [round(v, 4) for v in pos] == pytest.approx(
                [seen[name]["x"], seen[name]["y"], seen[name]["z"]], abs=1e-9), (k, name)
    png = tmp_path / "k.png"
    k = cycles[len(cycles) // 2]
    request.getfixturevalue("gl_backend")  # skips here, saying what to install, without GL
    r = run_cli("experiments/replay.py", str(mujoco_runs[0] / "run.mcap"), "--render", str(k),
                str(png), "--size", "160", "120")
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_rrd_robot_and_blocks_every_tick(mujoco_runs, mujoco_rec, tmp_path):
    """run.rrd: robot link meshes static, its joints moved every tick, blocks posed every
    tick, both timelines; rerun's own verifier and MCAP importer accept the files."""
    from rerun.chunk import RrdReader

    rrd = mujoco_runs[0] / "run.rrd"
    chunks = RrdReader(rrd).stream().to_chunks()
    ticks = len(mujoco_rec.topic("/mujoco/state"))
    rows: dict[str, int] = {}
    static: set[str] = set()
    for c in chunks:
        if c.is_static:
            static.add(c.entity_path)
        elif {"sim_t", "cycle"} <= set(c.timeline_names) and any(
                f.name.startswith("Transform3D:") for f in c.to_record_batch().schema):
            rows[c.entity_path] = rows.get(c.entity_path, 0) + c.num_rows  # poses
    robot = [e for e in static if e.startswith("/world/talos/visual_geometries/")]
    assert len(robot) > 10
    joints = [e for e in rows if e.startswith("/world/talos/joints/")]
    # the 13 moving joints of the URDF and the six finger hinges of the articulated gripper
    # (robot collisions are on by default)
    assert len(joints) == 13 + len(FINGER_MIMIC) and all(rows[e] == ticks for e in joints)
    for b in ("b1", "b6", "b7"):
        assert f"/world/blocks/{b}" in static and rows[f"/world/blocks/{b}"] == ticks
    assert {"/mind/goal_stack", "/mind/beliefs", "/log/problem_solving",
            "/metrics/moves"} <= {c.entity_path for c in chunks}
    rerun_cli_accepts(rrd, mujoco_runs[0] / "run.mcap", tmp_path)


def _letter_rows(png: Path):
    """Per image row, how many pixels are block blue (the blocks' colour)."""
    import numpy as np
    from PIL import Image

    a = np.asarray(Image.open(png).convert("RGB")).astype(int)
    blue = (a[..., 2] > a[..., 0] + 60) & (a[..., 2] > a[..., 1] + 20)
    return blue.sum(axis=1)


def test_render_last_top_reads_upright_arm_away(mujoco_runs, tmp_path, request):
    """``--render last OUT --camera top``: the final state from above, the T upright (its bar,
    the widest rows of blue, at the top of the image, not at the bottom as in ⊥) and the arm
    at rest, out of the way (more of the letter visible than with the arm as recorded, which
    hovers over the stem); front and overview render too; a bad K or camera is one line."""
    request.getfixturevalue("gl_backend")
    run = mujoco_runs[0]
    outs = {}
    for name, extra in (("top", []), ("recorded", ["--arm", "recorded"]),
                        ("front", ["--camera", "front"]), ("overview", ["--camera", "overview"])):
        png = tmp_path / f"{name}.png"
        cam = [] if "--camera" in extra else ["--camera", "top"]
        r = run_cli("experiments/replay.py", str(run), "--render", "last", str(png),
                    "--size", "320", "240", *cam, *extra)
        assert r.returncode == 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", r.stderr
        outs[name] = _letter_rows(png)
    rows = outs["top"]
    lit = [i for i, n in enumerate(rows) if n > 0]
    top, bottom = rows[lit[0]:lit[0] + len(lit) // 4], rows[lit[-1] - len(lit) // 4:lit[-1] + 1]
    assert top.mean() > 2 * bottom.mean(), (top, bottom)  # T, not ⊥
    assert outs["top"].sum() > 1.2 * outs["recorded"].sum()  # the arm hid part of the letter
    assert outs["front"].sum() > 0 and outs["overview"].sum() > 0
    r = run_cli("experiments/replay.py", str(run), "--render", "end", str(tmp_path / "x.png"))
    assert r.returncode == 2 and "K must be a cycle number or 'last'" in r.stderr
    r = run_cli("experiments/replay.py", str(run), "--render", "last", str(tmp_path / "x.png"),
                "--camera", "side")
    assert r.returncode == 2 and "invalid choice: 'side'" in r.stderr
