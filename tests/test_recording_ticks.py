"""The per-tick shortcuts of the fast recording path give the reference bytes: one float
formatting pass shared by /mujoco/state, /mujoco/ctrl and the time (``TickJson``), one
gather for the robot's per-tick messages (``ProtoBundle``), and the once-only robot messages
kept per process only while the mesh files read the same bytes."""

from __future__ import annotations

import json
import math
import random
import struct

import numpy as np

from experiments import foxglove
from experiments.foxglove_robot import RobotScene
from experiments.tickcodec import ProtoBundle, ProtoTemplate, TickJson, VectorJson, sentinels, timestamp_bytes

# the texts json.dumps writes for these differ in form: exponents, -0.0, subnormals, the
# 1e16 switch to exponent form, 17-digit values, NaN and the infinities (json.dumps' own)
EDGE = [0.0, -0.0, 1.0, -1.0, 1e-5, 1e-4, 9.999999999999999e-05, 1e15, 1e16, 9999999999999998.0,
        1.2345678901234567e16, 1e22, 1e308, 1.7976931348623157e308, 5e-324, -5e-324, 2.2e-308,
        0.1, 1 / 3, math.pi, 123456.789, -2.5e-8, float("nan"), float("inf"), float("-inf")]


def _ref(key: str, tick: int, time: float, v) -> bytes:
    return json.dumps({key: [float(x) for x in v], "tick": tick, "time": float(time)},
                      sort_keys=True, separators=(",", ":")).encode()


def _random_float(rng: random.Random) -> float:
    r = rng.random()
    if r < 0.3:
        return rng.choice(EDGE)
    if r < 0.6:  # any bit pattern: every exponent, subnormals, NaN payloads
        return struct.unpack("<d", struct.pack("<Q", rng.getrandbits(64)))[0]
    return rng.uniform(-3, 3) * 10 ** rng.randint(-20, 20)


def test_float_texts_equal_json_on_many_values():
    """200,000 values, each at a position whose previous value differs or not: the cached
    texts are always ``json.dumps``' own."""
    rng = random.Random(1)
    vj = VectorJson("state")
    v = np.zeros(50)
    for tick in range(4000):
        v = v.copy()
        for i in rng.sample(range(50), rng.randint(0, 50)):
            v[i] = _random_float(rng)
        assert vj.encode(tick, tick * 0.02, v) == _ref("state", tick, tick * 0.02, v), tick


def test_tick_json_shares_texts_and_equals_json():
    """State and controls of one tick: the controls a run of the state (where
    mjSTATE_INTEGRATION keeps them) or not (moved, one value off by a bit, -0.0 for 0.0,
    NaN), the time the state's first value or not, other lengths, no controls at all."""
    rng = random.Random(2)
    tj = TickJson()
    state = np.array([_random_float(rng) for _ in range(60)])
    state[~np.isfinite(state)] = 0.5
    at = 30
    for tick in range(1500):
        state = state.copy()
        for i in rng.sample(range(len(state)), rng.randint(0, 12)):
            state[i] = _random_float(rng) if rng.random() < 0.2 else rng.uniform(-1, 1)
        case = tick % 9
        if case == 3:
            at = rng.randrange(0, len(state) - 8)  # the controls somewhere else
        ctrl = state[at:at + 8].copy()
        if case == 4:
            ctrl[rng.randrange(8)] = np.nextafter(ctrl[0], np.inf)  # not the state's bits
        elif case == 5:
            ctrl[ctrl == 0.0] = -0.0
            ctrl[0] = -0.0 if state[at] == 0.0 else ctrl[0]
        elif case == 6:
            ctrl = ctrl[:0]  # no actuators
        elif case == 7 and tick % 2:
            ctrl[2] = float("nan")
        time = float(state[0]) if tick % 3 else tick * 0.02
        if case == 8:  # equal numbers, other bits: the time's own text
            state[0], time = (-0.0, 0.0) if tick % 2 else (0.0, -0.0)
        if tick % 101 == 0:
            state = np.append(state, 0.25)  # another length
        if tick == 500:
            time = float("inf")
        got = tj.encode(tick, time, state, ctrl)
        assert got == (_ref("state", tick, time, state), _ref("ctrl", tick, time, ctrl)), tick


def test_bundle_equals_its_templates():
    """Templates that share values (two read the same slots, in another order), one with
    no slots: each message of the bundle is its template's own encoding, for zeros, -0.0,
    NaN, random values and timestamps of several lengths."""
    from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
    from foxglove_schemas_protobuf.Log_pb2 import Log

    scene = RobotScene.talos(["a", "b"], {"xmin": -1, "xmax": 1, "ymin": -1, "ymax": 1,
                                          "height": 0.7}, 0.05)
    b = np.array(sentinels(14)).reshape(2, 7)
    tf = ProtoTemplate(foxglove.frame_transforms(0, scene.block_dicts(b)), 14)
    log = ProtoTemplate(Log(timestamp=foxglove.stamp(0), message="x", name="n"), 0)
    maps = [np.arange(14), np.arange(14)[::-1], np.zeros(0, dtype=int)]
    bundle = ProtoBundle([tf, tf, log], maps)
    rng = random.Random(3)
    for trial in range(300):
        v = np.array([_random_float(rng) if rng.random() < 0.7 else 0.0 for _ in range(14)])
        t = rng.choice([0, 1, 10**9, 10**9 + 1, rng.randrange(0, 10**12)])
        ts = timestamp_bytes(t)
        got = bundle.encode(v, ts)
        assert got == [tpl.encode(t, v[m], ts) for tpl, m in zip([tf, tf, log], maps,
                                                                 strict=True)], trial
        x = FrameTransforms.FromString(got[1]).transforms[0].translation.x
        assert struct.pack("<d", x) == struct.pack("<d", v[13]) or v[13] == 0.0


URDF = """<robot name="r">
  <link name="base"/>
  <link name="arm"><visual><geometry><mesh filename="{mesh}"/></geometry></visual></link>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""


def test_once_bytes_follow_the_mesh_files(tmp_path):
    """The once-only messages equal the Protobuf classes' serialization; kept for the next
    run of the same robot, but a mesh file rewritten (same size) is read again and sent as
    it now is."""
    mesh = tmp_path / "arm.stl"
    mesh.write_bytes(b"solid a\nendsolid a\n")
    table = {"xmin": -1, "xmax": 1, "ymin": -1, "ymax": 1, "height": 0.7}

    def scene() -> RobotScene:
        return RobotScene(URDF.format(mesh=mesh), ["b1"], table, 0.05, tmp_path)

    first = scene().once_bytes(5)
    assert first == [(topic, foxglove.encode(m)) for topic, m in scene().once(5)]
    assert scene().once_bytes(5) == first
    mesh.write_bytes(b"solid b\nendsolid b\n")
    again = scene().once_bytes(5)
    assert again != first
    assert again == [(topic, foxglove.encode(m)) for topic, m in scene().once(5)]
    assert b"solid b" in dict(again)["/robot/scene"]
