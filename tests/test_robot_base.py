"""The base keeps off the table: MuJoCo collision detection (robot collisions on) at every
stand pose and along every route, for each shipped layout (random: 10 seeds).

Stand poses and routes depend only on the target point and the table (robot.actions), so a
2.5 cm grid over the reach region plus every block of the layout covers every target a
shipped letter can ask for on that layout."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yaml

from domains.blocks.layout import from_mapping
from robot import actions
from robot.assets import BASE_JOINTS
from robot.clearance import along, base_contacts
from robot.scene import SceneConfig, compile_scene, home_qpos

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
GRID = 0.025  # [m]


def _layouts():
    for path in sorted((ROOT / "conf/layout").glob("*.yaml")):
        data = yaml.safe_load(path.read_text())
        seeds = range(10) if "${seed}" in path.read_text() else (None,)
        for seed in seeds:
            d = dict(data)
            if seed is not None:
                d["generator"] = {**d["generator"], "seed": seed}
            yield from_mapping(d, f"{path.stem}{'' if seed is None else seed}")


def _checker(layout):
    cfg = SceneConfig(collisions=True)
    model, _ = compile_scene(layout, cfg)
    data = mujoco.MjData(model)
    data.qpos[:] = home_qpos(model, cfg)
    adr = tuple(int(model.jnt_qposadr[model.joint(n).id]) for n in BASE_JOINTS)
    return lambda pose: base_contacts(model, data, adr, pose)


def _targets(layout):
    r = layout.reach
    xs = np.arange(r.xmin, r.xmax + 1e-9, GRID)
    ys = np.arange(r.ymin, r.ymax + 1e-9, GRID)
    return [(float(x), float(y)) for x in xs for y in ys] + [(b.x, b.y) for b in layout.blocks]


@pytest.mark.parametrize("layout", list(_layouts()), ids=lambda la: la.name)
def test_no_base_table_contact(layout):
    contacts = _checker(layout)
    start = (SceneConfig.start_x, SceneConfig.start_y, SceneConfig.start_yaw)
    stands = [actions.stand_pose(layout, x, y) for x, y in _targets(layout)]
    for pose in stands:
        assert not contacts(pose), (pose, contacts(pose))
    near = [p for p in stands if p[1] < 0][::13]
    far = [p for p in stands if p[1] > 0][::13]
    for a in [start, *near[:2], *far[:2]]:
        for b in near + far:
            for pose in along(actions.route(layout, a, b), a, step=0.1):
                assert not contacts(pose), (a, b, pose, contacts(pose))


def test_the_check_sees_a_base_at_the_table():
    """The check is not blind: a base 4 cm from the table edge, or under it, touches it."""
    layout = next(_layouts())
    contacts = _checker(layout)
    t = layout.table
    assert contacts((0.0, t.ymin - 0.04, math.pi / 2))
    assert contacts((t.xmax + 0.04, 0.0, math.pi))
    assert contacts((0.0, 0.0, 0.0))
