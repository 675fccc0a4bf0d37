"""The fast recording path writes exactly the bytes of the reference path: templates of
Protobuf messages against ``SerializeToString(deterministic=True)``, cached float texts
against ``json.dumps``, the lean MCAP writer against mcap's own ``Writer``, and a whole MuJoCo
run.mcap both ways."""

from __future__ import annotations

import hashlib
import io
import json
import math
import random
import struct

import numpy as np
import pytest
from mcap.writer import CompressionType, Writer

from experiments import foxglove, pipeline, recorder, spec
from experiments.foxglove_robot import RobotScene
from experiments.mcapbatch import BatchWriter
from experiments.tickcodec import ProtoTemplate, VectorJson, sentinels, timestamp_bytes
from tests.exp_helpers import compose_cfg
from tests.test_exp_mujoco import mujoco_runs  # noqa: F401 - shared fixture

EDGE = [0.0, -0.0, 1.0, -1.0, 1e-300, -5e-324, 1e308, math.pi, 0.1, 1e16, 1e-5, 123456.789,
        float("nan"), float("inf")]
TIMES = [0, 1, 999_999_999, 1_000_000_000, 1_500_000_000, 20_000_000, 2**40, 34_500_000_000]


def _values(rng: random.Random, n: int) -> np.ndarray:
    out = []
    for _ in range(n):
        r = rng.random()
        out.append(rng.choice(EDGE) if r < 0.4 else rng.uniform(-3, 3) * 10 ** rng.randint(-20, 5))
    return np.array(out, dtype=np.float64)


@pytest.fixture(scope="module")
def scene() -> RobotScene:
    table = {"xmin": -0.6, "xmax": 0.6, "ymin": -0.3, "ymax": 0.3, "height": 0.75}
    return RobotScene.talos([f"b{i}" for i in range(1, 8)], table, 0.05)


def test_templates_equal_the_protobuf_classes(scene):
    """Random, zero, negative-zero, NaN and infinite slot values, times on and off whole
    seconds: every templated per-tick message equals the reference serialization."""
    rng = random.Random(7)
    n, k = len(scene.moving), len(scene.blocks)
    for trial in range(300):
        t = rng.choice(TIMES) if trial % 2 else rng.randrange(0, 10**11)
        pose, qv, b = _values(rng, 7 * n).reshape(n, 7), _values(rng, 2 * n).reshape(n, 2), \
            _values(rng, 7 * k).reshape(k, 7)
        if trial % 5 == 0:
            pose[:, :2] = 0.0  # the structural zeros of joints turning about z
        ref = dict(scene._messages(t, pose[:, :3], pose[:, 3:], qv[:, 0], qv[:, 1], b))
        if scene._templates is None:
            scene._templates = scene._make_templates(0)
        tf, js, sc, blocks = scene._templates
        ts = timestamp_bytes(t)
        for topic, tpl, vals in (("/robot/tf", tf, pose), ("/robot/joint_states", js, qv),
                                 ("/scene", sc, b), ("/tf", blocks, b)):
            assert tpl.encode(t, vals, ts) == foxglove.encode(ref[topic]), (trial, topic, t)


def test_tick_bytes_equal_tick(scene):
    """The fast path of a tick and the reference path give the same payloads."""
    rng = np.random.default_rng(3)
    for _ in range(50):
        state = rng.normal(size=1 + scene.nq + scene.nv + 20)
        state[rng.random(state.size) < 0.3] = 0.0
        fast = scene.tick_bytes(20_000_000, state)
        ref = [(topic, foxglove.encode(m)) for topic, m in scene.tick(20_000_000, state)]
        assert fast == ref


def test_template_refuses_what_it_cannot_lay_out():
    """A field kind not laid out here (fixed32, a packed repeated field) is refused when the
    template is made, never encoded wrong; the sentinels are NaNs no computation makes."""
    from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
    from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud

    ProtoTemplate(PointCloud(frame_id="f", data=b"\x00" * 4), 0)  # strings, bytes: fine
    with pytest.raises(ValueError, match="field type 7 is not templated"):
        ProtoTemplate(PointCloud(point_stride=4), 0)
    with pytest.raises(ValueError, match="packed repeated"):
        ProtoTemplate(LinePrimitive(indices=[1, 2]), 0)
    x = sentinels(1)[0]
    assert struct.pack("<d", x) != struct.pack("<d", float("nan"))


