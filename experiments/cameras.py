"""Cameras for ``replay.py --render``: free MuJoCo cameras aimed from the recorded scene, so
the letter reads upright to whoever looks at the picture.

The robot stands on the table's -y side facing +y, and the letters are laid out in the world
frame with +y "up" (a T's bar at larger y, its stem toward the robot). So:

- ``top``: straight down, image up = +y, image right = +x: a T reads as T (not as ⊥);
- ``front``: from behind the robot's right shoulder, looking down over the table at 55°,
  the letter upright as the robot sees it;
- ``overview``: a wider oblique view of the table, the letter and the robot from the robot's
  side.

Each is framed on the blocks (their bounding box plus a margin), with MuJoCo's vertical field
of view of the model.
"""

from __future__ import annotations

import math

import numpy as np

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

# name -> (azimuth [deg], elevation [deg], distance factor, margin [m])
VIEWS = {
    "top": (90.0, -90.0, 1.0, 0.12),
    "front": (90.0, -68.0, 1.1, 0.12),
    "overview": (30.0, -40.0, 1.0, 0.75),
}
CAMERAS = tuple(VIEWS)


def free_camera(name: str, blocks: np.ndarray, fovy: float, aspect: float):
    """A ``mujoco.MjvCamera`` (free) named ``name``, framing ``blocks`` ((k, 3) centres [m])
    in an image of ``aspect`` = width / height with vertical field of view ``fovy`` [deg]."""
    import mujoco  # deferred: robot.render chooses the GL backend before mujoco renders

    if name not in VIEWS:
        raise ValueError(f"--camera {name}: expected one of {', '.join(CAMERAS)}")
    azimuth, elevation, factor, margin = VIEWS[name]
    lo, hi = blocks.min(axis=0), blocks.max(axis=0)
    half_y = (hi[1] - lo[1]) / 2 + margin
    half_x = (hi[0] - lo[0]) / 2 + margin
    tan = math.tan(math.radians(fovy) / 2)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]]
    cam.azimuth, cam.elevation = azimuth, elevation
    cam.distance = factor * max(half_y / tan, half_x / (tan * aspect))
    return cam
