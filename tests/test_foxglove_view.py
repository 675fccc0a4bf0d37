"""The Foxglove side of run.mcap: the robot's link frames agree with MuJoCo's own kinematics,
the meshes are sent once, the scene and joint states come at control rate, events are on a
leveled ``foxglove.Log``, every channel is validated against the schema its file stores, a
kinematic run has no robot channels, and the layout file in docs/ names only real topics."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from google.protobuf import descriptor_pool, message_factory
from google.protobuf.descriptor_pb2 import FileDescriptorSet
from mcap.reader import make_reader

from experiments import foxglove, pipeline
from experiments.foxglove_robot import CHANNELS as ROBOT_CHANNELS
from experiments.foxglove_robot import quat_mul, quat_rotate
from experiments.recorded import recorded_spec
from experiments.recorder import DETERMINISTIC_TOPICS
from tests.exp_helpers import ROOT, execute
from tests.jsonschema_subset import errors
from tests.test_exp_mujoco import mujoco_rec, mujoco_runs  # noqa: F401 - shared fixtures

LAYOUT = ROOT / "docs" / "foxglove-layout.json"


def channel_problems(path: Path) -> tuple[Counter, list[str]]:
    """(messages per topic, problems): every message of every channel checked against the
    schema stored in the file itself: JSON against its JSON Schema, Protobuf parsed with the
    file's FileDescriptorSet and re-serialized (deterministic) to the very same bytes (no
    unknown or missing field)."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        classes, schemas, bad, count = {}, {}, [], Counter()
        for ch in summary.channels.values():
            sc = summary.schemas[ch.schema_id]
            if ch.topic not in DETERMINISTIC_TOPICS:
                bad.append(f"{ch.topic}: a channel replay --verify does not compare")
            if ch.message_encoding == "json" and sc.encoding == "jsonschema":
                schemas[ch.id] = json.loads(sc.data)
            elif ch.message_encoding == sc.encoding == "protobuf":
                pool = descriptor_pool.DescriptorPool()
                for fd in FileDescriptorSet.FromString(sc.data).file:
                    pool.Add(fd)
                classes[ch.id] = message_factory.GetMessageClass(
                    pool.FindMessageTypeByName(sc.name))
            else:
                bad.append(f"{ch.topic}: encoding {ch.message_encoding}/{sc.encoding}")
        for _, ch, m in reader.iter_messages():
            count[ch.topic] += 1
            if ch.id in schemas:
                bad += [f"{ch.topic}: {e}" for e in errors(json.loads(m.data), schemas[ch.id])]
            elif ch.id in classes:
                msg = classes[ch.id].FromString(m.data)
                msg.DiscardUnknownFields()  # kept by a re-serialization otherwise
                if msg.SerializeToString(deterministic=True) != m.data:
                    bad.append(f"{ch.topic} at {m.log_time}: does not round-trip")
    return count, bad


def frame_poses(transforms: list[dict]):
    """pose(frame) -> (position, quaternion xyzw) in ``world``, composing the tree."""
    edges = {}
    for msg in transforms:
        for t in msg["transforms"]:
            tr, ro = t["translation"], t["rotation"]
            edges[t["child_frame_id"]] = (t["parent_frame_id"],
                                          np.array([tr[k] for k in "xyz"]),
                                          np.array([ro[k] for k in "xyzw"]))

    def pose(frame: str):
        if frame == foxglove.WORLD_FRAME:
            return np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])
        parent, t, q = edges[frame]
        pt, pq = pose(parent)
        return pt + quat_rotate(pq, t), quat_mul(pq, q)

    return pose, set(edges)


