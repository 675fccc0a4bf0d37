"""The canonical record of a run: ``run.mcap``.

Deterministic by construction: ``log_time`` = ``publish_time`` = simulation time [ns], JSON
payloads with sorted keys, a pinned writer ``library`` string, metadata without wall-clock
values. The same spec on the same install gives the same bytes.

Channels (``json`` messages with ``jsonschema`` schemas, except the two Foxglove ones; each
schema is generated from the record types, :data:`SCHEMAS`, so it says what the payload is):

- ``/icarus/cycle``            the full cycle record (``CycleRecord.to_json()``)
- ``/icarus/goal_stack``       ``{cycle, goal_stack}``
- ``/icarus/beliefs``          ``{cycle, beliefs}``
- ``/icarus/events``           one problem-solving event: ``{cycle, index, event}``
- ``/icarus/learned``          skills learned this cycle: ``{cycle, skills}`` (knowledge syntax)
- ``/icarus/action/start``     ``{cycle, action}`` for each action issued
- ``/icarus/action/end``       ``{cycle, action, status, reason}`` when an action finishes
- ``/mujoco/state``            ``{tick, time, state}``: ``mj_getState(mjSTATE_INTEGRATION)``
- ``/mujoco/ctrl``             ``{tick, time, ctrl}``
- ``/scene`` (``foxglove.SceneUpdate``), ``/tf`` (``foxglove.FrameTransforms``): the table and
  the blocks, per cycle (kinematic) or per control tick (MuJoCo, from the simulated state);
  ``/log`` (``foxglove.Log``): the problem-solving events and action outcomes, with levels;
  ``protobuf`` messages, the schema data a ``FileDescriptorSet`` (see ``foxglove.py``), so that
  Foxglove and Rerun's MCAP importer both recognise them
- MuJoCo runs only: ``/robot/scene``, ``/robot/tf_static`` (once), ``/robot/tf``,
  ``/robot/joint_states`` (every tick), see ``foxglove_robot.py``

Metadata records: ``icarus.run`` (schema version, run id, hash, seed), ``icarus.config``,
``icarus.versions``, ``icarus.knowledge`` (file texts), ``icarus.layout`` and, at the end,
``icarus.result`` (deterministic outcome; ``complete`` false when the run was cut short).
"""

from __future__ import annotations

import functools
import importlib.metadata
import json
import platform
from typing import IO, Any, Literal

import numpy as np
from mcap.writer import CompressionType, Writer

from icarus.jsonform import fields_of, object_schema, record_schema
from icarus.record import CycleRecord

from . import foxglove
from .eventtext import action_line, event_level, event_line
from .eventtypes import RecordedCycle, RecordedEvent
from .foxglove_robot import CHANNELS as ROBOT_CHANNELS
from .foxglove_robot import RobotScene
from .mcapbatch import BatchWriter
from .spec import SCHEMA_VERSION, RunSpec, canonical_json
from .tickcodec import TickJson

LIBRARY = "icarus-mahru-recorder/1 (mcap-python 1.6.0)"
# The fast path (BatchWriter, TickJson, ProtoBundle) writes the same bytes as the reference
# path (mcap's Writer, json.dumps, the Protobuf classes), which stays for tests and benchmarks.
FAST = True
PROFILE = ""
VERSION_PACKAGES = (
    "numpy",
    "mujoco",
    "mcap",
    "rerun-sdk",
    "protobuf",
    "foxglove-schemas-protobuf",
    "hydra-core",
    "omegaconf",
    "icarus-mahru",
)

ICARUS_CHANNELS = {
    "/icarus/cycle": "icarus.CycleRecord",
    "/icarus/goal_stack": "icarus.GoalStack",
    "/icarus/beliefs": "icarus.Beliefs",
    "/icarus/events": "icarus.ProblemSolvingEvent",
    "/icarus/learned": "icarus.LearnedSkills",
    "/icarus/action/start": "icarus.ActionStart",
    "/icarus/action/end": "icarus.ActionEnd",
}
MUJOCO_CHANNELS = {"/mujoco/state": "mujoco.IntegrationState", "/mujoco/ctrl": "mujoco.Controls"}
FOXGLOVE_CHANNELS = {"/scene": "foxglove.SceneUpdate", "/tf": "foxglove.FrameTransforms",
                     "/log": "foxglove.Log"}
