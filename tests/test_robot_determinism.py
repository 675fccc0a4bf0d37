"""Same config, two processes: identical mj_getState(mjSTATE_INTEGRATION) at every tick."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = """
import hashlib
from icarus.env import Action
from domains.blocks.layout import BlockSpec, Layout
from robot.benchmark import run_action
from robot.world import MujocoConfig, MujocoWorld

world = MujocoWorld(Layout("det", (BlockSpec("b1", 0.2, -0.1), BlockSpec("b2", 0.0, 0.0))),
                    MujocoConfig(grasp="{grasp}"))
digests = []
world.on_tick = lambda t, state, ctrl: digests.append(
    hashlib.sha256(state.tobytes() + ctrl.tobytes()).hexdigest()[:16])
status = run_action(world, Action("*grasp", ("b1", "g-right", "cube")))
print(status.status.value, len(digests))
print(" ".join(digests))
"""


def _run(grasp: str = "weld") -> list[str]:
    out = subprocess.run([sys.executable, "-c", SCRIPT.replace("{grasp}", grasp)], cwd=ROOT,
                         capture_output=True,
                         text=True, check=True, timeout=300)
    return out.stdout.splitlines()


@pytest.mark.slow
@pytest.mark.parametrize("grasp", ["weld", "friction"])
def test_two_processes_give_identical_states(grasp):
    """A short grasp episode run twice in fresh processes gives the same state every tick
    (the friction grasp: robot collisions and finger contacts included)."""
    first, second = _run(grasp), _run(grasp)
    assert first[0].startswith("succeeded") and int(first[0].split()[1]) > 100
    assert first == second


def test_restore_state_round_trip():
    """restore_state(state) puts the integration state back exactly."""
    from domains.blocks.layout import BlockSpec, Layout
    from robot.world import MujocoWorld

    world = MujocoWorld(Layout("rs", (BlockSpec("b1", 0.0, 0.0),)))
    saved = world.state()
    for _ in range(3):
        world.advance()
    assert world.sim_time > 0.2
    world.restore_state(saved)
    assert (world.state() == saved).all() and world.sim_time == 0.0
