"""The robot and the blocks of a MuJoCo run as Foxglove sees them, from the recorded state.

The idiomatic Foxglove way to show an articulated robot from a file (no ROS, no URDF server):
a tree of coordinate frames named after the URDF links, and one ``foxglove.SceneEntity`` per
link with visuals, ``frame_id`` = the link and ``frame_locked`` = true, so the 3D panel moves
each mesh with its frame. The meshes are sent once; only the frames move:

- ``/robot/scene`` (``foxglove.SceneUpdate``), once: per link its URDF visuals, meshes
  embedded as ``ModelPrimitive`` (``data`` = the example-robot-data mesh file, ``media_type``
  from its extension, URDF material colour), boxes/cylinders/spheres as primitives;
- ``/robot/tf_static`` (``foxglove.FrameTransforms``), once: ``world -> <root link>`` and every
  fixed joint ``parent -> child`` (its URDF origin);
- ``/robot/tf`` (``foxglove.FrameTransforms``), every control tick: every moving joint
  ``parent -> child`` (origin, then the joint's motion by the recorded qpos value);
- ``/robot/joint_states`` (``foxglove.JointStates``), every control tick: name, position and
  velocity of each moving joint (plot ``/robot/joint_states.joints[:]{name=="..."}.position``);
- ``/scene`` and ``/tf`` every control tick: the table and the blocks at their simulated pose.

Once-only messages are on topics of their own: on a seek Foxglove re-reads the latest message
of each topic, so a robot on the per-tick ``/scene`` would vanish after the first seek.
Everything comes from the state vector (``mj_getState(mjSTATE_INTEGRATION)``) and the URDF:
the Foxglove view and the recorded state cannot disagree, and no MuJoCo call is made.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.CubePrimitive_pb2 import CubePrimitive
from foxglove_schemas_protobuf.CylinderPrimitive_pb2 import CylinderPrimitive
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.JointState_pb2 import JointState
from foxglove_schemas_protobuf.JointStates_pb2 import JointStates
from foxglove_schemas_protobuf.KeyValuePair_pb2 import KeyValuePair
from foxglove_schemas_protobuf.ModelPrimitive_pb2 import ModelPrimitive
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.SpherePrimitive_pb2 import SpherePrimitive
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf.duration_pb2 import Duration
from google.protobuf.message import Message

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from . import foxglove
from .tickcodec import ProtoBundle, ProtoTemplate, bundle, sentinels, timestamp_bytes
from .urdfmodel import RobotViewError, UrdfModel, Visual

CHANNELS = {
    "/robot/scene": "foxglove.SceneUpdate",
    "/robot/tf_static": "foxglove.FrameTransforms",
    "/robot/tf": "foxglove.FrameTransforms",
    "/robot/joint_states": "foxglove.JointStates",
}
TICK_TOPICS = ("/robot/tf", "/robot/joint_states", "/scene", "/tf")  # per tick, in order
MEDIA_TYPES = {".stl": "model/stl", ".dae": "model/vnd.collada+xml", ".obj": "model/obj",
               ".glb": "model/gltf-binary"}
MAX_MESH_BYTES = 64 << 20  # [byte] all meshes together
_ONCE: dict[tuple, tuple[list[bytes], list[tuple[str, bytes]]]] = {}  # once_bytes' last


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products of quaternions (..., 4) in x, y, z, w order."""
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = aw * bx + ax * bw + ay * bz - az * by
    out[..., 1] = aw * by - ax * bz + ay * bw + az * bx
    out[..., 2] = aw * bz + ax * by - ay * bx + az * bw
    out[..., 3] = aw * bw - ax * bx - ay * by - az * bz
    return out


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectors (..., 3) rotated by unit quaternions (..., 4) x, y, z, w."""
    u, w = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


class RobotScene:
    """The URDF's frames and visuals, the blocks, and the qpos/qvel layout of the scene."""

    def __init__(self, urdf_text: str, blocks: list[str], table: dict, block_width: float,
                 share: Path | None = None):
        self.urdf_text = urdf_text
        self.model = _parse(urdf_text)
        self.share = share
        by_name = {j.name: j for j in self.model.joints}
        self.moving = [by_name[n] for n in self.model.moving]
        self.fixed = [j for j in self.model.joints if j.kind == "fixed"]
        self.blocks = tuple(sorted(blocks))
        self.table, self.block_width = dict(table), float(block_width)
        n = len(self.moving)
        self.nq, self.nv = n + 7 * len(self.blocks), n + 6 * len(self.blocks)
        self.xyz = np.array([j.origin.xyz for j in self.moving], dtype=float).reshape(n, 3)
        self.quat = np.array([j.origin.quat for j in self.moving], dtype=float).reshape(n, 4)
        self.axis = np.array([j.axis for j in self.moving], dtype=float).reshape(n, 3)
        self.prismatic = np.array([j.kind == "prismatic" for j in self.moving], dtype=bool)
        self.slide = quat_rotate(self.quat, self.axis)  # a prismatic joint's axis in its parent
        # origin * (axis sin(q/2), cos(q/2)) = sin(q/2) P + cos(q/2) origin, P = origin * (axis, 0)
        self.spin = quat_mul(self.quat, np.concatenate([self.axis, np.zeros((n, 1))], axis=1))
        self.half = np.where(self.prismatic, 0.0, 0.5)  # revolute: q/2; prismatic: no turn
        self.shift = np.where(self.prismatic, 1.0, 0.0)[:, None] * self.slide
        base = 1 + np.arange(n)
        blocks = 1 + n + 7 * np.arange(len(self.blocks))[:, None] + np.array([0, 1, 2, 4, 5, 6, 3])
        self._q, self._v = base, base + self.nq
        self._b = blocks.reshape(len(self.blocks), 7)  # x y z qx qy qz qw (MuJoCo: qw first)
        self._templates: tuple[ProtoTemplate, ...] | None = None  # the tests' reference
        self._bundle: ProtoBundle | None = None
        self._values = np.zeros(9 * n + 7 * len(self.blocks))  # what the bundle reads
        self._views = (self._values[:7 * n].reshape(n, 7),
                       self._values[7 * n:9 * n].reshape(n, 2),
                       self._values[9 * n:].reshape(len(self.blocks), 7))

    @classmethod
    def talos(cls, blocks: list[str], table: dict, block_width: float) -> RobotScene:
        urdf, share = _talos()
        return cls(urdf, blocks, table, block_width, share)

    # -- the state vector ------------------------------------------------------------------
    def split(self, state: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(joint positions, joint velocities, block poses (k, 7): x y z qx qy qz qw)."""
        s = np.asarray(state, dtype=float)
        if s.ndim != 1 or len(s) < 1 + self.nq + self.nv:
            raise RobotViewError(f"state of {s.size} values, expected at least "
                                 f"{1 + self.nq + self.nv} (time, qpos, qvel)")
        return s[self._q], s[self._v], s[self._b]

    def joint_poses(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each moving joint's child pose in its parent: (translations (n, 3), quats (n, 4))."""
        half = (q * self.half)[:, None]
        return self.xyz + self.shift * q[:, None], self.spin * np.sin(half) + self.quat * np.cos(half)

    # -- messages --------------------------------------------------------------------------
    def once(self, t: int, meshes: list[bytes] | None = None) -> list[tuple[str, Message]]:
        """The messages sent once, at the first state: the robot's meshes, its fixed frames."""
        static = [_transform(t, foxglove.WORLD_FRAME, self.model.root, (0.0, 0.0, 0.0),
                             foxglove.IDENTITY)]
        static += [_transform(t, j.parent, j.child, j.origin.xyz, j.origin.quat)
                   for j in self.fixed]
        return [("/robot/scene", self.robot_scene(t, meshes)),
                ("/robot/tf_static", FrameTransforms(transforms=static))]

    def once_bytes(self, t: int) -> list[tuple[str, bytes]]:
        """:meth:`once`'s messages serialized. The last ones are kept per process (the
        robot's meshes are megabytes) and reused for the same URDF text, package folder and
        time as long as every mesh file still reads the same bytes."""
        meshes = self._meshes()
        key = (t, self.urdf_text, self.share)
        kept = _ONCE.get(key)
        if kept is not None and kept[0] == meshes:
            return kept[1]
        once = self.once(t, meshes)
        out = [(topic, foxglove.encode(m)) for topic, m in once]
        _ONCE.clear()
        _ONCE[key] = (meshes, out)
        return out

    def tick(self, t: int, state: Any) -> list[tuple[str, Message]]:
        """The per-tick messages: joint frames, joint states, the scene and block frames
        (the reference builder: Protobuf classes; :meth:`tick_bytes` is the fast path)."""
        q, v, b = self.split(state)
        trans, rot = self.joint_poses(q)
        return self._messages(t, trans, rot, q, v, b)

    def _messages(self, t: int, trans: Any, rot: Any, q: Any, v: Any,
                  b: Any) -> list[tuple[str, Message]]:
        tf = FrameTransforms(transforms=[
            _transform(t, j.parent, j.child, trans[i], rot[i]) for i, j in enumerate(self.moving)])
        js = JointStates(timestamp=foxglove.stamp(t), joints=[
            JointState(name=j.name, position=float(q[i]), velocity=float(v[i]))
            for i, j in enumerate(self.moving)])
        blocks = self.block_dicts(b)
        return [("/robot/tf", tf), ("/robot/joint_states", js),
                ("/scene", foxglove.scene_update(t, blocks, self.table)),
                ("/tf", foxglove.frame_transforms(t, blocks))]

    def tick_bytes(self, t: int, state: Any) -> list[tuple[str, bytes]]:
        """:meth:`tick`'s messages serialized (deterministic), through templates made once
        from the reference builder (``tickcodec.ProtoBundle``): the same bytes. One vector
        of values feeds them all (``/scene`` and ``/tf`` read the same block poses)."""
        q, v, b = self.split(state)
        trans, rot = self.joint_poses(q)
        if self._bundle is None:
            self._bundle = self._make_bundle(t)
        pose, qv, blocks = self._views
        pose[:, :3], pose[:, 3:] = trans, rot
        qv[:, 0], qv[:, 1] = q, v
        blocks[:] = b
        return list(zip(TICK_TOPICS, self._bundle.encode(self._values, timestamp_bytes(t)),
                        strict=True))

    def _shapes(self, t: int) -> list[tuple[Message, int]]:
        """The per-tick messages (in :data:`TICK_TOPICS` order) built from sentinels, with
        their numbers of slots: the shapes the templates are laid out from."""
        n, k = len(self.moving), len(self.blocks)
        pose = np.array(sentinels(7 * n)).reshape(n, 7)
        qv = np.array(sentinels(2 * n)).reshape(n, 2)
        b = np.array(sentinels(7 * k)).reshape(k, 7)
        shapes = dict(self._messages(t, pose[:, :3], pose[:, 3:], qv[:, 0], qv[:, 1], b))
        return [(shapes[topic], size) for topic, size in zip(
            TICK_TOPICS, (7 * n, 2 * n, 7 * k, 7 * k), strict=True)]

    def _make_templates(self, t: int) -> tuple[ProtoTemplate, ...]:
        return tuple(ProtoTemplate(m, size) for m, size in self._shapes(t))

    def _make_bundle(self, t: int) -> ProtoBundle:
        """Values: the joint poses (7 n), positions and velocities (2 n), block poses (7 k);
        ``/scene`` and ``/tf`` both read the block poses."""
        n, k = len(self.moving), len(self.blocks)
        blocks = 9 * n + np.arange(7 * k)
        return bundle(self._shapes(t), [np.arange(7 * n), 7 * n + np.arange(2 * n), blocks,
                                        blocks])

    def block_dicts(self, poses: np.ndarray) -> list[dict]:
        return [{"name": name, "x": float(p[0]), "y": float(p[1]), "z": float(p[2]),
                 "quat": tuple(float(c) for c in p[3:]), "width": self.block_width}
                for name, p in zip(self.blocks, poses, strict=True)]

    def robot_scene(self, t: int, meshes: list[bytes] | None = None) -> SceneUpdate:
        """One entity per link; ``meshes``: :meth:`_meshes` if the caller has read them."""
        data = iter(self._meshes() if meshes is None else meshes)
        return SceneUpdate(entities=[self._entity(t, link, vs, data)
                                     for link, vs in self._links().items()])

    def _links(self) -> dict[str, list[Visual]]:
        links: dict[str, list[Visual]] = {}
        for vis in self.model.visuals:
            links.setdefault(vis.link, []).append(vis)
        return links

    def _meshes(self) -> list[bytes]:
        """Every mesh file's bytes, in the order the scene embeds them (checked: a type
        Foxglove loads, all of them within :data:`MAX_MESH_BYTES`)."""
        budget = [MAX_MESH_BYTES]
        return [_mesh_bytes(vis.mesh, budget) for vs in self._links().values() for vis in vs
                if vis.mesh]

    def _entity(self, t: int, link: str, visuals: list[Visual], meshes: Any) -> SceneEntity:
        """``meshes``: an iterator of the mesh bytes, the next one for each mesh visual."""
        e = SceneEntity(timestamp=foxglove.stamp(t), frame_id=link, id=f"robot/{link}",
                        lifetime=Duration(seconds=0, nanos=0), frame_locked=True,
                        metadata=[KeyValuePair(key="link", value=link)])
        for vis in visuals:
            pose = foxglove.pose(vis.origin.xyz, vis.origin.quat)
            color = Color(r=vis.rgba[0], g=vis.rgba[1], b=vis.rgba[2], a=vis.rgba[3])
            if vis.mesh:
                data = next(meshes)
                e.models.append(ModelPrimitive(
                    pose=pose, scale=Vector3(x=vis.scale[0], y=vis.scale[1], z=vis.scale[2]),
                    color=color, override_color=True,
                    media_type=MEDIA_TYPES.get(Path(vis.mesh).suffix.lower(), ""), data=data))
                e.metadata.append(KeyValuePair(key="mesh", value=self._mesh_name(vis.mesh)))
            elif vis.shape == "box":
                e.cubes.append(CubePrimitive(pose=pose, size=Vector3(
                    x=vis.dims[0], y=vis.dims[1], z=vis.dims[2]), color=color))
            elif vis.shape == "cylinder":
                d = 2 * vis.dims[0]
                e.cylinders.append(CylinderPrimitive(pose=pose, size=Vector3(
                    x=d, y=d, z=vis.dims[1]), bottom_scale=1.0, top_scale=1.0, color=color))
            elif vis.shape == "sphere":
                d = 2 * vis.dims[0]
                e.spheres.append(SpherePrimitive(pose=pose, size=Vector3(x=d, y=d, z=d),
                                                 color=color))
        return e

    def _mesh_name(self, path: str) -> str:
        """The mesh's path inside the robot-description package (never a machine's path)."""
        if self.share is not None:
            try:
                return Path(path).relative_to(self.share).as_posix()
            except ValueError:
                pass
        return Path(path).name


@functools.lru_cache(maxsize=4)
def _parse(urdf_text: str) -> UrdfModel:
    """The parsed URDF, kept per process by text (the robot of every MuJoCo run)."""
    return UrdfModel.parse(urdf_text)


@functools.cache
def _talos() -> tuple[str, Path]:
    """The prepared Talos URDF and the example-robot-data folder of this install."""
    # deferred: robot/ (mujoco, pinocchio: heavy), only on the MuJoCo path
    from robot.assets import share_dir, talos_urdf  # example-robot-data; no mujoco import

    return talos_urdf(), share_dir()


def _mesh_bytes(path: str, budget: list[int]) -> bytes:
    p = Path(path)
    if p.suffix.lower() not in MEDIA_TYPES:
        raise RobotViewError(f"{p.name}: mesh type {p.suffix!r} is not one Foxglove loads "
                             f"({', '.join(MEDIA_TYPES)})")
    size = p.stat().st_size
    if size > budget[0]:
        raise RobotViewError(f"{p.name}: the robot's meshes exceed {MAX_MESH_BYTES} bytes")
    budget[0] -= size
    return p.read_bytes()


def _transform(t: int, parent: str, child: str, xyz: Any, quat: Any) -> FrameTransform:
    return FrameTransform(
        timestamp=foxglove.stamp(t), parent_frame_id=parent, child_frame_id=child,
        translation=Vector3(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2])),
        rotation=foxglove.quaternion([float(c) for c in quat]))