_CYCLE = {name: hint for _, name, hint, _ in fields_of(CycleRecord)}
_MUJOCO_TICK = {"tick": int, "time": float}  # time [s]
# topic -> the JSON Schema (draft 2020-12) of its messages
SCHEMAS: dict[str, dict] = {
    "/icarus/cycle": record_schema(RecordedCycle, ICARUS_CHANNELS["/icarus/cycle"]),
    **{topic: object_schema(ICARUS_CHANNELS[topic], fields) for topic, fields in (
        ("/icarus/goal_stack", {"cycle": int, "goal_stack": _CYCLE["goal_stack"]}),
        ("/icarus/beliefs", {"cycle": int, "beliefs": _CYCLE["beliefs"]}),
        ("/icarus/events", {"cycle": int, "index": int, "event": RecordedEvent}),
        ("/icarus/learned", {"cycle": int, "skills": _CYCLE["learned"]}),
        ("/icarus/action/start", {"cycle": int, "action": str}),
        ("/icarus/action/end", {"cycle": int, "action": str | None,
                                "status": Literal["succeeded", "failed"], "reason": str}),
    )},
    "/mujoco/state": object_schema(MUJOCO_CHANNELS["/mujoco/state"],
                                   {**_MUJOCO_TICK, "state": tuple[float, ...]}),
    "/mujoco/ctrl": object_schema(MUJOCO_CHANNELS["/mujoco/ctrl"],
                                  {**_MUJOCO_TICK, "ctrl": tuple[float, ...]}),
}
DIALECT = "https://json-schema.org/draft/2020-12/schema"
# Channels replay compares (everything; ticks only exist for MuJoCo runs).
DETERMINISTIC_TOPICS = (*ICARUS_CHANNELS, *MUJOCO_CHANNELS, *FOXGLOVE_CHANNELS, *ROBOT_CHANNELS)

_COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
}


def versions() -> dict[str, str]:
    return dict(_versions())


@functools.cache
def _versions() -> tuple[tuple[str, str], ...]:
    """Read once per process (the installed distributions' metadata: milliseconds a run)."""
    out = [("python", platform.python_version())]
    for name in VERSION_PACKAGES:
        try:
            out.append((name, importlib.metadata.version(name)))
        except importlib.metadata.PackageNotFoundError:
            out.append((name, "not-installed"))
    return tuple(out)


def time_ns(sim_time: float) -> int:
    """Simulation time [s] as integer nanoseconds."""
    return max(0, int(round(float(sim_time) * 1e9)))


def dumps(data: Any) -> bytes:
    return json.dumps(data, sort_keys=True, separators=(",", ":")).encode()


def _floats(values: Any) -> list[float]:
    """A float vector as a list of Python floats (exact: float64 -> float, in C)."""
    return np.asarray(values, dtype=np.float64).tolist()


def _schema(topic: str) -> bytes:
    return dumps({"$schema": DIALECT, **SCHEMAS[topic]})


