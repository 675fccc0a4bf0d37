"""The MuJoCo scene, built programmatically with ``mujoco.MjSpec`` from a Layout.

World frame: z up, metres. Contents: floor, a table (top spanning the layout's table extents at
``table.height``), one free-jointed cube per block, the Talos robot from the prepared URDF with
planar base joints, position actuators on the active joints, lights and cameras.

Simplifications for speed and robustness (documented in the README):

- robot collisions can be switched off (``SceneConfig.collisions``, default on): on, the URDF's
  collision meshes (MuJoCo uses their convex hulls) of torso, arms, legs, hand and fingers touch
  the table and the blocks (contact bits :data:`TABLE`, :data:`BLOCK`, :data:`ROBOT`; no
  self-collision); off, they are removed and the robot passes through everything;
- the right gripper's finger links are articulated and coupled to ``gripper_right_joint`` by
  joint equalities (:data:`FINGER_MIMIC`); the held block is attached by a weld equality
  (see :mod:`robot.control`): one per block and quarter turn (:data:`QUARTERS`), so the hand
  can hold a cube by any pair of faces without the weld turning the block to match the hand;
- robot bodies have gravity compensation (``gravcomp = 1``), so the position actuators track
  IK targets without steady-state sag;
- legs, head and left arm are fixed in the standing pose; the base moves on x/y slides and a
  yaw hinge (locomotion abstracted).
"""

from __future__ import annotations

import functools

import numpy as np

from domains.blocks.layout import Layout

from .assets import ACTIVE_JOINTS, BASE_JOINTS, GRIPPER_JOINT, talos_urdf
from .config import SceneConfig  # noqa: F401 - re-exported (light: robot.config)
from .joints import GRASP_FRAME, grasp_site_placement, pin_model
from .render import mujoco  # GL backend deferred to the first render: see robot.render

BLOCK_MASS = 0.05  # [kg]
BLOCK_FRICTION = (1.0, 0.005, 0.0001)  # sliding, torsional, rolling
TABLE_THICKNESS = 0.04  # [m]
# contact bits (MuJoCo collides a pair when contype & conaffinity of either way is nonzero):
# table and floor touch blocks and the robot, blocks touch everything, the robot touches the
# table and the blocks but not itself (no self-collision: its links' hulls overlap at joints)
TABLE, BLOCK, ROBOT = 1, 2, 4
FINGER_FRICTION = (1.0, 0.005, 0.0001)  # sliding, torsional, rolling of the robot's hulls
COLLISION_GROUP = 3  # geom group of the robot's collision hulls (hidden in renders)
# weight of a fingertip pad's solref against the other geom's in their contact (MuJoCo mixes
# the two by solmix): the pad's own, SceneConfig.pad_timeconst, to within 2 % (and the
# geom's solref sets the contact's friction rows as well as its normal one)
PAD_SOLMIX = 100.0
QUARTERS = 4  # weld frames per block, turned k * 90 degrees about the block's z (k < QUARTERS)


def build_spec(layout: Layout, cfg: SceneConfig) -> mujoco.MjSpec:
    """The scene as an (uncompiled) MjSpec."""
    spec = mujoco.MjSpec.from_string(talos_urdf())
    spec.modelname = f"mahru_{layout.name}"
    spec.option.timestep = cfg.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.noslip_iterations = 0  # measured: slower, and no better than impratio
    if cfg.collisions:
        spec.option.impratio = cfg.impratio
    if cfg.sleep:  # blocks at rest sleep (SceneConfig.sleep); MuJoCo wakes them on contact,
        spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)  # weld or qpos write
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    _robot(spec, cfg)
    if cfg.collisions:  # visual-only fingers need no joints (and the qpos layout stays the
        _fingers(spec, cfg)  # URDF's, which experiments/mujoco_view.py derives from it)
    _world(spec, layout)
    for b in sorted(layout.blocks, key=lambda b: b.name):
        _block(spec, b.name, b.x, b.y, layout.block_z(), layout.block_width)
    for b in sorted(layout.blocks, key=lambda b: b.name):
        for k in range(QUARTERS):
            weld = spec.add_equality()
            weld.name = weld_name(b.name, k)
            weld.type = mujoco.mjtEq.mjEQ_WELD
            weld.objtype = mujoco.mjtObj.mjOBJ_SITE
            weld.name1 = GRASP_FRAME
            weld.name2 = block_site(b.name, k)
            weld.active = False
            weld.solref = [2 * cfg.timestep, 1.0]  # as stiff as the step allows
    return spec


