"""The Talos URDF from ``example-robot-data``, prepared once for MuJoCo and for Pinocchio.

Both simulators load the SAME text built here, so their kinematics agree by construction:

- ``package://example-robot-data/`` mesh paths point at the installed share folder (found
  through the package's distribution metadata, never a hard-coded path);
- the floating base becomes three planar joints ``base_x``, ``base_y`` (prismatic, [m]) and
  ``base_yaw`` (revolute about z, [rad]) on massless links, with ``base_link`` at the stance
  height above the floor (locomotion is abstracted);
- legs, head and the left arm are turned into fixed joints at their zero (standing) pose;
  the controllers use the torso, the right arm and the right gripper only.
"""

from __future__ import annotations

import functools
import importlib.metadata
import re
from pathlib import Path

from icarus.errors import IcarusError

URDF_NAME = "talos_reduced.urdf"
BASE_JOINTS = ("base_x", "base_y", "base_yaw")
TORSO_JOINTS = ("torso_1_joint", "torso_2_joint")
ARM_JOINTS = tuple(f"arm_right_{i}_joint" for i in range(1, 8))
GRIPPER_JOINT = "gripper_right_joint"
ACTIVE_JOINTS = BASE_JOINTS + TORSO_JOINTS + ARM_JOINTS + (GRIPPER_JOINT,)
FIXED_PREFIXES = ("leg_", "head_", "arm_left_", "gripper_left_")
STANCE_HEIGHT = 1.0831  # [m] base_link above the floor with straight legs (soles on z=0)
BASE_LIMIT = 5.0  # [m] travel of the planar base joints
YAW_LIMIT = 4.0  # [rad]


class AssetError(IcarusError):
    """The robot description could not be found or prepared."""


def share_dir() -> Path:
    """The installed ``share/example-robot-data`` folder of the example-robot-data wheel."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise AssetError("example-robot-data is not installed (pip package)") from exc
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data")))
    if not (path / "robots" / "talos_data").is_dir():
        raise AssetError(f"example-robot-data share folder without talos_data: {path}")
    return path


def urdf_path() -> Path:
    return share_dir() / "robots" / "talos_data" / "robots" / URDF_NAME


_ROOT_CHAIN = """
  <link name="mahru_world"/>
  <link name="mahru_base_x">
    {inertial}
  </link>
  <link name="mahru_base_y">
    {inertial}
  </link>
  <joint name="base_x" type="prismatic">
    <parent link="mahru_world"/><child link="mahru_base_x"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-{lim}" upper="{lim}" effort="1000" velocity="2"/>
  </joint>
  <joint name="base_y" type="prismatic">
    <parent link="mahru_base_x"/><child link="mahru_base_y"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-{lim}" upper="{lim}" effort="1000" velocity="2"/>
  </joint>
  <joint name="base_yaw" type="revolute">
    <parent link="mahru_base_y"/><child link="base_link"/>
    <origin xyz="0 0 {height}" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-{yaw}" upper="{yaw}" effort="1000" velocity="3"/>
  </joint>
"""

_INERTIAL = (
    '<inertial><mass value="0.001"/>'
    '<inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>'
)

# MuJoCo-only compiler hints (urdfdom ignores unknown elements): keep the absolute mesh
# paths and the visual meshes; body fusion of fixed links is fine (sites carry the frames).
_MUJOCO_TAG = '<mujoco><compiler strippath="false" discardvisual="false"/></mujoco>'


@functools.cache
def talos_urdf() -> str:
    """The prepared URDF text (see the module docstring)."""
    share = share_dir()
    text = urdf_path().read_text()
    text = text.replace("package://example-robot-data/", f"{share}/")
    for prefix in FIXED_PREFIXES:
        text = re.sub(
            rf'(<joint name="{prefix}[^"]*" type=")(revolute|continuous|prismatic)(")',
            r"\1fixed\3",
            text,
        )
    chain = _ROOT_CHAIN.format(
        lim=BASE_LIMIT, yaw=YAW_LIMIT, height=STANCE_HEIGHT, inertial=_INERTIAL)
    text, n = re.subn(r"(<robot [^>]*>)", lambda m: m.group(1) + _MUJOCO_TAG + chain, text, count=1)
    if n != 1:
        raise AssetError(f"{URDF_NAME}: no <robot> element")
    return text
