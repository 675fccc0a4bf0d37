"""The lean control loop: what it keeps between ticks gives what recomputing would."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robot.control import span
from robot.ik import READY, ArmIK, IKConfig, down_pose, yaw_rotation
from robot.joints import base_se3, pin_model


@pytest.fixture(scope="module")
def full():
    return pin_model()


def test_span_is_a_slice_only_for_a_run():
    data = np.arange(20.0) * 3
    for idx in ([3, 4, 5, 6], [7], [0, 1, 2], [2, 4, 5], [5, 4, 3], [1, 1, 2]):
        s = span(idx)
        assert isinstance(s, slice) == (idx in ([3, 4, 5, 6], [7], [0, 1, 2]))
        assert np.array_equal(data[s], data[idx])


def test_grasp_pose_kept_for_the_last_q_only(full):
    """The grasp pose is kept for the last configuration: another q, or the same array
    changed in place, is computed again (equal to full forward kinematics)."""
    ik = ArmIK(full)
    data = ik.model.createData()
    rng = np.random.default_rng(3)
    q = ik.ready.copy()
    for _ in range(20):
        base = tuple(rng.uniform(-0.5, 0.5, 3))
        pin.framesForwardKinematics(ik.model, data, q)
        want = base_se3(*base) * data.oMf[ik.frame_id]
        assert ik.grasp_pose(q, base).isApprox(want, 1e-12)
        assert ik.grasp_pose(q, base).isApprox(want, 1e-12)  # kept
        q += rng.uniform(-0.1, 0.1, q.size)  # in place: the kept pose no longer applies


def test_base_inverse_follows_the_base(full):
    """The step for one base after a step for another equals a fresh solver's step."""
    ik, fresh = ArmIK(full), ArmIK(full)
    t = down_pose(*(np.array(READY) + 0.05), 0.3)
    for base in ((0.0, 0.0, 0.0), (0.1, -0.2, 0.4), (0.1, -0.2, 0.4), (0.0, 0.0, 0.0)):
        a = ik.advance(ik.ready, base, t, 0.02)
        b = ArmIK.advance(fresh, fresh.ready, base, t, 0.02)
        fresh._base = (None, None)
        assert np.array_equal(a, b)


def test_yaw_rotation_is_shared_read_only():
    r = yaw_rotation(0.7)
    assert r is yaw_rotation(0.7) and not r.flags.writeable
    assert np.array_equal(r, pin.utils.rpyToMatrix(0.0, 0.0, 0.7))
    assert np.array_equal(down_pose(0.1, 0.2, 0.3, 0.7).rotation, r)


def _residual_after(ik: ArmIK, solves: int, dt: float) -> float:
    """Position error [m] left after ``solves`` solves of ``dt`` toward a near target."""
    target = down_pose(*(np.array(READY) + [0.004, -0.002, 0.003]), -np.pi / 2)
    q = ik.ready
    for _ in range(solves):
        q = ik.advance(q, (0.0, 0.0, 0.0), target, dt)
    reached = ik.grasp_pose(q, (0.0, 0.0, 0.0)).translation
    return float(np.linalg.norm(reached - target.translation))


@pytest.mark.parametrize("every", [2, 3])
def test_one_solve_of_every_ticks_corrects_as_much_as_every_solves(full, every):
    """sim.ik.every=k: one solve over k ticks corrects about what k solves of one tick do
    (the gain is 1 - (1 - gain)^k), where the uncompensated gain left ~k times the error."""
    dt = 0.02
    per_tick = _residual_after(ArmIK(full, IKConfig()), every, dt)
    k_ticks = _residual_after(ArmIK(full, IKConfig(every=every)), 1, every * dt)
    start = _residual_after(ArmIK(full, IKConfig()), 0, dt)
    assert per_tick < 0.5 * start
    assert k_ticks == pytest.approx(per_tick, rel=0.15)
    assert ArmIK(full, IKConfig(every=every)).frame_gain == pytest.approx(
        1 - (1 - IKConfig().frame_gain) ** every)
    assert ArmIK(full, IKConfig()).frame_gain == IKConfig().frame_gain
