"""run.mcap determinism, replay --verify, truncation + recovery, and the .rrd view."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import pytest

from experiments import foxglove, mcapio, pipeline, replay, spec
from tests.exp_helpers import PY, RERUN, ROOT, cli_env, compose_cfg, run_cli


def _run(tmp: Path, name: str, extra: list[str] | None = None) -> Path:
    over = ["sim=kinematic", "layout=partial_L", *(extra or [])]
    s = spec.make_spec(compose_cfg(over))
    out = tmp / name
    pipeline.execute(s, out)
    return out


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> tuple[Path, Path]:
    tmp = tmp_path_factory.mktemp("runs")
    return _run(tmp, "a"), _run(tmp, "b")


def sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def test_same_config_same_bytes(runs):
    """Two runs of one config give byte-identical run.mcap files."""
    a, b = runs
    assert sha(a / "run.mcap") == sha(b / "run.mcap")
    sa, sb = (json.loads((d / "summary.json").read_text()) for d in runs)
    assert sa["final_state_hash"] == sb["final_state_hash"] and sa["complete"]
    assert sa["success"] and sa["moves"] == 3  # partial_L: the T in 3 moves
    assert (a / "learned_skills.lisp").is_file()


def test_summary_fields(runs):
    """summary.json carries the outcome and wall-clock timings."""
    s = json.loads((runs[0] / "summary.json").read_text())
    for k in ("layout", "solver", "sim", "goal", "seed", "success", "moves", "cycles",
              "problem_solving_cycles", "learned_skill_count", "sim_time",
              "final_state_hash", "complete", "failure_reason", "wall_clock"):
        assert k in s, k


def test_mcap_channels_and_metadata(runs):
    """The MCAP has the icarus and foxglove channels and the config metadata."""
    rec = mcapio.read(runs[0] / "run.mcap")
    assert not rec.truncated
    topics = {m.topic for m in rec.messages}
    assert {"/icarus/cycle", "/icarus/goal_stack", "/icarus/beliefs", "/icarus/events",
            "/icarus/learned", "/icarus/action/start", "/icarus/action/end", "/scene",
            "/tf"} <= topics
    assert {"icarus.run", "icarus.config", "icarus.versions", "icarus.result",
            "icarus.knowledge", "icarus.layout"} <= set(rec.metadata)
    assert rec.config()["sim"] == {"kind": "kinematic"}
    assert rec.metadata["icarus.run"]["schema_version"] == str(spec.SCHEMA_VERSION)
    assert rec.metadata["icarus.run"]["seed"] == "0"
    assert "mcap" in rec.metadata["icarus.versions"]
    # log_time is simulation time: non-decreasing, starting at 0
    times = [m.log_time for m in rec.messages]
    assert times == sorted(times) and times[0] == 0
    cycles = [m.json() for m in rec.topic("/icarus/cycle")]
    assert [m.log_time for m in rec.topic("/icarus/cycle")] == [
        round(c["sim_time"] * 1e9) for c in cycles]
    # JSON keys sorted, writer library pinned
    m = rec.topic("/icarus/cycle")[0]
    assert m.data == json.dumps(json.loads(m.data), sort_keys=True,
                                separators=(",", ":")).encode()
    from mcap.reader import make_reader

    with open(runs[0] / "run.mcap", "rb") as f:
        assert make_reader(f).get_header().library.startswith("icarus-mahru-recorder/")


def test_foxglove_channels_are_protobuf(runs):
    """/scene and /tf: Foxglove schema names, Protobuf encoding, a self-contained
    FileDescriptorSet as schema data (a reader with only that set decodes the messages)."""
    from google.protobuf import descriptor_pool, message_factory
    from google.protobuf.descriptor_pb2 import FileDescriptorSet
    from mcap.reader import make_reader

    with open(runs[0] / "run.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    by_topic = {c.topic: c for c in summary.channels.values()}
    for topic, name, proto in (("/scene", "foxglove.SceneUpdate", "foxglove/SceneUpdate.proto"),
                               ("/tf", "foxglove.FrameTransforms", "foxglove/FrameTransforms.proto")):
        ch = by_topic[topic]
        sc = summary.schemas[ch.schema_id]
        assert (sc.name, sc.encoding, ch.message_encoding) == (name, "protobuf", "protobuf")
        fds = FileDescriptorSet.FromString(sc.data)
        files = [fd.name for fd in fds.file]
        assert files[-1] == proto and len(files) == len(set(files))
        pool = descriptor_pool.DescriptorPool()
        for fd in fds.file:  # dependencies come first, or Add fails
            pool.Add(fd)
        cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(name))
        msg = cls.FromString(mcapio.read(runs[0] / "run.mcap").topic(topic)[-1].data)
        if topic == "/tf":
            frames = {t.child_frame_id for t in msg.transforms}
            assert {t.parent_frame_id for t in msg.transforms} == {"world"}
        else:
            frames = {e.id for e in msg.entities if e.cubes}
            assert "table" in frames
        assert {"block/b1", "block/b7"} <= frames, frames


def test_verify_identical(runs):
    """replay --verify re-executes and exits 0 printing the message count."""
    r = run_cli("experiments/replay.py", str(runs[0] / "run.mcap"), "--verify")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "messages compared" in r.stdout


def _doctor(src: Path, dst: Path, topic: str = "/icarus/goal_stack", nth: int = 0,
            change=None, schema_version: str | None = None) -> None:
    """Copy src with the ``nth`` payload of ``topic`` changed by ``change(dict)`` (default:
    the goal stack replaced; on a Protobuf channel ``change`` gets the decoded message), or
    only the recorded schema version changed."""
    if change is None:
        def change(d):
            d["goal_stack"] = ["(doctored)"]
    from mcap.writer import Writer

    rec = mcapio.iter_records(src)
    done = False
    with open(dst, "wb") as f:
        w = Writer(f)
        schemas, chans, topics, protos = {}, {}, {}, {}
        names = {}
        seen = 0
        for r in rec:
            n = type(r).__name__
            if n == "Header":
                w.start(r.profile, r.library)
            elif n == "Schema":
                schemas[r.id] = w.register_schema(r.name, r.encoding, r.data)
                names[r.id] = r.name
            elif n == "Channel":
                chans[r.id] = w.register_channel(r.topic, r.message_encoding, schemas[r.schema_id])
                topics[r.id] = r.topic
                if r.message_encoding == "protobuf":
                    protos[r.id] = names[r.schema_id]
            elif n == "Metadata":
                meta = dict(r.metadata)
                if r.name == "icarus.run" and schema_version is not None:
                    meta["schema_version"] = schema_version
                w.add_metadata(r.name, meta)
            elif n == "Message":
                data = r.data
                if topics[r.channel_id] == topic and not done and schema_version is None:
                    if seen == nth and r.channel_id in protos:
                        msg = foxglove.MESSAGES[protos[r.channel_id]].FromString(data)
                        change(msg)
                        data = foxglove.encode(msg)
                        done = True
                    elif seen == nth:
                        d = json.loads(data)
                        change(d)
                        data = json.dumps(d, sort_keys=True).encode()
                        done = True
                    seen += 1
                w.add_message(chans[r.channel_id], r.log_time, data, r.publish_time)
        w.finish()


def test_verify_reports_divergence(runs, tmp_path):
    """A doctored recording fails --verify naming cycle, channel and field."""
    bad = tmp_path / "bad.mcap"
    _doctor(runs[0] / "run.mcap", bad)
    n, line = replay.verify(bad)
    assert line is not None
    assert "channel /icarus/goal_stack" in line and "field goal_stack" in line
    assert "cycle 1" in line and "recorded" in line and "replayed" in line
    r = run_cli("experiments/replay.py", str(bad), "--verify")
    assert r.returncode == 1 and "goal_stack" in r.stdout


def test_verify_compares_protobuf_channels(runs, tmp_path):
    """--verify decodes the Protobuf /tf channel: a moved block frame is named by field;
    a -0.0 for 0.0 (equal decoded, different bytes) is caught too."""
    bad = tmp_path / "bad_tf.mcap"

    def move(msg):
        msg.transforms[0].translation.x += 0.001

    _doctor(runs[0] / "run.mcap", bad, topic="/tf", nth=2, change=move)
    n, line = replay.verify(bad)
    assert line is not None and "channel /tf" in line, line
    assert "field transforms[0].translation.x" in line, line
    signed = tmp_path / "signed_tf.mcap"

    def negate_zero(msg):
        t = next(t for t in msg.transforms if t.rotation.x == 0.0)
        t.rotation.x = -0.0

    _doctor(runs[0] / "run.mcap", signed, topic="/tf", nth=2, change=negate_zero)
    n, line = replay.verify(signed)
    assert line is not None and "channel /tf" in line and "protobuf bytes" in line, line


def test_truncated_streams_and_recovers(runs, tmp_path):
    """A file cut mid-way streams up to the cut; recover.py makes it a valid MCAP."""
    src = runs[0] / "run.mcap"
    full = mcapio.read(src)
    data = src.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    part = mcapio.read(cut)
    assert part.truncated and "icarus.config" in part.metadata
    assert 0 < len(part.messages) <= len(full.messages)
    assert [m.data for m in part.messages] == [m.data for m in full.messages[: len(part.messages)]]
    fixed = tmp_path / "fixed.mcap"
    r = run_cli("experiments/recover.py", str(cut), str(fixed))
    assert r.returncode == 0, r.stderr
    again = mcapio.read(fixed)
    assert not again.truncated and len(again.messages) == len(part.messages)
    from mcap.reader import make_reader

    with open(fixed, "rb") as f:  # the seeking reader needs the summary section
        assert sum(1 for _ in make_reader(f).iter_messages()) == len(part.messages)


def test_interrupt_keeps_record(tmp_path, monkeypatch):
    """An exception mid-episode writes complete=false with the error; run.mcap stays valid."""
    s = spec.make_spec(compose_cfg(["sim=kinematic"]))
    real = pipeline.episode

    def boom(agent, world, max_cycles):
        for i, rec in enumerate(real(agent, world, max_cycles)):
            yield rec
            if i == 0:
                raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "episode", boom)
    with pytest.raises(KeyboardInterrupt):
        pipeline.execute(s, tmp_path / "run")
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["complete"] is False and "KeyboardInterrupt" in summary["failure_reason"]
    rec = mcapio.read(tmp_path / "run" / "run.mcap")
    assert not rec.truncated and len(rec.topic("/icarus/cycle")) == 1


def test_rrd_readback_and_cli(runs, tmp_path):
    """run.rrd has the entities and timelines; rerun verifies it and converts the MCAP."""
    from rerun.chunk import RrdReader

    rrd = runs[0] / "run.rrd"
    chunks = RrdReader(rrd).stream().to_chunks()
    entities = {c.entity_path for c in chunks}
    timelines = {t for c in chunks for t in c.timeline_names}
    for e in ("/world/blocks/b1", "/mind/goal_stack", "/mind/beliefs",
              "/log/problem_solving", "/metrics/moves", "/world/table"):
        assert e in entities, (e, sorted(entities))
    assert timelines == {"cycle", "sim_t"}  # no wall-clock log_time timeline
    assert RrdReader(rrd).blueprints(), "no blueprint store"
    # regenerate from the MCAP alone
    again = tmp_path / "again.rrd"
    r = run_cli("experiments/replay.py", str(runs[0] / "run.mcap"), "--rrd", str(again))
    assert r.returncode == 0 and again.stat().st_size > 0, r.stderr
    rerun_cli_accepts(rrd, runs[0] / "run.mcap", tmp_path)


def rerun_cli_accepts(rrd: Path, mcap: Path, tmp: Path) -> None:
    """`rerun rrd verify` accepts the .rrd; `rerun mcap convert` (Rerun's own MCAP importer)
    reads the .mcap and turns /tf (Protobuf foxglove.FrameTransforms) into Transform3D data,
    one ``world -> block/<name>`` frame per block of the layout; its output verifies too.
    Skips (after the other checks of the caller) only when the rerun CLI is missing."""
    import subprocess

    from rerun.chunk import RrdReader

    if not RERUN.exists():
        pytest.skip(f"rerun CLI missing ({RERUN})")
    v = subprocess.run([str(RERUN), "rrd", "verify", str(rrd)], capture_output=True, text=True)
    assert v.returncode == 0, v.stdout + v.stderr
    out = tmp / f"{mcap.parent.name}-converted.rrd"
    c = subprocess.run([str(RERUN), "mcap", "convert", str(mcap), "--application-id",
                        "icarus_mahru", "-o", str(out)], capture_output=True, text=True)
    assert c.returncode == 0 and out.stat().st_size > 0, c.stderr
    v = subprocess.run([str(RERUN), "rrd", "verify", str(out)], capture_output=True, text=True)
    assert v.returncode == 0, v.stdout + v.stderr
    columns: dict[str, set[str]] = {}
    child_frames: set[str] = set()
    parent_frames: set[str] = set()
    for ch in RrdReader(out).stream().to_chunks():
        batch = ch.to_record_batch()
        columns.setdefault(ch.entity_path, set()).update(batch.schema.names)
        if ch.entity_path == "/tf" and "Transform3D:child_frame" in batch.schema.names:
            for col, acc in (("Transform3D:child_frame", child_frames),
                             ("Transform3D:parent_frame", parent_frames)):
                acc.update(f for row in batch.column(col).to_pylist() for f in row or ())
    assert {"/scene", "/tf"} <= set(columns) and any(e.startswith("/icarus") for e in columns)
    tf = columns["/tf"]
    assert {"Transform3D:translation", "Transform3D:quaternion", "Transform3D:child_frame",
            "Transform3D:parent_frame"} <= tf, sorted(tf)
    assert not any(n.startswith("McapMessage") for n in tf), sorted(tf)  # not kept raw
    layout = json.loads(mcapio.read(mcap).metadata["icarus.layout"]["blocks"])
    assert child_frames == {f"block/{b['name']}" for b in layout}, child_frames
    assert parent_frames == {"world"}
    # No Rerun lens for foxglove.SceneUpdate: decoded by Protobuf reflection, not raw bytes.
    assert "foxglove.SceneUpdate:message" in columns["/scene"], sorted(columns["/scene"])


def test_cycle_view(runs):
    """--cycle K prints that cycle's percepts, beliefs, goal stack and skill path."""
    r = run_cli("experiments/replay.py", str(runs[0] / "run.mcap"), "--cycle", "1")
    assert r.returncode == 0, r.stderr
    for word in ("percepts", "beliefs", "goal stack", "skill path"):
        assert word in r.stdout


def test_old_schema_version_is_named(runs, tmp_path, monkeypatch):
    """A recording of another schema version says which version it needs."""
    monkeypatch.setattr(mcapio, "SCHEMA_VERSION", 99)
    with pytest.raises(mcapio.RecordingError,
                       match=f"schema version {spec.SCHEMA_VERSION}; this code reads version 99"):
        mcapio.read(runs[0] / "run.mcap").check_version()
    monkeypatch.undo()
    # and on the command line: one error line, exit 1
    old = tmp_path / "old.mcap"
    _doctor(runs[0] / "run.mcap", old, schema_version="1")
    r = run_cli("experiments/replay.py", str(old), "--verify")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert f"schema version 1; this code reads version {spec.SCHEMA_VERSION}" in r.stderr


def test_run_cli_prints_location(tmp_path):
    """run.py prints where the recording went; a rerun skips (already complete)."""
    args = ["experiments/run.py", "sim=kinematic", "layout=partial_L", "recording=off",
            f"output_root={tmp_path}"]
    r = run_cli(*args)
    assert r.returncode == 0, r.stderr
    assert f"recorded: {tmp_path}" in r.stdout
    r2 = run_cli(*args)
    assert "skipped" in r2.stdout
    assert ROOT.exists()


_CUT_SCRIPT = """
import os, signal, sys
from pathlib import Path
from tests.exp_helpers import compose_cfg
from experiments import pipeline, spec
s = spec.make_spec(compose_cfg(["sim=kinematic"]))
how = sys.argv[2]
def cut(rec):
    if rec["cycle"] == 3:
        if how == "kill":
            os._exit(9)  # like SIGKILL: no cleanup at all
        os.kill(os.getpid(), signal.SIGTERM)
pipeline.execute(s, Path(sys.argv[1]), on_cycle=cut)
"""


def _cut_run(out: Path, how: str):
    import subprocess

    return subprocess.run([PY, "-c", _CUT_SCRIPT, str(out), how], cwd=ROOT, env=cli_env(),
                          capture_output=True, text=True, timeout=120)


def test_killed_run_keeps_its_record(tmp_path):
    """A process killed mid-episode (no cleanup): summary.json says incomplete, run.mcap
    streams exactly the cycles recorded before the cut, recover.py makes it valid."""
    out = tmp_path / "killed"
    r = _cut_run(out, "kill")
    assert r.returncode == 9, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and "did not finish" in summary["failure_reason"]
    part = mcapio.read(out / "run.mcap")
    assert part.truncated
    assert [m.json()["cycle"] for m in part.topic("/icarus/cycle")] == [1, 2, 3]
    fixed = tmp_path / "fixed.mcap"
    rc = run_cli("experiments/recover.py", str(out / "run.mcap"), str(fixed))
    assert rc.returncode == 0 and "messages" in rc.stdout, rc.stderr
    again = mcapio.read(fixed)
    assert not again.truncated and "icarus.recovered" in again.metadata
    assert [m.data for m in again.messages] == [m.data for m in part.messages]
    # a resumed run redoes it (its summary is not complete)
    assert pipeline.completed_summary(out, summary["config_hash"]) is None


def test_sigterm_closes_the_record(tmp_path):
    """SIGTERM mid-episode: recorded as incomplete (Terminated), run.mcap closed cleanly."""
    out = tmp_path / "term"
    r = _cut_run(out, "term")
    assert r.returncode != 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and "SIGTERM" in summary["failure_reason"]
    rec = mcapio.read(out / "run.mcap")
    assert not rec.truncated and len(rec.topic("/icarus/cycle")) == 3
    assert json.loads(rec.metadata["icarus.result"]["complete"]) is False
