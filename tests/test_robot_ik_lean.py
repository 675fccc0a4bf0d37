"""The lean IK step solves pink's QP itself: the same configuration, step for step."""

from __future__ import annotations

import numpy as np
import pytest

from robot.ik import READY, ArmIK, IKConfig, IKError, down_pose
from robot.joints import pin_model


@pytest.fixture(scope="module")
def iks():
    full = pin_model()
    return ArmIK(full, IKConfig()), ArmIK(full, IKConfig(lean=False))


def test_lean_is_the_default_and_pink_the_option(iks):
    lean, old = iks
    assert lean.lean and not old.lean


def test_lean_step_equals_pink_step(iks):
    """Random configurations near the ready pose (some at a joint limit), bases and targets,
    with the velocity limit active for far targets: both paths give the same step."""
    lean, old = iks
    assert np.abs(lean.ready - old.ready).max() < 1e-9
    rng = np.random.default_rng(7)
    for _ in range(200):
        q = np.clip(lean.ready + rng.uniform(-0.6, 0.6, lean.model.nq), lean.q_min, lean.q_max)
        base = tuple(rng.uniform(-0.3, 0.3, 3))
        t = down_pose(*(np.array(READY) + rng.uniform(-0.2, 0.2, 3)), rng.uniform(-3, 3))
        dt = float(rng.choice([0.01, 0.02, 0.05]))
        (a, ea), (b, eb) = lean.step(q, base, t, dt), old.step(q, base, t, dt)
        assert np.abs(a - b).max() < 1e-8 and ea == pytest.approx(eb, abs=1e-8)


def test_lean_step_keeps_limits(iks):
    """A target far out of reach: the step stays within the velocity and joint limits."""
    lean, _ = iks
    q = lean.ready.copy()
    for _ in range(50):
        q2 = lean.advance(q, (0.0, 0.0, 0.0), down_pose(2.0, -2.0, 0.2, 0.0), 0.02)
        assert np.all(np.abs(q2 - q) <= 0.02 * lean.v_max + 1e-9)
        assert np.all(q2 <= lean.q_max + 1e-9) and np.all(q2 >= lean.q_min - 1e-9)
        q = q2


def test_infeasible_limits_raise_ik_error(iks):
    """Far outside a joint limit the bounds cross: an IKError (the world fails the action,
    as for pink's errors on the pink path)."""
    lean, _ = iks
    q = lean.ready.copy()
    q[0] = lean.q_max[0] + 1.0  # the limit pulls back more than the velocity limit allows
    with pytest.raises(IKError):
        lean.advance(q, (0.0, 0.0, 0.0), down_pose(*READY, 0.0), 0.02)


def test_lean_path_does_not_import_pink():
    """pink (qpsolvers, scipy: half a second) stays unimported unless its path is asked for."""
    import subprocess
    import sys

    code = ("import sys; from robot.world import MujocoWorld; "
            "from experiments.letters import partial_l; MujocoWorld(partial_l()); "
            "print('pink' in sys.modules, 'scipy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120, check=True).stdout.split()
    assert out == ["False", "False"]


def test_ik_every_k_ticks_follows_the_rate_between_solves():
    """sim.ik.every=3: one solve per three control ticks, over 3 dt; between solves the arm
    command goes on at that solve's rate and lands on the solved configuration."""
    from experiments.letters import partial_l
    from robot.world import MujocoConfig, MujocoWorld

    world = MujocoWorld(partial_l(), MujocoConfig(ik=IKConfig(every=3)))
    robot, dt = world.robot, world.config.control_dt
    calls = []
    real = robot.ik.advance
    robot.ik.advance = lambda q, b, t, h: calls.append(h) or real(q, b, t, h)
    target = down_pose(*(robot.hand() + [0.03, 0.0, 0.02]), -np.pi / 2)
    q0 = robot.q_cmd.copy()
    solved = real(q0, tuple(robot.base_cmd), target, 3 * dt)
    for _ in range(3):
        robot.ik_step(target, dt)
    assert calls == [pytest.approx(3 * dt)]
    assert np.abs(robot.q_cmd - solved).max() < 1e-9
    assert np.abs(robot.qd_cmd - (solved - q0) / (3 * dt)).max() < 1e-9
    robot.ik_step(target, dt)
    assert len(calls) == 2
