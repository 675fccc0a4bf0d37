"""Does the robot's base keep off the table? Stand poses and routes checked in MuJoCo.

A pose check sets the planar base joints of a compiled scene (robot.scene) with the arm in a
given configuration, runs ``mj_forward`` (MuJoCo's collision detection, no time step) and
lists the contacts between the table (top and legs) and the robot's collision hulls other
than the hand's (the hand works on the table top; the base, legs, torso, head and arms must
never touch it). Routes (robot.actions.route) are checked every ``step`` [m] along each leg.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .render import mujoco  # GL backend deferred to the first render: see robot.render
from .scene import ROBOT, TABLE

Pose = tuple[float, float, float]  # base x [m], y [m], yaw [rad]
HAND_BODIES = ("arm_right_7_link", "gripper_right_")  # name prefixes allowed on the table top


def base_contacts(model: mujoco.MjModel, data: mujoco.MjData, base_qpos: tuple[int, int, int],
                  pose: Pose) -> list[tuple[str, str]]:
    """(table geom, robot body) pairs in contact with the base at ``pose``."""
    for adr, v in zip(base_qpos, pose, strict=True):
        data.qpos[adr] = v
    mujoco.mj_forward(model, data)
    return table_contacts(model, data)


def table_contacts(model: mujoco.MjModel, data: mujoco.MjData) -> list[tuple[str, str]]:
    """(table geom, robot body) pairs among ``data``'s contacts now, the hand on the table
    top excepted."""
    out = []
    for i in range(data.ncon):
        c = data.contact[i]
        for table, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
            if model.geom_contype[table] != TABLE or model.geom_contype[other] != ROBOT:
                continue
            body = model.body(model.geom_bodyid[other]).name
            if not (body.startswith(HAND_BODIES) and model.geom(table).name == "table_top"):
                out.append((model.geom(table).name, body))
    return out


def along(waypoints: Iterable[Pose], start: Pose, step: float = 0.05) -> list[Pose]:
    """Poses every ``step`` [m] (and every 0.2 rad of turn) along straight legs from ``start``
    through ``waypoints``, as robot.primitives.Approach drives them."""
    out, prev = [], np.array(start, float)
    for wp in waypoints:
        goal = np.array(wp, float)
        n = max(1, math.ceil(max(np.linalg.norm(goal[:2] - prev[:2]) / step,
                                 abs(goal[2] - prev[2]) / 0.2)))
        out += [tuple(prev + (goal - prev) * (i / n)) for i in range(1, n + 1)]
        prev = goal
    return out
