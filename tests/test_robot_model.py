"""Fast unit tests of the robot package: assets, joint layouts, FK agreement, registry."""

from __future__ import annotations

import itertools
import math

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from domains.blocks.layout import BlockSpec, Layout
from icarus.env import Action, Status
from icarus.errors import ActionError
from robot import actions
from robot.assets import ACTIVE_JOINTS, share_dir
from robot.fingers import angle_for, footprint, gap_of, hits
from robot.joints import GRASP_FRAME, JointMap, pin_model, wxyz_to_xyzw, xyzw_to_wxyz
from robot.scene import FINGER_MIMIC, ROBOT, SceneConfig, compile_scene, home_qpos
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


def test_contact_groups(scene):
    """With collisions on, the robot's collision hulls touch the table and the blocks but not
    each other; blocks touch the table, each other and the robot; the floor blocks only. Off,
    the robot has no collision geoms. On is the default."""
    default, _ = scene
    assert any(default.geom_contype[g] & ROBOT for g in range(default.ngeom))
    off, _ = compile_scene(LAYOUT, SceneConfig(collisions=False))
    assert not any(off.geom_contype[g] & ROBOT for g in range(off.ngeom))
    model, _ = compile_scene(LAYOUT, SceneConfig(collisions=True))

    def touch(a: int, b: int) -> bool:
        return bool(model.geom_contype[a] & model.geom_conaffinity[b]
                    or model.geom_contype[b] & model.geom_conaffinity[a])

    hulls = [g for g in range(model.ngeom) if model.geom_contype[g] == ROBOT]
    visual = [g for g in range(model.ngeom) if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH
              and not model.geom_contype[g]]
    assert len(hulls) > 40 and len(visual) > 40
    assert all(model.geom_conaffinity[g] == 0 for g in visual)
    names = {model.body(model.geom_bodyid[g]).name for g in hulls}
    assert {"arm_right_4_link", "gripper_right_fingertip_1_link", "gripper_right_fingertip_3_link",
            "torso_2_link", "base_link"} <= names
    block, other, top = (model.geom(n).id for n in ("b1_geom", "b2_geom", "table_top"))
    floor = model.geom("floor").id
    assert touch(hulls[0], block) and touch(hulls[0], top) and not touch(hulls[0], hulls[1])
    assert touch(block, top) and touch(block, other) and touch(block, floor)
    assert not touch(hulls[0], floor)


def test_fingers_follow_the_gripper_joint(scene):
    """MuJoCo ignores URDF mimic: joint equalities couple each passive finger hinge to
    gripper_right_joint (multiplier +-1), so closing the gripper closes both jaws."""
    model, _ = compile_scene(LAYOUT, SceneConfig(collisions=True))
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos(model, SceneConfig())
    data.ctrl[model.actuator("gripper_right_joint").id] = -0.3
    for _ in range(500):
        mujoco.mj_step(model, data)
    q = data.joint("gripper_right_joint").qpos[0]
    assert q == pytest.approx(-0.3, abs=0.02)
    for link, mult in FINGER_MIMIC:
        assert data.joint(f"{link}_joint").qpos[0] == pytest.approx(mult * q, abs=2e-3)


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


@pytest.mark.parametrize("q", [0.0, -0.2, -0.3])
def test_finger_geometry_matches_the_model(q):
    """robot.fingers' jaw gap and fingertip footprint agree with the fingertips' collision
    boxes in the compiled model (to 1.5 mm), so the yaw and release-height choices see the
    fingers where MuJoCo has them; the boxes stay square to the grasp frame at any opening."""
    model, _ = compile_scene(LAYOUT, SceneConfig(collisions=True))
    data = mujoco.MjData(model)
    data.qpos[model.joint("gripper_right_joint").qposadr[0]] = q
    for link, mult in FINGER_MIMIC:
        data.qpos[model.joint(f"{link}_joint").qposadr[0]] = mult * q
    mujoco.mj_forward(model, data)
    site, rot = data.site(GRASP_FRAME).xpos, data.site(GRASP_FRAME).xmat.reshape(3, 3)
    boxes = []
    for k in (1, 2, 3):
        body = model.body(f"gripper_right_fingertip_{k}_link").id
        g = next(g for g in range(model.ngeom) if model.geom_bodyid[g] == body
                 and model.geom_contype[g])
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX  # robot.scene._fingertip_boxes
        v = np.array(list(itertools.product(*[(-h, h) for h in model.geom_size[g]])))
        local = (v @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g] - site) @ rot
        assert np.allclose(rot.T @ data.geom_xmat[g].reshape(3, 3), np.eye(3), atol=1e-6)
        boxes.append((local[:, 0].min(), local[:, 0].max(), local[:, 1].min(), local[:, 1].max()))
    expected = footprint(gap_of(q))
    for got, want in zip(sorted(boxes), sorted(expected), strict=True):
        np.testing.assert_allclose(got, want, atol=1.5e-3)
    assert angle_for(gap_of(q)) == pytest.approx(q, abs=1e-9)


def test_finger_hits():
    """A neighbour along the jaw axis is in the open fingers' way; one across the single jaw's
    side, or far, is not; a quarter turn swaps the axes."""
    gap, w = 0.062, 0.05
    assert hits(0.0, 0.0, 0.0, gap, [(0.0, 0.05)], w) == 1
    assert hits(0.0, 0.0, 0.0, gap, [(0.0, -0.05)], w) == 1
    assert hits(0.0, 0.0, 0.0, gap, [(0.3, 0.3)], w) == 0
    assert hits(math.pi / 2, 0.0, 0.0, gap, [(0.0, 0.05)], w) == 0
    assert hits(0.0, 0.0, 0.0, gap, [(0.05, -0.05)], w) == 0  # diagonal, single-jaw side
    assert hits(0.0, 0.0, 0.0, gap, [(0.05, 0.05)], w) == 1  # diagonal, double-jaw side


class _Base:
    """The part of robot.control.Robot that Approach's waypoint phase uses."""

    def __init__(self):
        self.base_cmd, self.q_cmd = np.zeros(3), None
        self.ik = type("IK", (), {"grasp_pose": staticmethod(lambda q, base: None)})()


def _base_speeds(approach, dt=0.02, ticks=400):
    """[m/s] of the base command, tick by tick, until the waypoints are done."""
    robot, speeds = _Base(), []
    while approach.waypoints and len(speeds) < ticks:
        before = robot.base_cmd.copy()
        approach.step(robot, dt)
        speeds.append(float(np.linalg.norm(robot.base_cmd[:2] - before[:2])) / dt)
    return robot, np.array(speeds)


def test_approach_accel_ramps_the_base_speed():
    """With ``accel`` the base command speeds up and slows down at most accel [m/s^2] (a block
    held by friction was shaken out of the jaws by a start at full speed), reaching the
    waypoint; without it the first tick is already at full speed."""
    from robot.primitives import Approach

    dt, accel = 0.02, 0.5
    robot, speeds = _base_speeds(Approach([(1.0, 0.0, 0.5)], speed=0.5, yaw_rate=1.0,
                                          accel=accel), dt)
    assert robot.base_cmd == pytest.approx([1.0, 0.0, 0.5])
    assert speeds.max() <= 0.5 + 1e-9 and speeds.max() > 0.45
    # (the last tick covers what is left: the discrete stopping profile ends a little harder)
    assert np.abs(np.diff(np.r_[0.0, speeds, 0.0])).max() <= accel * dt * 2
    _, jerky = _base_speeds(Approach([(1.0, 0.0, 0.5)], speed=0.5, yaw_rate=1.0), dt)
    assert jerky[0] == pytest.approx(0.5)