def weld_name(block: str, quarter: int = 0) -> str:
    """The weld equality that attaches ``block`` to the grasp site: it makes the grasp frame
    coincide with the block's site turned ``quarter`` * 90 degrees about the block's z."""
    return f"weld_{block}" if quarter == 0 else f"weld_{block}_q{quarter}"


def block_site(block: str, quarter: int = 0) -> str:
    """The site at the block's centre, turned ``quarter`` * 90 degrees about its z."""
    return f"{block}_site" if quarter == 0 else f"{block}_site_q{quarter}"


def _robot(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    boxes = _hull_boxes() if cfg.hulls == "box" else {}
    pads = _fingertip_boxes() if cfg.collisions else {}
    n = 0
    for geom in list(spec.geoms):
        if geom.contype or geom.conaffinity:  # a URDF collision mesh (MuJoCo: its convex hull)
            if not cfg.collisions:  # a robot the blocks and the table pass through
                spec.delete(geom)
                continue
            geom.name, n = f"hull{n}", n + 1
            if geom.name in pads:  # a right fingertip: its box (see _fingertip_boxes)
                geom.type = mujoco.mjtGeom.mjGEOM_BOX
                geom.pos, geom.quat, geom.size = pads[geom.name]
                geom.meshname = ""  # else the compiler fits the box to the mesh again
                geom.solref = [cfg.pad_timeconst, 1.0]  # SceneConfig.pad_timeconst
                geom.solmix = PAD_SOLMIX
            elif geom.name in boxes:
                geom.type = mujoco.mjtGeom.mjGEOM_BOX
                geom.pos, geom.size = boxes[geom.name]
            geom.contype, geom.conaffinity = ROBOT, 0  # touches table and blocks, not itself
            geom.group = COLLISION_GROUP
            geom.rgba = [0.8, 0.2, 0.2, 0.0]
            geom.friction = list(FINGER_FRICTION)
            geom.condim = 4
            continue
        geom.contype = 0  # a visual mesh
        geom.conaffinity = 0
    for body in spec.bodies:
        if body.name != "world":
            body.gravcomp = 1.0
    pos, quat = grasp_site_placement(pin_model())
    hand = spec.body("arm_right_7_link")
    site = hand.add_site()
    site.name = GRASP_FRAME
    site.pos = pos
    site.quat = quat
    site.size = [0.006, 0.006, 0.006]
    site.rgba = [1, 0, 0, 0.0]
    for name in ACTIVE_JOINTS:
        joint = spec.joint(name)
        joint.armature = cfg.armature
        joint.damping = [0.0, 0.0, 0.0]
        joint.frictionloss = 0.0
        act = spec.add_actuator()
        act.name = name
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.target = name
        kp = cfg.kp_base if name in BASE_JOINTS else cfg.kp_arm
        act.set_to_position(kp=cfg.kp_gripper if name == GRIPPER_JOINT else kp,
                            dampratio=cfg.dampratio)
        if name == GRIPPER_JOINT:  # the URDF's effort limit: the fingers squeeze, never crush
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = [-cfg.grip_torque, cfg.grip_torque]
        act.ctrllimited = True
        act.ctrlrange = joint.range


# The right gripper's passive links (fixed in the reduced URDF, whose ``mimic`` tags MuJoCo
# ignores) and their mimic multipliers of ``gripper_right_joint``: a four-bar linkage per jaw
# keeping the fingertips parallel; each gets a hinge about its x axis coupled to the driven
# joint by a joint equality (MuJoCo fuses fixed links, but not bodies with joints).
FINGER_MIMIC = (
    ("gripper_right_inner_double", 1.0), ("gripper_right_fingertip_1", -1.0),
    ("gripper_right_fingertip_2", -1.0), ("gripper_right_motor_single", -1.0),
    ("gripper_right_inner_single", -1.0), ("gripper_right_fingertip_3", -1.0),
)
FINGERTIPS = tuple(f"{link}_link" for link, _ in FINGER_MIMIC if "fingertip" in link)
FINGER_ARMATURE = 1e-3  # [kg m^2] on the passive finger hinges (stability at 500 Hz)
# [kg m^2] on the driven gripper joint once the fingers are articulated: the arm's 0.1 made the
# jaws a flywheel that bounced open off the block they closed on, and dropped it
GRIPPER_ARMATURE = 5e-3


@functools.cache
def _hull_boxes() -> dict[str, tuple[list[float], list[float]]]:
    """Each collision mesh's bounding box in its geom frame: name -> (pos, half sizes) [m]."""
    spec = mujoco.MjSpec.from_string(talos_urdf())
    n = 0
    for geom in spec.geoms:
        if geom.contype or geom.conaffinity:
            geom.name, n = f"hull{n}", n + 1
    model = spec.compile()
    out = {}
    for g in range(model.ngeom):
        name = model.geom(g).name
        if name.startswith("hull") and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            centre, half = model.geom_aabb[g, :3], np.maximum(model.geom_aabb[g, 3:], 1e-3)
            pos = spec.geom(name).pos + _rotate(spec.geom(name).quat, centre)
            out[name] = (list(pos), list(half))
    return out


@functools.cache
def _fingertip_boxes() -> dict[str, tuple[list[float], list[float], list[float]]]:
    """Each fingertip's collision box, name -> (pos, quat wxyz, half sizes) [m] in its body's
    frame: the bounding box of its hull in the grasp frame (the four-bar keeps a fingertip's
    orientation in the hand fixed, so the box stays square to a held cube). The hull's inner
    face is not flat (a raised pad near its top): a cube between the jaws touched it on a 6 mm
    band near its top edge, 1.4 mm in from its corners for the double jaw, and pivoted and
    crept out of the grasp; the box's inner face is the pad's plane, the whole fingertip."""
    spec = mujoco.MjSpec.from_string(talos_urdf())
    _fingers(spec, SceneConfig())
    n = 0
    for geom in spec.geoms:
        if geom.contype or geom.conaffinity:
            geom.name, n = f"hull{n}", n + 1
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    hand = model.body("arm_right_7_link").id
    pos, quat = grasp_site_placement(pin_model())
    site_rot = data.xmat[hand].reshape(3, 3) @ _matrix(quat)
    site_pos = data.xpos[hand] + data.xmat[hand].reshape(3, 3) @ pos
    out = {}
    for g in range(model.ngeom):
        mesh, body = model.geom_dataid[g], model.geom_bodyid[g]
        if not model.geom(g).name.startswith("hull") or \
                model.body(body).name not in FINGERTIPS:
            continue
        v = model.mesh_vert[model.mesh_vertadr[mesh]:][:model.mesh_vertnum[mesh]]
        local = (v @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g] - site_pos) @ site_rot
        lo, hi = local.min(axis=0), local.max(axis=0)
        body_rot = data.xmat[body].reshape(3, 3)
        centre = site_pos + site_rot @ ((lo + hi) / 2)
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, (body_rot.T @ site_rot).flatten())
        out[model.geom(g).name] = (list(body_rot.T @ (centre - data.xpos[body])), list(q),
                                   list((hi - lo) / 2))
    return out


