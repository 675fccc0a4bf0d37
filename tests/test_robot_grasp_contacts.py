"""The friction grasp's contacts: what touches a held block, and where a dropped one lands."""

from __future__ import annotations

import math

import pytest

from domains.blocks.layout import BlockSpec, Layout
from icarus.env import Action, Status
from robot import actions
from robot.benchmark import run_action
from robot.fingers import JAW_DOUBLE, JAW_SINGLE
from robot.scene import PAD_SOLMIX, SceneConfig
from robot.world import MujocoConfig, MujocoWorld

W = 0.05
FINGERTIPS = {n for n in JAW_DOUBLE + JAW_SINGLE if "fingertip" in n}


def _touching(world: MujocoWorld, block: str) -> dict[str, float]:
    """Body name -> normal force [N] summed over its contacts with ``block``."""
    import mujoco
    import numpy as np

    m, d = world.model, world.data
    bid = m.body(block).id
    out: dict[str, float] = {}
    f = np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        a, b = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
        if bid in (a, b):
            other = m.body(int(b if a == bid else a)).name
            mujoco.mj_contactForce(m, d, i, f)
            out[other] = out.get(other, 0.0) + float(f[0])
    return out


def _held(raise_by: float, monkeypatch) -> dict[str, float]:
    monkeypatch.setattr(actions, "FRICTION_RAISE", raise_by)
    layout = Layout("one", (BlockSpec("b1", 0.1, 0.0),))
    world = MujocoWorld(layout, MujocoConfig(grasp="friction"))
    status = run_action(world, Action("*grasp", ("b1", layout.grippers[0], "cube")))
    assert status.status is Status.SUCCEEDED, status.reason
    return _touching(world, "b1")


def test_a_friction_grasp_holds_the_block_by_the_fingertips_only(monkeypatch):
    """Closed on the block's centre, the jaws' inner links came down on its top edges and held
    it there (0.9-1.2 N each, against 0.1-0.2 N of the single fingertip; the double jaw's
    fingertips did not touch it): it crept, leaned and was kicked as the jaws opened. With
    the grasp point FRICTION_RAISE above the centre, the three fingertips alone hold it."""
    held = _held(actions.FRICTION_RAISE, monkeypatch)
    assert set(held) == FINGERTIPS, held
    centred = _held(0.0, monkeypatch)
    inner = {b for b in centred if "inner" in b}
    assert inner and sum(centred[b] for b in inner) > sum(
        centred.get(b, 0.0) for b in FINGERTIPS), centred


@pytest.mark.parametrize("neighbours, bound", [(((-1, 0), (0, -1)), 0.0012),
                                               (((1, 0), (0, -1)), 0.0012),
                                               (((-1, 0), (0, 1)), 0.0012)])
def test_a_friction_drop_into_a_corner_lands_in_its_cell(neighbours, bound):
    """A cell with neighbours on two sides (no hand yaw keeps a fingertip out of them): the
    block is let go with the fingertips above their tops and drops FRICTION_DROP_GAP off each
    (0.85 mm from the corner). Aimed touching them, and held by the inner links (before
    FRICTION_RAISE), such drops landed 2.3 mm off (median of 30 corner cases), these 4.3, 1.7
    and 4.1 mm; with the double jaw towards the +y neighbour (before actions._drop_yaw), the
    third 1.2 mm off it: the block tips towards the double jaw as it falls."""
    blocks = [BlockSpec(f"n{i}", dx * W, dy * W) for i, (dx, dy) in enumerate(neighbours)]
    layout = Layout("corner", (*blocks, BlockSpec("m", -0.35, -0.15)))
    world = MujocoWorld(layout, MujocoConfig(grasp="friction"))
    before = world.block_positions()
    gaps: list[float] = []
    real = actions._release_gap

    def gap(*args, **kw):
        gaps.append(real(*args, **kw))
        return gaps[-1]

    actions_gap, actions._release_gap = actions._release_gap, gap
    try:
        for action in (Action("*grasp", ("m", layout.grippers[0], "cube")),
                       Action("*release", ("m", 0.0, 0.0, layout.block_z(), "table"))):
            status = run_action(world, action)
            assert status.status is Status.SUCCEEDED, status.reason
    finally:
        actions._release_gap = actions_gap
    assert gaps and gaps[-1] > W / 2  # a drop, not a release at RELEASE_GAP
    after = world.block_positions()
    x, y = after["m"][0], after["m"][1]
    assert math.hypot(x, y) < bound, (x, y)  # FRICTION_DROP_GAP off both: 0.85 mm
    for n in ("n0", "n1"):
        assert math.dist(after[n][:2], before[n][:2]) < 3e-4


def test_the_pads_contacts_are_stiffer_than_the_rest():
    """SceneConfig.pad_timeconst on the fingertip boxes only, weighted to win their contacts
    with blocks (PAD_SOLMIX); every other geom keeps MuJoCo's default."""
    world = MujocoWorld(Layout("one", (BlockSpec("b1", 0.1, 0.0),)),
                        MujocoConfig(scene=SceneConfig(pad_timeconst=0.012)))
    m = world.model
    pads = [g for g in range(m.ngeom) if m.body(int(m.geom_bodyid[g])).name in FINGERTIPS
            and m.geom_contype[g]]
    assert len(pads) == len(FINGERTIPS)
    for g in range(m.ngeom):
        if g in pads:
            assert m.geom_solref[g][0] == pytest.approx(0.012) and m.geom_solmix[g] == PAD_SOLMIX
        else:
            assert m.geom_solref[g][0] == pytest.approx(0.02)
