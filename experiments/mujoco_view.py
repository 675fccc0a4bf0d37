"""The robot in the Rerun view: the Talos URDF through Rerun's URDF support, moved by the
joint values of the recorded MuJoCo states.

Never builds a MuJoCo world: the recorded ``/mujoco/state`` vectors are
``mj_getState(mjSTATE_INTEGRATION)``, i.e. ``[time, qpos..., qvel..., ...]``, and the qpos
layout of the scene (``robot/scene.py``) follows from the recorded ``sim`` config: the joints
of the robot in the (uncompiled) ``MjSpec`` that config builds (:func:`urdfmodel.scene_joints`:
the URDF's moving joints, and the finger hinges with robot collisions on), which are the
URDF's moving joints once the fixed joints the scene moves are made moving
(:func:`urdfmodel.articulated`), in the URDF tree's depth-first order (MuJoCo's body order),
one value each; then one free joint per block, blocks sorted by name (position [m],
quaternion wxyz).

Entities (the URDF loader's, under ``world/<robot>``)::

    world/talos/visual_geometries/<link>/visual_<i>   Asset3D (the link's mesh file, its
                                                      URDF material colour), static
    world/talos_tf_static                             the URDF's joint origins, static
    world/talos/joints/<joint>                        Transform3D parent -> child link per tick
    world/blocks/<name>                               Transform3D per tick
"""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .spec import mujoco_config
from .urdfmodel import RobotViewError, SceneJoint, moving_joints, scene_joints, scene_urdf, view_urdf

__all__ = ["RobotView", "RobotViewError", "moving_joints", "view_urdf"]

PREFIX = "world"  # the URDF loader puts the robot at world/<robot name>
WORLD_FRAME = "tf#/world"  # the implicit frame of the ``world`` entity


class RobotView:
    """The URDF tree, its moving joints and the blocks, in qpos order."""

    def __init__(self, urdf_text: str, blocks: list[str], scene: Sequence[SceneJoint] = ()):
        """``scene``: the robot's joints of the simulated scene in qpos order (none: the
        URDF's moving joints), see :func:`urdfmodel.scene_joints`."""
        self.urdf_text = scene_urdf(urdf_text, scene)
        self.root, self.joints = moving_joints(self.urdf_text)
        self.blocks = tuple(sorted(blocks))
        self.nq = len(self.joints) + 7 * len(self.blocks)
        self.nv = len(self.joints) + 6 * len(self.blocks)

    @classmethod
    def from_recording(cls, blocks: list[str], sim: Any) -> RobotView | None:
        """The Talos view for a run with these blocks and this recorded ``sim`` config section
        (the effective :class:`robot.world.MujocoConfig` fields), or ``None`` (a line on
        stderr says why) when the robot description is not installed or the config is not
        one a MuJoCo world accepts."""
        # deferred: robot/ (example-robot-data), only when a robot is drawn
        from robot.assets import talos_urdf  # example-robot-data; no mujoco import

        try:
            if not isinstance(sim, dict):
                raise RobotViewError(f"the recorded sim config is {type(sim).__name__}, "
                                     "expected a mapping")
            try:
                scene = scene_joints(mujoco_config(sim))
            except (TypeError, ValueError, AttributeError) as exc:  # a doctored config
                raise RobotViewError(f"the recorded sim config builds no MuJoCo scene: {exc}"
                                     ) from None
            return cls(talos_urdf(), blocks, scene)
        except Exception as exc:  # noqa: BLE001 - the view is optional; say why it is missing
            print(f"rrd: robot not drawn: {exc}", file=sys.stderr)
            return None

    def qpos(self, states: list[Any]) -> np.ndarray:
        """(ticks, nq) joint and block coordinates from the recorded state vectors."""
        need = 1 + self.nq + self.nv
        rows = []
        for k, s in enumerate(states):
            if not isinstance(s, list) or len(s) < need:
                size = len(s) if isinstance(s, list) else type(s).__name__
                raise RobotViewError(f"/mujoco/state tick {k}: {size} values, expected at "
                                     f"least {need} (time, qpos, qvel)")
            rows.append(s[1:1 + self.nq])
        q = np.asarray(rows, dtype=float).reshape(len(rows), self.nq)
        bad = np.flatnonzero(~np.isfinite(q).all(axis=1))
        if len(bad):
            raise RobotViewError(f"/mujoco/state tick {int(bad[0])}: a value is not finite")
        return q

    def log(self, stream: rr.RecordingStream, q: np.ndarray, indexes: list[Any]) -> None:
        """The URDF (static), then each moving joint's and block's pose at every tick."""
        self.log_static(stream)
        self.log_poses(stream, q, indexes)

    def log_static(self, stream: rr.RecordingStream) -> None:
        """The URDF's links, meshes and fixed joints, static."""
        with tempfile.TemporaryDirectory(prefix="icarus-urdf-") as tmp:
            path = Path(tmp) / "robot.urdf"
            path.write_text(self.urdf_text)
            tree = rr.urdf.UrdfTree.from_file_path(
                path, PREFIX, static_transform_entity_path=f"{PREFIX}/talos_tf_static")
            tree.log_urdf_to_recording(stream)
        self._tree = tree
        stream.log(f"{PREFIX}/{tree.name}/world_link",
                   rr.Transform3D(parent_frame=WORLD_FRAME, child_frame=self.root), static=True)

    def log_poses(self, stream: rr.RecordingStream, q: np.ndarray, indexes: list[Any]) -> None:
        """Each moving joint's and block's pose at these ticks (after :meth:`log_static`)."""
        tree = self._tree
        base = f"{PREFIX}/{tree.name}"
        for i, name in enumerate(self.joints):
            joint = tree.get_joint_by_name(name)
            if joint is None:
                raise RobotViewError(f"joint {name} missing from the URDF tree")
            stream.send_columns(f"{base}/joints/{name}", indexes=indexes,
                                columns=joint.compute_transform_columns(q[:, i], clamp=False))
        for k, name in enumerate(self.blocks):
            adr = len(self.joints) + 7 * k
            wxyz = q[:, adr + 3:adr + 7]
            stream.send_columns(
                f"world/blocks/{name}", indexes=indexes,
                columns=rr.Transform3D.columns(translation=q[:, adr:adr + 3],
                                               quaternion=wxyz[:, [1, 2, 3, 0]]))