def _matrix(quat) -> np.ndarray:
    out = np.zeros(9)
    mujoco.mju_quat2Mat(out, np.asarray(quat, float))
    return out.reshape(3, 3)


def _rotate(quat, v) -> np.ndarray:
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.asarray(v, float), np.asarray(quat, float))
    return out


def _fingers(spec: mujoco.MjSpec, cfg: SceneConfig) -> None:
    driven = spec.joint(GRIPPER_JOINT)
    driven.armature = GRIPPER_ARMATURE
    lo, hi = driven.range
    for link, mult in FINGER_MIMIC:
        joint = spec.body(f"{link}_link").add_joint()
        joint.name = f"{link}_joint"
        joint.type = mujoco.mjtJoint.mjJNT_HINGE
        joint.axis = [1.0, 0.0, 0.0]
        joint.range = sorted((mult * lo, mult * hi))
        joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        joint.armature = FINGER_ARMATURE
        eq = spec.add_equality()
        eq.name = f"{link}_mimic"
        eq.type = mujoco.mjtEq.mjEQ_JOINT
        eq.name1, eq.name2 = joint.name, GRIPPER_JOINT
        eq.data[:5] = [0.0, mult, 0.0, 0.0, 0.0]  # q = mult * q_gripper
        eq.solref = [2 * cfg.timestep, 1.0]