def test_vector_json_equals_json_dumps():
    """Cached float texts: vectors that change in some places, keep others, change length,
    hold NaN or infinity: always ``json.dumps(..., sort_keys=True, separators=(",", ":"))``."""
    rng = random.Random(11)
    vj = VectorJson("state")
    v = _values(rng, 40)
    v = np.where(np.isfinite(v), v, 0.0)
    for tick in range(400):
        change = rng.sample(range(len(v)), rng.randint(0, len(v)))
        v = v.copy()
        for i in change:
            v[i] = rng.choice([*EDGE, rng.uniform(-1, 1)])
        if tick % 97 == 0:
            v = np.append(v, 0.5)  # another length
        time = tick * 0.02 if tick % 50 else float("nan") if tick == 100 else 1e-7 * tick
        ref = json.dumps({"state": v.tolist(), "tick": tick, "time": time}, sort_keys=True,
                         separators=(",", ":")).encode()
        assert vj.encode(tick, time, v) == ref, tick
    with pytest.raises(ValueError, match="sort before"):
        VectorJson("zzz")


@pytest.mark.parametrize("compression", [CompressionType.ZSTD, CompressionType.LZ4,
                                         CompressionType.NONE])
def test_batch_writer_equals_the_library_writer(compression):
    """Same calls (schemas, channels, messages of several channels across chunk boundaries,
    a message larger than a chunk, metadata, flushes; one message at a time or a batch at
    one time) -> the same file."""
    rng = random.Random(5)
    calls = []
    t = 0
    for i in range(3000):
        t += rng.choice([0, 0, 1, 20_000_000])
        size = 70_000 if i == 1234 else rng.randint(0, 300)
        calls.append(("msg", rng.randint(1, 3), t, rng.randbytes(size)))
        if i % 7 == 0:  # a tick's batch: several channels at one time, over chunk boundaries
            t += rng.choice([0, 1])
            calls.append(("batch", t, [(rng.randint(1, 3), rng.randbytes(rng.randint(0, 3000)))
                                       for _ in range(rng.randint(0, 6))]))
        if i % 211 == 0:
            calls.append(("flush",))
        if i % 997 == 0:
            calls.append(("meta", f"m{i}", {"k": str(i)}))
    calls.append(("batch", t + 5, []))  # no messages: nothing counted, not even the time
    files = []
    for cls in (Writer, BatchWriter):
        out = io.BytesIO()
        w = cls(out, chunk_size=4096, compression=compression)
        w.start(profile="", library="test")
        sid = w.register_schema("s", "jsonschema", b"{}")
        for topic in ("/a", "/b", "/c"):
            w.register_channel(topic, "json", sid)
        for c in calls:
            if c[0] == "msg":
                w.add_message(c[1], c[2], c[3], c[2])
            elif c[0] == "batch" and cls is Writer:
                for channel, data in c[2]:
                    w.add_message(channel, c[1], data, c[1])
            elif c[0] == "batch":
                w.add_messages(c[1], c[2])
            elif c[0] == "flush":
                w.flush()
            else:
                w.add_metadata(c[1], c[2])
        w.finish()
        files.append(out.getvalue())
    assert files[0] == files[1]


@pytest.mark.slow
def test_mujoco_run_same_bytes_both_paths(mujoco_runs, tmp_path, monkeypatch):  # noqa: F811
    """A MuJoCo run recorded through the reference path (mcap's Writer, json.dumps, the
    Protobuf classes) is byte for byte the run recorded through the fast path."""
    monkeypatch.setattr(recorder, "FAST", False)
    s = spec.make_spec(compose_cfg(["sim=mujoco", "layout=partial_L"]))
    pipeline.execute(s, tmp_path / "ref", rrd=False)

    def sha(p):
        return hashlib.sha256(p.read_bytes()).hexdigest()

    assert sha(tmp_path / "ref" / "run.mcap") == sha(mujoco_runs[1] / "run.mcap")
