"""The robot in the Rerun view follows the scene's joints, not the URDF's alone: with robot
collisions on (or the friction grasp) ``robot/scene.py`` articulates six finger links the URDF
fixes, and the view reads the recorded states by the joints of the scene the recorded config
builds (``experiments.urdfmodel.scene_joints``)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from experiments import mcapio
from experiments.mujoco_view import RobotView, RobotViewError
from experiments.urdfmodel import (
    SceneJoint,
    UrdfModel,
    articulated,
    moving_joints,
    scene_joints,
)
from tests.exp_helpers import execute
from tests.test_rrd_view import _chunks, _rows

FINGERS = ("gripper_right_inner_double_joint", "gripper_right_fingertip_1_joint",
           "gripper_right_fingertip_2_joint", "gripper_right_motor_single_joint",
           "gripper_right_inner_single_joint", "gripper_right_fingertip_3_joint")


def _config(**sim):
    from experiments.spec import mujoco_config

    return mujoco_config(sim)


def _compiled(config, blocks):
    from domains.blocks.layout import from_mapping
    from robot.scene import build_spec

    layout = from_mapping({"name": "t", "blocks": [
        {"name": n, "x": -0.3 + 0.1 * i, "y": 0.0} for i, n in enumerate(blocks)]})
    return build_spec(layout, config.scene_config()).compile()


@pytest.mark.parametrize("sim", [{}, {"scene": {"collisions": True}}, {"grasp": "friction"},
                                 {"scene": {"collisions": True, "hulls": "box"}}])
def test_qpos_layout_is_the_scenes(sim):
    """For each config, every joint of the view sits at the compiled scene's qpos address."""
    from robot.assets import talos_urdf

    config = _config(**sim)
    blocks = ["zz", "a1", "m"]
    model = _compiled(config, blocks)
    view = RobotView(talos_urdf(), blocks, scene_joints(config))
    fingers = config.scene_config().collisions
    assert set(FINGERS) <= set(view.joints) if fingers else not set(FINGERS) & set(view.joints)
    assert (view.nq, view.nv) == (model.nq, model.nv)
    for i, name in enumerate(view.joints):
        assert int(model.jnt_qposadr[model.joint(name).id]) == i, name
    for k, b in enumerate(view.blocks):
        assert int(model.jnt_qposadr[model.joint(f"{b}_joint").id]) == len(view.joints) + 7 * k


URDF = ('<robot name="x"><link name="r"/><link name="a"/><link name="b"/>'
        '<joint name="ja" type="revolute"><parent link="r"/><child link="a"/>'
        '<axis xyz="0 0 1"/></joint>'
        '<joint name="jb" type="fixed"><parent link="a"/><child link="b"/>'
        '<origin xyz="0 0 0.1" rpy="0 0 0"/></joint></robot>')


def test_articulated_moves_the_fixed_joints_the_scene_moves():
    ja = SceneJoint("ja", "revolute", "a", (0.0, 0.0, 1.0), (-1.0, 1.0))
    hinge = SceneJoint("b_hinge", "revolute", "b", (1.0, 0.0, 0.0), (0.0, 0.5))
    text = articulated(URDF, [ja, hinge])
    assert moving_joints(text) == ("r", ("ja", "b_hinge"))
    assert 'xyz="0 0 0.1"' in text and 'lower="0.0"' in text and 'upper="0.5"' in text
    assert articulated(URDF, [ja]) == URDF
    with pytest.raises(RobotViewError, match="link a: the URDF moves it by revolute ja"):
        articulated(URDF, [SceneJoint("other", "revolute", "a", (0.0, 0.0, 1.0), (0, 1))])
    with pytest.raises(RobotViewError, match="no joint to: nowhere"):
        articulated(URDF, [SceneJoint("j", "revolute", "nowhere", (1.0, 0.0, 0.0), (0, 1))])