class McapRecorder:
    """Writes one run. Call :meth:`cycle` per cycle record and :meth:`tick` per control tick
    (MuJoCo); :meth:`close` always, with the outcome. ``robot``: the MuJoCo scene's robot
    and blocks, for the Foxglove channels at control rate (None: no robot channels)."""

    def __init__(self, stream: IO[bytes], spec: RunSpec, layout_blocks: list[dict], mujoco: bool,
                 robot: RobotScene | None = None, tap: Any = None):
        """``tap(topic, log_time, payload)``, if given, sees every message as it is written
        (the live view: ``live.py``)."""
        rec = spec.config["recording"]
        self._stream = stream
        self._fast = FAST
        self._tick_json = TickJson("state", "ctrl")
        chunking = {"chunk_size": int(rec["chunk_size"]),
                    "compression": _COMPRESSION[str(rec["compression"])]}
        self._writer = (BatchWriter if self._fast else Writer)(stream, **chunking)
        self._writer.start(profile=PROFILE, library=LIBRARY)
        self._channels: dict[str, int] = {}
        self._last_ns = 0
        self._last_status: tuple[str, str] | None = None
        self._tick = 0
        self._closed = False
        self._robot = robot
        self._tap = tap
        self._write_metadata(spec, layout_blocks)
        for topic, name in ICARUS_CHANNELS.items():
            self._register(topic, name, _schema(topic))
        if mujoco:
            for topic, name in MUJOCO_CHANNELS.items():
                self._register(topic, name, _schema(topic))
        for topic, name in FOXGLOVE_CHANNELS.items():
            self._register(topic, name, foxglove.schema_data(name), foxglove.ENCODING)
        if robot is not None:
            for topic, name in ROBOT_CHANNELS.items():
                self._register(topic, name, foxglove.schema_data(name), foxglove.ENCODING)
        self._flush()

    # -- setup -------------------------------------------------------------------------
    def _register(self, topic: str, schema_name: str, schema: bytes, encoding: str = "json") -> None:
        schema_encoding = "jsonschema" if encoding == "json" else encoding
        sid = self._writer.register_schema(schema_name, schema_encoding, schema)
        self._channels[topic] = self._writer.register_channel(topic, encoding, sid)

    def _write_metadata(self, spec: RunSpec, layout_blocks: list[dict]) -> None:
        c = spec.config
        self._writer.add_metadata(
            "icarus.run",
            {
                "schema_version": str(SCHEMA_VERSION),
                "run_id": spec.run_id,
                "config_hash": spec.config_hash,
                "seed": str(c["seed"]),
                "layout": spec.layout_label,
                "solver": spec.solver_label,
                "sim": str(c["sim"]["kind"]),
                "goal": str(c["goal"]),
            },
        )
        self._writer.add_metadata("icarus.config", {"json": canonical_json(c)})
        self._writer.add_metadata("icarus.versions", versions())
        self._writer.add_metadata(
            "icarus.knowledge",
            {"files": canonical_json([k.name for k in spec.knowledge]), **{
                f"file:{k.name}": k.text for k in spec.knowledge
            }},
        )
        self._writer.add_metadata("icarus.layout", {"blocks": canonical_json(layout_blocks)})

    # -- writing -----------------------------------------------------------------------
    def _put(self, topic: str, time_ns_: int, data: Any) -> None:
        """``data``: JSON-native (written as canonical JSON) or bytes (written as they are)."""
        self._last_ns = max(self._last_ns, time_ns_)
        payload = data if isinstance(data, bytes) else dumps(data)
        self._writer.add_message(self._channels[topic], self._last_ns, payload, self._last_ns)
        if self._tap is not None:
            self._tap(topic, self._last_ns, payload)

    def _flush(self) -> None:
        # mcap 1.6.0's public Writer.flush(): closes the open chunk (if it holds messages),
        # writes it and its message indexes, flushes the stream. Called once per cycle, so a
        # killed process loses at most the cycle in progress (and chunk_size bounds the ticks
        # buffered within one cycle); the file streams up to the last flushed chunk.
        self._writer.flush()

    def tick(self, sim_time: float, state: Any, ctrl: Any) -> None:
        """One control tick of the MuJoCo world (state = mjSTATE_INTEGRATION vector)."""
        self._tick += 1
        t = time_ns(sim_time)
        self._put_all(t, self._state_messages(self._tick, sim_time, state, ctrl)
                      + self._robot_messages(t, state))

    def initial_state(self, sim_time: float, state: Any, ctrl: Any) -> None:
        """The state before the first tick (tick 0), so cycle 0 can be restored too."""
        t = time_ns(sim_time)
        self._put_all(t, self._state_messages(0, sim_time, state, ctrl))
        if self._robot is not None:  # the robot's meshes and fixed frames, before any pose
            once = self._robot.once_bytes(t) if self._fast else [
                (topic, foxglove.encode(msg)) for topic, msg in self._robot.once(t)]
            self._put_all(t, once + self._robot_messages(t, state))

    def _state_messages(self, tick: int, sim_time: float, state: Any,
                        ctrl: Any) -> list[tuple[str, bytes]]:
        if self._fast:
            state_json, ctrl_json = self._tick_json.encode(tick, sim_time, state, ctrl)
        else:
            state_json = dumps({"tick": tick, "time": float(sim_time), "state": _floats(state)})
            ctrl_json = dumps({"tick": tick, "time": float(sim_time), "ctrl": _floats(ctrl)})
        return [("/mujoco/state", state_json), ("/mujoco/ctrl", ctrl_json)]

    def _robot_messages(self, t: int, state: Any) -> list[tuple[str, bytes]]:
        if self._robot is None:
            return []
        if self._fast:
            return self._robot.tick_bytes(t, state)
        return [(topic, foxglove.encode(msg)) for topic, msg in self._robot.tick(t, state)]

    def _put_all(self, time_ns_: int, messages: list[tuple[str, bytes]]) -> None:
        """:meth:`_put` of each (topic, payload) at one time (fast path: in one call)."""
        if not self._fast:
            for topic, data in messages:
                self._put(topic, time_ns_, data)
            return
        self._last_ns = t = max(self._last_ns, time_ns_)
        channels = self._channels
        self._writer.add_messages(t, [(channels[topic], data) for topic, data in messages])
        if self._tap is not None:
            for topic, data in messages:
                self._tap(topic, t, data)

    def cycle(self, rec: dict[str, Any]) -> None:
        """All channels derived from one cycle record (``CycleRecord.to_json()``)."""
        t = time_ns(rec.get("sim_time", 0.0))
        n = rec["cycle"]
        self._put("/icarus/cycle", t, rec)
        self._put("/icarus/goal_stack", t, {"cycle": n, "goal_stack": rec.get("goal_stack")})
        self._put("/icarus/beliefs", t, {"cycle": n, "beliefs": rec.get("beliefs")})
        for i, event in enumerate(rec.get("events") or ()):
            self._put("/icarus/events", t, {"cycle": n, "index": i, "event": event})
            kind = str(event.get("kind", "")) if isinstance(event, dict) else ""
            self._log(t, event_level(kind), event_line(event))
        if rec.get("learned"):
            self._put("/icarus/learned", t, {"cycle": n, "skills": rec["learned"]})
        for action in rec.get("actions") or ():
            self._put("/icarus/action/start", t, {"cycle": n, "action": action})
            self._log(t, *action_line(True, action))
        self._action_end(n, t, rec.get("action_status"))
        if self._robot is None:  # MuJoCo: the scene at every tick, from the simulated state
            blocks, table = blocks_and_table(rec.get("percepts") or ())
            self._put("/scene", t, foxglove.encode(foxglove.scene_update(t, blocks, table)))
            self._put("/tf", t, foxglove.encode(foxglove.frame_transforms(t, blocks)))
        self._flush()

    def _log(self, t: int, level: str, line: str) -> None:
        self._put("/log", t, foxglove.encode(foxglove.log(t, level, line)))

    def _action_end(self, n: int, t: int, status: Any) -> None:
        if not isinstance(status, dict):
            return
        key = (canonical_json(status.get("action")), str(status.get("status")))
        if key[1] in ("succeeded", "failed") and key != self._last_status:
            self._put(
                "/icarus/action/end",
                t,
                {"cycle": n, "action": status.get("action"), "status": key[1],
                 "reason": status.get("reason", "")},
            )
            self._log(t, *action_line(False, status.get("action"), key[1],
                                      status.get("reason", "")))
        self._last_status = key

    def close(self, result: dict[str, Any]) -> None:
        """Write the outcome (deterministic values only) and the summary section."""
        if self._closed:
            return
        self._closed = True
        result_meta = {k: canonical_json(v) for k, v in result.items()}
        self._writer.add_metadata("icarus.result", result_meta)
        self._writer.finish()
        self._stream.flush()


