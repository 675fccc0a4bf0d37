"""The robot's URDF as data for the viewers, without Rerun or MuJoCo: the link tree, its
moving joints in MuJoCo's qpos order, each joint's origin and axis, each link's visuals.

Used by the Rerun view (``mujoco_view.py``) and the Foxglove channels (``foxglove_robot.py``).
The recorded ``/mujoco/state`` vectors are ``mj_getState(mjSTATE_INTEGRATION)``, i.e.
``[time, qpos..., qvel..., ...]``; the qpos layout of the scene (``robot/scene.py``) is the
robot's moving joints in the URDF tree's depth-first order (MuJoCo's body order), one value
each, then one free joint per block, blocks sorted by name. The scene may move links the URDF
fixes (the articulated fingers with robot collisions on): :func:`scene_joints` lists the
joints of the scene a config builds (the uncompiled ``MjSpec`` of ``robot.scene``, nothing
simulated) and :func:`articulated` turns the URDF's fixed joints they move into moving ones,
so the URDF's moving joints are the scene's, in its order.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback
from domains.blocks.layout import from_mapping

MOVING = ("revolute", "continuous", "prismatic")


class RobotViewError(ValueError):
    """The URDF or the recorded states cannot pose the robot (it is drawn without it)."""


def view_urdf(text: str) -> str:
    """The URDF text for the view: visual geometry only (collision meshes and the MuJoCo
    compiler hints dropped)."""
    text = re.sub(r"<collision\b.*?</collision>", "", text, flags=re.S)
    return re.sub(r"<mujoco>.*?</mujoco>", "", text, flags=re.S)


def _tree(robot: ET.Element) -> tuple[str, dict[str, list[ET.Element]]]:
    children: dict[str, list[ET.Element]] = {}
    child_links = set()
    for j in robot.iter("joint"):
        parent, child = j.find("parent"), j.find("child")
        if parent is None or child is None:
            continue
        children.setdefault(str(parent.get("link")), []).append(j)
        child_links.add(str(child.get("link")))
    roots = [str(k.get("name")) for k in robot.iter("link") if k.get("name") not in child_links]
    if len(roots) != 1:
        raise RobotViewError(f"the URDF has {len(roots)} root links, expected one")
    return roots[0], children


def _preorder(root: str, children: dict[str, list[ET.Element]]) -> list[ET.Element]:
    """All joints, pre-order (a joint, then its subtree; children in file order)."""
    out: list[ET.Element] = []
    stack = list(reversed(children.get(root, ())))
    while stack:
        j = stack.pop()
        out.append(j)
        stack.extend(reversed(children.get(str(j.find("child").get("link")), ())))
    return out


def moving_joints(text: str) -> tuple[str, tuple[str, ...]]:
    """(root link, the 1-DoF joints in depth-first tree order, children in file order)."""
    root, children = _tree(ET.fromstring(text))
    order: list[str] = []
    for j in _preorder(root, children):
        name, kind = str(j.get("name")), str(j.get("type"))
        if kind in MOVING:
            order.append(name)
        elif kind != "fixed":
            raise RobotViewError(f"joint {name}: type {kind} has no one-value pose")
    return root, tuple(order)


@dataclass(frozen=True)
class SceneJoint:
    """A one-value joint of the simulated scene on a URDF link (``link``, MuJoCo's body of the
    same name) at the link's origin: ``kind`` revolute or prismatic, ``axis`` in the link's
    frame, ``limits`` [rad] or [m]."""

    name: str
    kind: str
    link: str
    axis: tuple[float, float, float]
    limits: tuple[float, float]


def scene_joints(config: Any) -> tuple[SceneJoint, ...]:
    """The robot's joints, in qpos order, of the scene ``robot.scene`` builds for ``config``
    (a :class:`robot.world.MujocoConfig`): walked on its uncompiled ``MjSpec`` without blocks
    (theirs are free joints after the robot's), nothing simulated and nothing compiled (but
    the bare URDF, once, when ``scene.hulls`` is ``box``: robot.scene fits its boxes so)."""
    # deferred: mujoco and robot/ (heavy), only when a MuJoCo scene's robot is drawn
    import mujoco

    # deferred: robot/ (mujoco, heavy), as above
    from robot.scene import build_spec

    kinds = {mujoco.mjtJoint.mjJNT_HINGE: "revolute", mujoco.mjtJoint.mjJNT_SLIDE: "prismatic"}
    spec = build_spec(from_mapping({"name": "robot", "blocks": []}), config.scene_config())
    out: list[SceneJoint] = []
    stack = list(reversed(spec.worldbody.bodies))
    while stack:
        body = stack.pop()
        for j in body.joints:
            kind = kinds.get(j.type)
            if kind is None or any(abs(float(v)) > 1e-12 for v in j.pos):
                raise RobotViewError(f"scene joint {j.name} ({j.type}, at {list(j.pos)}) is "
                                     "not a one-value joint at its link's origin")
            out.append(SceneJoint(str(j.name), kind, str(body.name),
                                  tuple(float(v) for v in j.axis),
                                  tuple(float(v) for v in j.range)))
        stack.extend(reversed(body.bodies))
    return tuple(out)


def articulated(text: str, joints: Sequence[SceneJoint]) -> str:
    """``text`` with each fixed joint onto a link that a scene joint moves turned into that
    joint (its name, kind, axis and limits); a moving URDF joint must be the scene's own."""
    by_link = {j.link: j for j in joints}
    done: set[str] = set()

    def swap(m: re.Match) -> str:
        el = ET.fromstring(m.group(0))
        child = el.find("child")
        sj = by_link.get(str(child.get("link"))) if child is not None else None
        if sj is None:
            return m.group(0)
        done.add(sj.link)
        if el.get("type") in MOVING:
            if el.get("name") != sj.name or el.get("type") != sj.kind:
                raise RobotViewError(f"link {sj.link}: the URDF moves it by {el.get('type')} "
                                     f"{el.get('name')}, the scene by {sj.kind} {sj.name}")
            return m.group(0)
        if el.get("type") != "fixed":
            raise RobotViewError(f"joint {el.get('name')}: type {el.get('type')} "
                                 "has no one-value pose")
        el.set("name", sj.name)
        el.set("type", sj.kind)
        for tag in ("axis", "limit", "mimic"):
            for old in el.findall(tag):
                el.remove(old)
        ET.SubElement(el, "axis", xyz=" ".join(repr(v) for v in sj.axis))
        ET.SubElement(el, "limit", lower=repr(sj.limits[0]), upper=repr(sj.limits[1]),
                      effort="0", velocity="0")
        return ET.tostring(el, encoding="unicode")

    out = re.sub(r"<joint\b[^>]*?(?<!/)>.*?</joint>", swap, text, flags=re.S)
    missing = sorted(set(by_link) - done - {_tree(ET.fromstring(out))[0]})
    if missing:
        raise RobotViewError(f"scene joints on links the URDF has no joint to: "
                             f"{', '.join(missing)}")
    return out