def _world(spec: mujoco.MjSpec, layout: Layout) -> None:
    t = layout.table
    wb = spec.worldbody
    floor = wb.add_geom()
    floor.name = "floor"
    floor.type = mujoco.mjtGeom.mjGEOM_PLANE
    floor.size = [4, 4, 0.1]
    floor.rgba = [0.55, 0.6, 0.65, 1]
    floor.contype, floor.conaffinity = TABLE, BLOCK  # the robot's soles would touch it always
    table = wb.add_body()
    table.name = "table"
    cx, cy = (t.xmin + t.xmax) / 2, (t.ymin + t.ymax) / 2
    hx, hy = (t.xmax - t.xmin) / 2, (t.ymax - t.ymin) / 2
    table.pos = [cx, cy, t.height - TABLE_THICKNESS / 2]
    top = table.add_geom()
    top.name = "table_top"
    top.type = mujoco.mjtGeom.mjGEOM_BOX
    top.size = [hx, hy, TABLE_THICKNESS / 2]
    top.rgba = [0.6, 0.45, 0.3, 1]
    top.friction = [1.0, 0.005, 0.0001]
    top.contype, top.conaffinity = TABLE, BLOCK | ROBOT
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        leg = table.add_geom()
        leg.name = f"table_leg{i}"
        leg.type = mujoco.mjtGeom.mjGEOM_BOX
        leg_h = (t.height - TABLE_THICKNESS) / 2
        leg.size = [0.025, 0.025, leg_h]
        leg.pos = [sx * (hx - 0.05), sy * (hy - 0.05), -TABLE_THICKNESS / 2 - leg_h]
        leg.rgba = [0.45, 0.33, 0.22, 1]
        leg.contype, leg.conaffinity = TABLE, ROBOT  # the blocks stay on the top
    # the shadow-casting light is on the far side (+y) from the robot: its shadow falls behind
    # it, on the floor, not across the table and the letter
    for i, pos in enumerate(([0.3, 1.5, 3.0], [-1.5, -1.0, 2.5])):
        light = wb.add_light()
        light.name = f"light{i}"
        light.pos = pos
        light.dir = -np.asarray(pos) / np.linalg.norm(pos)
        light.diffuse = [0.6, 0.6, 0.6]
        light.castshadow = i == 0
    _camera(wb, "overview", [0.3, 1.8, 2.4])  # from +y: table, letter and robot
    _camera(wb, "top", [0.0, 0.01, t.height + 1.6])


def _camera(wb, name: str, pos) -> None:
    """A camera at ``pos`` [m] that keeps the table in view."""
    cam = wb.add_camera()
    cam.name = name
    cam.pos = pos
    cam.mode = mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODY
    cam.targetbody = "table"
    cam.fovy = 45


def _block(spec: mujoco.MjSpec, name: str, x: float, y: float, z: float, width: float) -> None:
    body = spec.worldbody.add_body()
    body.name = name
    body.pos = [x, y, z]
    joint = body.add_freejoint()
    joint.name = f"{name}_joint"
    geom = body.add_geom()
    geom.name = f"{name}_geom"
    geom.type = mujoco.mjtGeom.mjGEOM_BOX
    geom.size = [width / 2] * 3
    geom.mass = BLOCK_MASS
    geom.friction = list(BLOCK_FRICTION)
    geom.rgba = [0.15, 0.45, 0.85, 1]
    geom.condim = 4
    geom.contype, geom.conaffinity = BLOCK, TABLE | BLOCK | ROBOT
    for k in range(QUARTERS):
        site = body.add_site()
        site.name = block_site(name, k)
        site.quat = [np.cos(k * np.pi / 4), 0.0, 0.0, np.sin(k * np.pi / 4)]  # wxyz, k * 90 deg
        site.size = [0.004, 0.004, 0.004]
        site.rgba = [0, 0, 0, 0]


def compile_scene(layout: Layout, cfg: SceneConfig) -> tuple[mujoco.MjModel, mujoco.MjSpec]:
    """Compile the scene (``qpos0`` is the URDF zero pose; see :func:`home_qpos`)."""
    spec = build_spec(layout, cfg)
    return spec.compile(), spec


def home_qpos(model: mujoco.MjModel, cfg: SceneConfig) -> np.ndarray:
    """``qpos0`` with the base at its start pose. (Not baked into ``qpos0``: MuJoCo measures
    slide and hinge displacements from ``qpos0``.)"""
    qpos = model.qpos0.copy()
    for name, value in zip(BASE_JOINTS, (cfg.start_x, cfg.start_y, cfg.start_yaw), strict=True):
        qpos[model.jnt_qposadr[model.joint(name).id]] = value
    return qpos