@pytest.mark.slow
def test_link_frames_are_mujocos(mujoco_rec):  # noqa: F811
    """At several ticks, every MuJoCo body that is a URDF link sits where /robot/tf_static +
    /robot/tf put its frame, and every block where /tf puts it (to 1e-9 m)."""
    spec = recorded_spec(mujoco_rec)
    world = pipeline.build_world(spec, pipeline.build_layout(spec))
    static = mujoco_rec.topic("/robot/tf_static")[0].decoded()
    states, tfs, blocks = (mujoco_rec.topic(t) for t in ("/mujoco/state", "/robot/tf", "/tf"))
    assert len(states) == len(tfs) == len(blocks)
    for k in (0, len(states) // 3, len(states) - 1):
        world.restore_state(np.asarray(states[k].json()["state"], dtype=float))
        pose, frames = frame_poses([static, tfs[k].decoded(), blocks[k].decoded()])
        checked = 0
        for i in range(world.model.nbody):
            name = world.model.body(i).name
            frame = f"block/{name}" if f"block/{name}" in frames else name
            if frame not in frames:
                continue
            p, q = pose(frame)
            mq = world.data.xquat[i][[1, 2, 3, 0]]
            assert np.linalg.norm(p - world.data.xpos[i]) < 1e-9, (k, name)
            assert abs(abs(float(np.dot(mq, q))) - 1) < 1e-9, (k, name)
            checked += 1
        assert checked >= 20, checked


@pytest.mark.slow
def test_robot_channels_rates_and_log(mujoco_rec):  # noqa: F811
    """Meshes and fixed frames once; joint frames, joint states, scene and block frames at
    every control tick; events on /log with levels."""
    ticks = len(mujoco_rec.topic("/mujoco/state"))
    for topic in ("/robot/tf", "/robot/joint_states", "/scene", "/tf"):
        assert len(mujoco_rec.topic(topic)) == ticks, topic
    assert len(mujoco_rec.topic("/robot/scene")) == len(mujoco_rec.topic("/robot/tf_static")) == 1
    scene = mujoco_rec.topic("/robot/scene")[0].decoded()
    models = [m for e in scene["entities"] for m in e["models"]]
    assert len(models) > 30 and all(m["media_type"] == "model/stl" and m["data"] for m in models)
    assert all(e["frame_locked"] and e["frame_id"] == e["id"].removeprefix("robot/")
               for e in scene["entities"])
    assert not any("/" in kv["value"] and kv["value"].startswith("/")
                   for e in scene["entities"] for kv in e["metadata"])  # no machine paths
    js = mujoco_rec.topic("/robot/joint_states")[ticks // 2].decoded()
    names = [j["name"] for j in js["joints"]]
    assert names[:3] == ["base_x", "base_y", "base_yaw"] and "arm_right_4_joint" in names
    state = mujoco_rec.topic("/mujoco/state")[ticks // 2].json()["state"]
    assert [j["position"] for j in js["joints"]] == state[1:1 + len(names)]
    logs = [m.decoded() for m in mujoco_rec.topic("/log")]
    assert {"INFO", "DEBUG"} <= {g["level"] for g in logs}
    assert any(g["message"].startswith("push ") for g in logs)
    assert any(g["message"].startswith("end (succeeded)") for g in logs)


@pytest.mark.slow
def test_every_channel_validated(mujoco_runs, tmp_path):  # noqa: F811
    """MuJoCo and kinematic runs: every message conforms to the schema stored in its file;
    the kinematic world has no robot, so no robot channels."""
    count, bad = channel_problems(mujoco_runs[0] / "run.mcap")
    assert not bad, bad[:5]
    assert set(ROBOT_CHANNELS) <= set(count) and count["/log"] > 0
    execute(tmp_path / "k", ["sim=kinematic", "layout=partial_L"], rrd=False)
    count, bad = channel_problems(tmp_path / "k" / "run.mcap")
    assert not bad, bad[:5]
    assert not set(ROBOT_CHANNELS) & set(count) and count["/scene"] == count["/icarus/cycle"]
    assert count["/log"] > 0


def _replace_payload(src: Path, dst: Path, topic: str, nth: int, change) -> None:
    """Copy ``src`` with the raw bytes of the ``nth`` message of ``topic`` changed."""
    from mcap.writer import Writer

    with open(src, "rb") as f, open(dst, "wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        w = Writer(out)
        w.start("", "test")
        sids = {i: w.register_schema(s.name, s.encoding, s.data)
                for i, s in summary.schemas.items()}
        cids = {i: w.register_channel(c.topic, c.message_encoding, sids[c.schema_id])
                for i, c in summary.channels.items()}
        seen = 0
        for _, ch, m in reader.iter_messages():
            data = m.data
            if ch.topic == topic:
                data = change(data) if seen == nth else data
                seen += 1
            w.add_message(cids[ch.id], m.log_time, data, m.publish_time)
        w.finish()


def test_a_doctored_protobuf_message_is_caught(tmp_path):
    """The channel check is not vacuous: an unknown field appended to a /log message, or a
    message that is not Protobuf, is reported; the untouched copy passes."""
    execute(tmp_path / "k", ["sim=kinematic", "layout=partial_L"], rrd=False)
    src = tmp_path / "k" / "run.mcap"
    for name, change in (("same", lambda d: d),
                         ("extra", lambda d: d + b"\x98\x06\x01"),  # field 99, varint 1
                         ("garbage", lambda d: b"\xff" * 5)):
        out = tmp_path / f"{name}.mcap"
        _replace_payload(src, out, "/log", 1, change)
        try:
            _, bad = channel_problems(out)
        except Exception as exc:  # noqa: BLE001 - a parse error is a detection too
            bad = [str(exc)]
        assert bool(bad) == (name != "same"), (name, bad)


def test_layout_file_names_real_topics():
    """docs/foxglove-layout.json: valid JSON; the 3D, log and plot panels; every topic it
    names is one run.mcap has."""
    layout = json.loads(LAYOUT.read_text())
    configs = layout["configById"]
    kinds = {k.split("!")[0] for k in configs}
    assert {"3D", "RosOut", "Plot"} <= kinds, kinds
    text = json.dumps(configs)
    topics = set(DETERMINISTIC_TOPICS)
    named = set(_topics(configs))
    assert named and named <= topics, named - topics
    assert '"/log"' in text and "/robot/joint_states" in text


def _topics(node) -> list[str]:
    """Every topic a layout names: topic fields, and the topic of each message path."""
    out: list[str] = []
    if isinstance(node, dict):
        for k, v in node.items():
            if k in ("topic", "topicToRender") and isinstance(v, str):
                out.append(v)
            elif k in ("value", "path", "topicPath") and isinstance(v, str) and v.startswith("/"):
                out.append(v.split(".")[0])
            else:
                out += _topics(v)
        for k in node.get("topics", {}) if isinstance(node.get("topics"), dict) else ():
            out.append(k)
    elif isinstance(node, list):
        for v in node:
            out += _topics(v)
    return out