def scene_urdf(text: str, joints: Sequence[SceneJoint]) -> str:
    """The view's URDF text (:func:`view_urdf`) of a scene with these robot joints in qpos
    order (none: the URDF's own): :func:`articulated`, checked to move exactly those joints
    in that order."""
    out = view_urdf(articulated(text, joints))
    _, moving = moving_joints(out)
    if joints and moving != tuple(j.name for j in joints):
        raise RobotViewError(f"the URDF's moving joints {', '.join(moving)} are not the "
                             f"scene's {', '.join(j.name for j in joints)}")
    return out


def _floats(text: str | None, n: int, default: float = 0.0) -> tuple[float, ...]:
    if not text:
        return (default,) * n
    vals = tuple(float(v) for v in text.split())
    if len(vals) != n:
        raise RobotViewError(f"URDF: {text!r}: {len(vals)} numbers, expected {n}")
    return vals


def rpy_quat(r: float, p: float, y: float) -> tuple[float, float, float, float]:
    """URDF roll-pitch-yaw (R = Rz(y) Ry(p) Rx(r)) as a unit quaternion (x, y, z, w)."""
    cr, sr = math.cos(r / 2), math.sin(r / 2)
    cp, sp = math.cos(p / 2), math.sin(p / 2)
    cy, sy = math.cos(y / 2), math.sin(y / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


@dataclass(frozen=True)
class Pose:
    xyz: tuple[float, float, float]
    quat: tuple[float, float, float, float]  # x, y, z, w


def _origin(el: ET.Element) -> Pose:
    o = el.find("origin")
    if o is None:
        return Pose((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    return Pose(_floats(o.get("xyz"), 3), rpy_quat(*_floats(o.get("rpy"), 3)))


@dataclass(frozen=True)
class Joint:
    name: str
    kind: str  # revolute, continuous, prismatic, fixed
    parent: str
    child: str
    origin: Pose
    axis: tuple[float, float, float]


@dataclass(frozen=True)
class Visual:
    """One visual of a link: a mesh file (``mesh``, absolute path) or a primitive
    (``box``: size; ``cylinder``: radius, length; ``sphere``: radius)."""

    link: str
    origin: Pose
    rgba: tuple[float, float, float, float]
    mesh: str = ""
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    shape: str = ""  # box, cylinder, sphere when not a mesh
    dims: tuple[float, ...] = ()


@dataclass(frozen=True)
class UrdfModel:
    root: str
    joints: tuple[Joint, ...]  # every joint, pre-order
    moving: tuple[str, ...]  # qpos order
    visuals: tuple[Visual, ...]

    @classmethod
    def parse(cls, text: str) -> UrdfModel:
        robot = ET.fromstring(view_urdf(text))
        root, children = _tree(robot)
        _, moving = moving_joints(view_urdf(text))
        joints = tuple(
            Joint(str(j.get("name")), str(j.get("type")), str(j.find("parent").get("link")),
                  str(j.find("child").get("link")), _origin(j), _axis(j))
            for j in _preorder(root, children))
        materials = {str(m.get("name")): _rgba(m) for m in robot.findall("material")}
        visuals = tuple(v for link in robot.iter("link") for v in _visuals(link, materials))
        return cls(root, joints, moving, visuals)


GREY = (0.7, 0.7, 0.7, 1.0)


def _axis(joint: ET.Element) -> tuple[float, ...]:
    a = joint.find("axis")
    return _floats(a.get("xyz"), 3) if a is not None and a.get("xyz") else (1.0, 0.0, 0.0)


def _rgba(material: ET.Element | None, materials: dict | None = None) -> tuple[float, ...]:
    if material is None:
        return GREY
    color = material.find("color")
    if color is not None and color.get("rgba"):
        return _floats(color.get("rgba"), 4)
    return (materials or {}).get(str(material.get("name")), GREY) or GREY


def _visuals(link: ET.Element, materials: dict) -> list[Visual]:
    out = []
    for v in link.findall("visual"):
        geom = v.find("geometry")
        if geom is None or len(geom) == 0:
            continue
        g = geom[0]
        base = {"link": str(link.get("name")), "origin": _origin(v),
                "rgba": _rgba(v.find("material"), materials)}
        if g.tag == "mesh":
            out.append(Visual(mesh=str(g.get("filename")), scale=_floats(g.get("scale"), 3, 1.0),
                              **base))
        elif g.tag == "box":
            out.append(Visual(shape="box", dims=_floats(g.get("size"), 3), **base))
        elif g.tag == "cylinder":
            out.append(Visual(shape="cylinder", dims=(float(g.get("radius", 0)),
                                                      float(g.get("length", 0))), **base))
        elif g.tag == "sphere":
            out.append(Visual(shape="sphere", dims=(float(g.get("radius", 0)),), **base))
    return out
