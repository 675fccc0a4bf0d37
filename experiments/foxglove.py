"""Foxglove well-known schemas, Protobuf encoding: ``foxglove.SceneUpdate`` with the table and
blocks as cubes, ``foxglove.FrameTransforms`` with one ``world -> block/<name>`` frame per block,
``foxglove.Log`` for the problem-solving events and action outcomes (the robot's channels,
``foxglove.JointStates`` among them, are in ``foxglove_robot.py``).

Protobuf (not JSON) because Rerun's MCAP importer (``rerun mcap convert``, rerun-sdk 0.41)
decodes only the Protobuf Foxglove schemas into archetypes: ``foxglove.FrameTransforms``
becomes ``Transform3D`` (``parent_frame``/``child_frame`` per block). It has no lens for
``foxglove.SceneUpdate`` (the cubes show in Foxglove only; Rerun keeps them as a decoded
Protobuf message). The classes come from the pinned ``foxglove-schemas-protobuf`` package.

Determinism: each channel's schema is a ``FileDescriptorSet`` of the message's ``.proto`` file
and its imports (dependencies first, each once), and messages are serialized with
``SerializeToString(deterministic=True)``; both are fixed for a pinned package version.
"""

from __future__ import annotations

from typing import Any

from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.CubePrimitive_pb2 import CubePrimitive
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from foxglove_schemas_protobuf.KeyValuePair_pb2 import KeyValuePair
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf import json_format
from google.protobuf.descriptor import Descriptor, FileDescriptor
from google.protobuf.descriptor_pb2 import FileDescriptorProto, FileDescriptorSet
from google.protobuf.duration_pb2 import Duration
from google.protobuf.message import Message
from google.protobuf.timestamp_pb2 import Timestamp

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

WORLD_FRAME = "world"
ENCODING = "protobuf"  # MCAP schema encoding and channel message encoding

BLOCK_COLOR = {"r": 0.85, "g": 0.55, "b": 0.2, "a": 1.0}
TABLE_COLOR = {"r": 0.55, "g": 0.45, "b": 0.35, "a": 1.0}
TABLE_THICKNESS = 0.04  # [m] drawn below the top surface

# Schema name (the message's full name, as Foxglove and Rerun expect) -> message class.
MESSAGES: dict[str, type[Message]] = {
    m.DESCRIPTOR.full_name: m for m in (SceneUpdate, FrameTransforms, Log, JointStates)
}
LOG_NAME = "icarus"  # foxglove.Log.name: the process that logged
LOG_LEVELS = {"DEBUG": Log.DEBUG, "INFO": Log.INFO, "WARN": Log.WARNING, "ERROR": Log.ERROR}
IDENTITY = (0.0, 0.0, 0.0, 1.0)  # quaternion x, y, z, w


def file_descriptor_set(descriptor: Descriptor) -> bytes:
    """The serialized ``FileDescriptorSet`` of the file defining ``descriptor`` and all the
    files it imports, transitively: dependencies before dependents, each file once, in a
    fixed (depth-first, import-order) sequence."""
    out = FileDescriptorSet()
    seen: set[str] = set()

    def add(fd: FileDescriptor) -> None:
        if fd.name in seen:
            return
        seen.add(fd.name)
        for dep in fd.dependencies:
            add(dep)
        proto = FileDescriptorProto()
        fd.CopyToProto(proto)
        out.file.append(proto)

    add(descriptor.file)
    return out.SerializeToString(deterministic=True)


def schema_data(name: str) -> bytes:
    return file_descriptor_set(MESSAGES[name].DESCRIPTOR)


def encode(msg: Message) -> bytes:
    return msg.SerializeToString(deterministic=True)


def decode(schema_name: str, data: bytes) -> dict[str, Any]:
    """A recorded Foxglove message as a plain dict (field names as in the .proto, default
    values included), for comparisons and inspection."""
    msg = MESSAGES[schema_name].FromString(data)
    return json_format.MessageToDict(
        msg, preserving_proto_field_name=True, always_print_fields_with_no_presence=True
    )


def stamp(time_ns: int) -> Timestamp:
    return Timestamp(seconds=time_ns // 1_000_000_000, nanos=time_ns % 1_000_000_000)


def pose(xyz: Any, quat: Any = IDENTITY) -> Pose:
    """A Pose of a position [m] and a quaternion (x, y, z, w)."""
    return Pose(position=Vector3(x=xyz[0], y=xyz[1], z=xyz[2]),
                orientation=Quaternion(x=quat[0], y=quat[1], z=quat[2], w=quat[3]))


def _cube(x: float, y: float, z: float, sx: float, sy: float, sz: float,
          color: dict, quat: Any = IDENTITY) -> CubePrimitive:
    return CubePrimitive(
        pose=pose((x, y, z), quat),
        size=Vector3(x=sx, y=sy, z=sz),
        color=Color(**color),
    )


def scene_update(time_ns: int, blocks: list[dict], table: dict | None) -> SceneUpdate:
    """Blocks (dicts name/x/y/z/width [m], optionally ``quat`` x/y/z/w) and the table top as
    cube entities in ``world``."""
    entities = []
    if table is not None:
        cx = (table["xmin"] + table["xmax"]) / 2
        cy = (table["ymin"] + table["ymax"]) / 2
        entities.append(
            SceneEntity(
                timestamp=stamp(time_ns),
                frame_id=WORLD_FRAME,
                id="table",
                lifetime=Duration(seconds=0, nanos=0),
                frame_locked=False,
                cubes=[
                    _cube(
                        cx,
                        cy,
                        table["height"] - TABLE_THICKNESS / 2,
                        table["xmax"] - table["xmin"],
                        table["ymax"] - table["ymin"],
                        TABLE_THICKNESS,
                        TABLE_COLOR,
                    )
                ],
            )
        )
    for b in blocks:
        w = b["width"]
        entities.append(
            SceneEntity(
                timestamp=stamp(time_ns),
                frame_id=WORLD_FRAME,
                id=f"block/{b['name']}",
                lifetime=Duration(seconds=0, nanos=0),
                frame_locked=False,
                metadata=[KeyValuePair(key="name", value=b["name"])],
                cubes=[_cube(b["x"], b["y"], b["z"], w, w, w, BLOCK_COLOR,
                             b.get("quat", IDENTITY))],
            )
        )
    return SceneUpdate(entities=entities)


def frame_transforms(time_ns: int, blocks: list[dict]) -> FrameTransforms:
    """One ``world -> block/<name>`` transform per block (rotation ``quat`` x/y/z/w, if given)."""
    return FrameTransforms(
        transforms=[
            FrameTransform(
                timestamp=stamp(time_ns),
                parent_frame_id=WORLD_FRAME,
                child_frame_id=f"block/{b['name']}",
                translation=Vector3(x=b["x"], y=b["y"], z=b["z"]),
                rotation=quaternion(b.get("quat", IDENTITY)),
            )
            for b in blocks
        ]
    )


def quaternion(q: Any) -> Quaternion:
    return Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])


def log(time_ns: int, level: str, message: str) -> Log:
    """One line of the Foxglove log panel (``level``: DEBUG, INFO, WARN, ERROR)."""
    return Log(timestamp=stamp(time_ns), level=LOG_LEVELS[level], message=message,
               name=LOG_NAME)