# -- percept helpers (shared with the Rerun conversion) ------------------------------------
def _attrs(p: Any) -> tuple[str, str, dict]:
    """(type, name, attrs) of a percept in JSON form: ``[type, name, [[k, v], ...]]`` or a dict."""
    if isinstance(p, dict):
        attrs = p.get("attrs") or {}
        if isinstance(attrs, list):
            attrs = {k: v for k, v in attrs}
        return str(p.get("type")), str(p.get("name")), dict(attrs)
    ptype, name, attrs = p[0], p[1], p[2] if len(p) > 2 else []
    if isinstance(attrs, dict):
        return str(ptype), str(name), attrs
    return str(ptype), str(name), {k: v for k, v in attrs}


def blocks_and_table(percepts: Any) -> tuple[list[dict], dict | None]:
    """Blocks (name, x, y, z, width [m]) and the table extents from a cycle's percepts."""
    blocks, table = [], None
    for p in percepts:
        ptype, name, a = _attrs(p)
        if ptype == "block":
            blocks.append({"name": name, "x": float(a.get("x", 0.0)), "y": float(a.get("y", 0.0)),
                           "z": float(a.get("z", 0.0)), "width": float(a.get("width", 0.05))})
        elif ptype == "table" and table is None:
            try:
                table = {k: float(a[k]) for k in ("xmin", "xmax", "ymin", "ymax", "height")}
            except (KeyError, TypeError, ValueError):
                table = None
    blocks.sort(key=lambda b: b["name"])
    return blocks, table