def test_view_refuses_a_scene_the_urdf_does_not_match():
    with pytest.raises(RobotViewError, match="are not the scene's"):
        RobotView(URDF, [], [SceneJoint("jb", "revolute", "b", (1.0, 0.0, 0.0), (0, 1)),
                             SceneJoint("ja", "revolute", "a", (0.0, 0.0, 1.0), (0, 1))])


@pytest.mark.parametrize("sim", [None, [1, 2], {"grasp": "glue"}, {"scene": {"nosuch": 1}},
                                 {"scene": "no"}])
def test_unusable_recorded_config_draws_no_robot(sim, capsys):
    assert RobotView.from_recording(["b1"], sim) is None
    err = capsys.readouterr().err
    assert err.startswith("rrd: robot not drawn: ") and len(err.strip().splitlines()) == 1


def _angle(quat, origin) -> float:
    """The angle [rad] about +x of the joint rotation ``quat`` after its URDF ``origin``
    rotation, quaternions (x, y, z, w)."""
    from experiments.foxglove_robot import quat_mul

    ox, oy, oz, ow = origin
    x, y, z, w = quat_mul(np.array([-ox, -oy, -oz, ow]), np.asarray(quat, dtype=float))
    assert abs(y) < 1e-6 and abs(z) < 1e-6
    return 2.0 * math.atan2(x, w)


@pytest.mark.slow
def test_rrd_of_a_collisions_run_poses_fingers_and_blocks_as_recorded(tmp_path):
    """A short run with robot collisions on: the .rrd's finger joint angles and block
    positions, and the Foxglove joint states and block frames of run.mcap, are the recorded
    ones at the compiled scene's qpos addresses (read by the URDF's joints alone, the six
    finger values would shift every block's pose)."""
    from robot.assets import talos_urdf

    out = tmp_path / "run"
    execute(out, ["sim=mujoco", "layout=partial_L", "sim.scene.collisions=true",
                  "max_cycles=24"])
    rec = mcapio.read(out / "run.mcap")
    states = np.array([m.json()["state"] for m in rec.topic("/mujoco/state")])
    blocks = [b["name"] for b in json.loads(rec.metadata["icarus.layout"]["blocks"])]
    model = _compiled(_config(scene={"collisions": True}), blocks)
    chunks = _chunks(Path(out / "run.rrd"))

    def recorded(joint: str) -> np.ndarray:
        return states[:, 1 + int(model.jnt_qposadr[model.joint(joint).id])]

    origins = {j.name: j.origin.quat for j in UrdfModel.parse(talos_urdf()).joints}
    for j in FINGERS:
        quats = _rows(chunks, f"/world/talos/joints/{j}", "Transform3D:quaternion")
        assert len(quats) == len(states), j
        assert np.allclose([_angle(q[0], origins[j]) for q in quats], recorded(j), atol=1e-5), j
    assert np.ptp(recorded("gripper_right_fingertip_1_joint")) > 0.05  # the fingers moved
    for b in blocks:
        adr = 1 + int(model.jnt_qposadr[model.joint(f"{b}_joint").id])
        xyz = _rows(chunks, f"/world/blocks/{b}", "Transform3D:translation")
        assert np.allclose([t[0] for t in xyz], states[:, adr:adr + 3], atol=1e-5), b
    # the Foxglove channels of run.mcap, written during the run, read the states alike
    k = len(states) // 2
    js = {j["name"]: j["position"] for j in rec.topic("/robot/joint_states")[k].decoded()["joints"]}
    assert set(FINGERS) <= set(js)
    for name, value in js.items():
        assert value == pytest.approx(recorded(name)[k], abs=1e-9), name
    tf = {t["child_frame_id"]: t["translation"] for t in rec.topic("/tf")[k].decoded()["transforms"]}
    for b in blocks:
        adr = 1 + int(model.jnt_qposadr[model.joint(f"{b}_joint").id])
        got = [tf[f"block/{b}"][c] for c in "xyz"]
        assert np.allclose(got, states[k, adr:adr + 3], atol=1e-6), b
