"""``python -m experiments.letters``: letters from scattered and random layouts, the grasp and
collision options, physics time and contacts per step, the summary row and the exit status."""

from __future__ import annotations

import dataclasses

import pytest

from experiments import letters
from experiments.letter_episode import Episode

EP = Episode("t", "scattered", "mujoco", True, "", 6, 150, 6, 75.0, 5.0, 1.0, 2.0, 1.0, 1.0,
             ("b1",), 0.0005, 0.0002, (), (), "weld", 37500, 25.0, 40)


def test_jobs_cover_every_letter_and_layout():
    jobs = letters.jobs_of(["t", "i"], True, 3, letters.mujoco_config())
    assert [(j[0], j[1], j[3]) for j in jobs] == [
        (x, k, s) for x in ("t", "i") for k, s in
        (("scattered", 0), ("random", 0), ("random", 1), ("random", 2))]
    assert {j[2] for j in jobs if j[0] == "t"} == {7} and {j[2] for j in jobs if j[0] == "i"} == {5}
    assert len(letters.jobs_of(["t"], False, 2, letters.mujoco_config())) == 2


def test_random_layouts_are_seeded():
    a, b = letters.random_layout(7, 3), letters.random_layout(7, 3)
    assert a == b and a.name == "random3" and len(a.blocks) == 7
    assert a.blocks != letters.random_layout(7, 4).blocks


def test_setups():
    assert letters.setup_label("kinematic") == "kinematic"
    assert letters.setup_label("mujoco", letters.mujoco_config()) == "friction"  # default
    assert letters.setup_label("mujoco", letters.mujoco_config("weld")) == "weld+collisions"
    assert letters.setup_label("mujoco", letters.mujoco_config("weld", False)) == "weld"
    friction = letters.mujoco_config("friction")
    assert letters.setup_label("mujoco", friction) == "friction"
    assert friction.scene_config().collisions
    assert [letters.setup_label("mujoco", letters.mujoco_config(*s))
            for s in letters.SETUPS] == ["weld", "weld+collisions", "friction",
                                         "weld+collisions, no sleep", "friction, no sleep"]


def test_table_and_summary_figures():
    unbuilt = dataclasses.replace(EP, layout="random0", success=False, failure_reason="stuck",
                                  binding=(), placement_error=float("inf"), moves=9,
                                  contacts_max=50, steps=12500, contacts_mean=31.0)
    kin = {("t", "scattered"): 6, ("t", "random0"): 6}
    text = letters.table([EP, unbuilt], kin)
    assert "   53.3  25.0   40" in text.splitlines()[2]  # 2 s / 37500 steps, contacts
    assert "not built: stuck" in text
    line = letters.summary([EP, unbuilt], kin)
    assert "1 ok, 1 with the kinematic moves; moves 15 / 12" in line
    assert "worst error 0.50 mm (of 1 built)" in line and "max 50" in line
    assert "contacts/tick 26.5" in line  # weighted by steps: (25 * 3 + 31) / 4


@pytest.mark.parametrize("mujoco_moves,status", [(6, 0), (7, 1)])
def test_exit_status_is_the_move_counts(monkeypatch, capsys, mujoco_moves, status):
    monkeypatch.setattr(letters, "_job", lambda job: (6, dataclasses.replace(
        EP, letter=job[0], layout=job[1], moves=mujoco_moves)))
    assert letters.cli(["t", "--no-scattered", "--random", "1"]) == status
    out = capsys.readouterr()
    assert "[1/1] t      random" in out.err and out.out.startswith("setup: weld")
    assert ("FAILED: t/random" in out.out) == bool(status)


def test_usage_errors(capsys):
    for argv in (["--jobs", "0"], ["--random", "-1"], ["--grasp", "glue"], ["zz"]):
        with pytest.raises(SystemExit) as e:
            letters.cli(argv)
        assert e.value.code == 2
    assert "error:" in capsys.readouterr().err


@pytest.mark.slow
def test_a_mujoco_episode_counts_steps_and_contacts():
    """A short MuJoCo episode (cut off by the cycle limit): its physics steps, their time by
    MuJoCo's step timer and the contacts at every tick: without sleeping, those of every block
    on the table; with it (the default), the resting blocks' are not computed, only those of
    the block the hand is taking."""
    e = letters.run("i", letters.scattered(5), "mujoco", max_cycles=4,
                    mujoco_config=letters.mujoco_config("weld", True, sleep=False))
    dt = letters.mujoco_config().timestep
    assert e.setup == "weld+collisions, no sleep" and e.steps == round(e.sim_time / dt)
    assert 0 < e.physics_per_step < e.wall / e.steps
    assert e.contacts_max >= e.contacts_mean >= 5 * 4  # five cubes flat on the table
    asleep = letters.run("i", letters.scattered(5), "mujoco", max_cycles=4,
                         mujoco_config=letters.mujoco_config("weld", True))
    assert asleep.setup == "weld+collisions" and asleep.steps == e.steps
    assert 0 < asleep.contacts_mean <= 2 * 4  # at most the grasped cube and a neighbour
