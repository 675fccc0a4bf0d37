"""Fast unit tests of the robot package: assets, joint layouts, FK agreement, registry."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from domains.blocks.layout import BlockSpec, Layout
from icarus.env import Action, Status
from icarus.errors import ActionError
from robot import actions
from robot.assets import ACTIVE_JOINTS, share_dir
from robot.joints import GRASP_FRAME, JointMap, pin_model, wxyz_to_xyzw, xyzw_to_wxyz
from robot.scene import SceneConfig, compile_scene, home_qpos
from robot.world import MujocoWorld

LAYOUT = Layout("unit", (BlockSpec("b2", 0.1, 0.0), BlockSpec("b1", -0.2, 0.1)))


@pytest.fixture(scope="module")
def scene():
    model, _ = compile_scene(LAYOUT, SceneConfig())
    full = pin_model()
    return model, full


@pytest.fixture(scope="module")
def world():
    return MujocoWorld(LAYOUT)


def test_talos_meshes_load(scene):
    """The Talos URDF compiles with its STL meshes from the installed share folder."""
    model, _ = scene
    assert (share_dir() / "robots/talos_data/meshes/arm/arm_1.stl").is_file()
    assert model.nmesh > 20 and model.mesh_vertnum.min() > 0
    mesh = mujoco.mjtGeom.mjGEOM_MESH
    robot_geoms = [g for g in range(model.ngeom) if model.geom_type[g] == mesh]
    assert len(robot_geoms) > 20


def test_actuators_keep_joint_limits(scene):
    """Every active joint has a position actuator whose control range is the joint range."""
    model, _ = scene
    for name in ACTIVE_JOINTS:
        act = model.actuator(name)
        jnt = model.joint(name)
        assert model.actuator_trnid[act.id, 0] == jnt.id
        assert model.jnt_limited[jnt.id]
        np.testing.assert_allclose(model.actuator_ctrlrange[act.id], model.jnt_range[jnt.id])


def test_robot_links_do_not_collide(scene):
    """Robot meshes are visual only (contype = conaffinity = 0); blocks and table collide."""
    model, _ = scene
    for g in range(model.ngeom):
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            assert model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
    assert model.geom_contype[model.geom("b1_geom").id] == 1


def test_quaternion_order_round_trip():
    """wxyz <-> xyzw conversions are inverse and put w where each library wants it."""
    q = np.array([0.9, 0.1, -0.3, 0.2])
    assert wxyz_to_xyzw(q)[3] == 0.9
    np.testing.assert_array_equal(xyzw_to_wxyz(wxyz_to_xyzw(q)), q)


def test_fk_agrees_between_mujoco_and_pinocchio(scene):
    """The grasp frame from MuJoCo and Pinocchio agree to 1e-6 m for random configurations."""
    model, full = scene
    data = mujoco.MjData(model)
    pdata = full.createData()
    jmap = JointMap.build(model, full, full, [b.name for b in LAYOUT.blocks])
    rng = np.random.default_rng(0)
    fid = full.getFrameId(GRASP_FRAME)
    for _ in range(8):
        qpos = home_qpos(model, SceneConfig())
        for name, adr in zip(ACTIVE_JOINTS, jmap.mj_qpos, strict=True):
            lo, hi = model.jnt_range[model.joint(name).id]
            lo, hi = max(lo, -2.0), min(hi, 2.0)
            qpos[adr] = rng.uniform(lo, hi)
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        q = jmap.mj_to_pin(qpos, full)
        pin.framesForwardKinematics(full, pdata, q)
        site = model.site(GRASP_FRAME).id
        np.testing.assert_allclose(data.site_xpos[site], pdata.oMf[fid].translation, atol=1e-6)
        np.testing.assert_allclose(
            data.site_xmat[site].reshape(3, 3), pdata.oMf[fid].rotation, atol=1e-6)
        back = qpos.copy()
        back[list(jmap.mj_qpos)] = 0.0
        jmap.pin_to_mj(q, back)
        np.testing.assert_array_equal(back, qpos)


def test_percepts_vocabulary_and_order(world):
    """Blocks sorted by name, then gripper, table, robot; the shared attribute names."""
    ps = world.percepts()
    assert [(p.type, p.name) for p in ps] == [
        ("block", "b1"), ("block", "b2"), ("gripper", "g-right"), ("table", "t1"),
        ("robot", "mahru")]
    b1 = ps[0]
    assert [k for k, _ in b1.attrs] == ["x", "y", "z", "width", "shape"]
    assert abs(b1.get("x") + 0.2) < 1e-4 and abs(b1.get("z") - LAYOUT.block_z()) < 5e-4
    assert b1.get("shape") == "cube" and b1.get("width") == 0.05
    assert ps[2].get("status") == "empty"
    assert ps[3].get("height") == 0.75 and ps[4].get("reach-xmax") == 0.6


def test_unknown_action_raises_listing_names(world):
    """An unregistered action name raises ActionError naming the registered ones."""
    with pytest.raises(ActionError) as exc:
        world.start(Action("*fly", ()))
    assert "*grasp" in str(exc.value) and "*release" in str(exc.value)
    assert set(exc.value.registered) == set(actions.REGISTRY)


@pytest.mark.parametrize("action, words", [
    (Action("*release", ("b1", 0.0, 0.0, 0.775, "table")), "holding nothing"),
    (Action("*grasp", ("b9", "g-right", "cube")), "unknown block"),
    (Action("*grasp", ("b1", "g-left", "cube")), "unknown gripper"),
    (Action("*grasp", ("b1",)), "takes"),
    (Action("*release", ("b1", "a", 0.0, 0.775, "table")), "numbers"),
])
def test_bad_actions_fail_with_a_reason(world, action, words):
    """Bad arguments and impossible requests are FAILED statuses, not exceptions."""
    world.start(action)
    status = world.status()
    assert status.status is Status.FAILED and words in status.reason


def test_every_shipped_action_is_registered():
    """Each action named in any shipped knowledge file has a MuJoCo controller."""
    from pathlib import Path

    from icarus.parser import parse_knowledge

    names = set()
    for path in sorted((Path(__file__).parents[1] / "conf" / "knowledge").glob("*.lisp")):
        k = parse_knowledge(path.read_text(), str(path))
        names |= {a.fn for s in k.skills for a in s.actions}
    assert names and names <= set(actions.REGISTRY), names - set(actions.REGISTRY)
