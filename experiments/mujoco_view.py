"""Robot geometry for the Rerun view, posed from recorded MuJoCo states.

Builds the MuJoCo world from the recording's own config (through ``robot.world``, so this
module never imports mujoco), then for each recorded state: ``restore_state`` (mj_setState +
mj_forward) and read the geoms' world poses. Robot geoms = visual geoms (group 1) of the
body tree that holds the most bodies.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import rerun as rr

from .recorded import recorded_spec
from .worlds import build_layout, build_world

MESH, BOX = 7, 6  # mjtGeom values
ROBOT_COLOR = (190, 190, 200)


@dataclass(frozen=True)
class Geom:
    index: int
    name: str
    kind: int
    vertices: np.ndarray | None  # (n, 3) [m], geom frame
    faces: np.ndarray | None  # (m, 3)
    half_size: np.ndarray  # (3,) for boxes

    def archetype(self) -> Any:
        if self.kind == MESH and self.vertices is not None:
            return rr.Mesh3D(vertex_positions=self.vertices, triangle_indices=self.faces,
                             albedo_factor=ROBOT_COLOR)
        return rr.Boxes3D(half_sizes=[self.half_size], colors=[ROBOT_COLOR], fill_mode="solid")


class RobotPoser:
    def __init__(self, world: Any):
        self.world = world
        m = world.model
        roots = np.asarray(m.body_rootid)
        counts = np.bincount(roots[1:]) if len(roots) > 1 else np.array([0])
        robot_root = int(np.argmax(counts))
        geoms = []
        for i in range(m.ngeom):
            if int(roots[m.geom_bodyid[i]]) != robot_root or int(m.geom_group[i]) != 1:
                continue
            kind = int(m.geom_type[i])
            verts = faces = None
            if kind == MESH:
                mid = int(m.geom_dataid[i])
                va, vn = int(m.mesh_vertadr[mid]), int(m.mesh_vertnum[mid])
                fa, fn = int(m.mesh_faceadr[mid]), int(m.mesh_facenum[mid])
                verts = np.array(m.mesh_vert[va:va + vn], dtype=np.float32)
                faces = np.array(m.mesh_face[fa:fa + fn], dtype=np.uint32)
            elif kind != BOX:
                kind = BOX  # capsules/cylinders drawn as their bounding box
            geoms.append(Geom(i, f"g{i:03d}", kind, verts, faces, np.array(m.geom_size[i])))
        self.geoms = tuple(geoms)
        # Blocks: one body per block, named like the block (robot/scene.py).
        self.blocks = tuple(
            (b.name, int(m.body(b.name).id)) for b in world.layout.blocks
        )

    @classmethod
    def from_recording(cls, rec: Any) -> RobotPoser | None:
        try:
            spec = recorded_spec(rec)
            world = build_world(spec, build_layout(spec))
        except Exception as exc:  # noqa: BLE001 - the view is optional; say why it is missing
            print(f"rrd: robot not drawn: {exc}")
            return None
        return cls(world)

    def poses(self, states: list[list[float]]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Entity path -> (translations (ticks, 3) [m], rotations (ticks, 3, 3)) for every
        robot geom (``world/robot/<geom>``) and block (``world/blocks/<name>``)."""
        idx = [g.index for g in self.geoms]
        bid = [b for _, b in self.blocks]
        n = len(states)
        gpos, grot = np.empty((n, len(idx), 3)), np.empty((n, len(idx), 3, 3))
        bpos, brot = np.empty((n, len(bid), 3)), np.empty((n, len(bid), 3, 3))
        d = self.world.data
        for t, s in enumerate(states):
            self.world.restore_state(np.asarray(s, dtype=float))
            gpos[t] = d.geom_xpos[idx]
            grot[t] = d.geom_xmat[idx].reshape(-1, 3, 3)
            bpos[t] = d.xpos[bid]
            brot[t] = d.xmat[bid].reshape(-1, 3, 3)
        out = {f"world/robot/{g.name}": (gpos[:, i], grot[:, i]) for i, g in enumerate(self.geoms)}
        for j, (name, _) in enumerate(self.blocks):
            out[f"world/blocks/{name}"] = (bpos[:, j], brot[:, j])
        return out
