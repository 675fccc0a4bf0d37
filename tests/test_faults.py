"""Faults injected during a run (domains/blocks/faults.py) and how every run ends (issue 7).

Kinematic runs unless marked: a pushed block is repaired, a slipped grasp is retried, noisy
perception still builds the letter, unreachable blocks and spots are avoided, and each end
(success, failure with its reason, a limit) comes from a real run.
"""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import pytest

from domains.blocks.faults import FaultConfig, FaultyWorld
from domains.blocks.layout import from_mapping
from domains.blocks.world import KinematicWorld
from experiments import mcapio
from experiments.faults_table import UNREACHABLE_BLOCK, UNREACHABLE_SPOT, layout_overrides, run_one
from tests.exp_helpers import run_cli

SMALL_REACH = "<small reach>"
BASE_MOVES = {"extended": 3, "optimal": 3, "original": 9}  # partial_L without faults
SOLVERS = {"extended": ["solver=extended"], "optimal": ["solver=optimal"],
           "original": ["solver=original", "solver.grounding=name"]}


def kin(tmp: Path, *over: str, **kw) -> dict:
    ov = list(over)
    if not any(o.startswith("layout=") for o in ov):
        ov.append("layout=partial_L")
    return run_one(["sim=kinematic", *ov], tmp / "run", **kw)


def sha(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def events(summary_dir: Path, kind: str) -> list[dict]:
    rec = mcapio.read(summary_dir / "run.mcap")
    return [m.json()["event"] for m in rec.topic("/icarus/events")
            if m.json()["event"]["kind"] == kind]


# -- push --------------------------------------------------------------------------------------
@pytest.mark.parametrize("solver", sorted(SOLVERS))
def test_push_after_move_is_repaired(tmp_path, solver):
    """After move 1 a block of the structure is pushed 3-6 cm; the agent rebuilds the
    broken relation and completes the T with exactly one extra move."""
    s = kin(tmp_path, *SOLVERS[solver], "faults=push", "faults.move=1")
    (f,) = s["faults_injected"]
    assert f["kind"] == "push" and f["after_move"] == 1 and 0.03 <= f["distance"] <= 0.06
    assert s["success"] and s["end"] == "success" and s["end_cause"] == "goal-achieved"
    assert s["moves"] == BASE_MOVES[solver] + 1


def test_push_at_cycle_moves_an_anchor_and_is_recorded(tmp_path):
    """A push before cycle 4 (mid-task) moves a block of the L: repaired, the push is an
    event of cycle 4 in run.mcap and in summary.json, and the letter is completed."""
    s = kin(tmp_path, "faults=push", "faults.at_cycle=4", record=True)
    (f,) = s["faults_injected"]
    assert f["cycle"] == 4 and f["block"] in {"b1", "b2", "b3", "b4", "b5", "b6", "b7"}
    assert s["success"] and s["moves"] > BASE_MOVES["extended"]
    (ev,) = events(tmp_path / "run", "fault")
    assert ev == {**f, "kind": "fault", "fault": "push"}
    rec = mcapio.read(tmp_path / "run" / "run.mcap")
    cyc = [m.json() for m in rec.topic("/icarus/cycle")]
    assert [c["cycle"] for c in cyc if any(e["kind"] == "fault" for e in c["events"])] == [4]
    assert json.loads(rec.metadata["icarus.result"]["faults_injected"]) == [f]
    assert rec.metadata["icarus.result"]["end"] == '"success"'


def test_push_of_a_named_block_to_a_free_spot():
    """``block`` picks the pushed block; the new spot is on the table, clear of the others,
    offset_min..offset_max away; the world's own state is what changes."""
    layout = from_mapping({"name": "two", "blocks": [{"name": "a", "x": 0.0, "y": 0.0},
                                                      {"name": "b", "x": 0.05, "y": 0.0}]})
    w = FaultyWorld(KinematicWorld(layout), FaultConfig("push", seed=3, at_cycle=2, block="b"))
    w.advance()
    (f,) = w.injected
    x, y, _ = w.world.block_positions()["b"]
    assert f["block"] == "b" and [round(x, 4), round(y, 4)] == f["to"]
    assert 0.03 <= ((x - 0.05) ** 2 + y**2) ** 0.5 <= 0.06
    assert abs(x) >= 0.052 or abs(y) >= 0.052


# -- slip --------------------------------------------------------------------------------------
@pytest.mark.parametrize("solver", sorted(SOLVERS))
def test_slip_is_retried(tmp_path, solver):
    """The block of move 1 slips at the start of its carry: the *release fails with the
    reason, the block lies near where it was picked up, the agent re-grasps it and the
    letter is completed with no extra move (2 extra cycles: re-grasp and release)."""
    base = kin(tmp_path / "base", *SOLVERS[solver])
    s = kin(tmp_path, *SOLVERS[solver], "faults=slip", "faults.move=1", record=True)
    (f,) = s["faults_injected"]
    assert f["kind"] == "slip" and f["move"] == 1
    assert ((f["to"][0] - f["from"][0]) ** 2 + (f["to"][1] - f["from"][1]) ** 2) ** 0.5 <= 0.02
    (fail,) = events(tmp_path / "run", "action-failed")
    assert fail["action"].startswith(f"(*release {f['block']} ")
    assert fail["reason"] == f"*release: {f['block']} slipped from the gripper during the carry"
    assert s["success"] and s["moves"] == BASE_MOVES[solver] == base["moves"]
    assert s["cycles"] == base["cycles"] + 2


def test_slip_every_time_ends_at_the_retry_limit(tmp_path):
    """A grasp that slips on every carry: after the second failure the solver gives up its
    binding set for another (b5's spot -> another block), and three failures of one action end
    the run, naming the retry limit, the action and the last reason."""
    s = kin(tmp_path, "faults=slip", "faults.times=100")
    assert not s["success"] and s["end"] == "failure" and s["end_cause"] == "action-retry-limit"
    m = re.fullmatch(r"action failed past its retry limit \(3 attempts\): \(\*release (b\d+) "
                     r"[-\d. ]+ placetype-table\): \*release: (b\d+) slipped from the gripper "
                     r"during the carry", s["failure_reason"])
    assert m and m.group(1) == m.group(2)
    blocks = {f["block"] for f in s["faults_injected"]}
    assert "b5" in blocks and len(blocks) >= 2  # backtracked to another block
    assert len(s["faults_injected"]) >= 4 and s["moves"] == 0


# -- noise -------------------------------------------------------------------------------------
@pytest.mark.parametrize("solver", sorted(SOLVERS))
def test_noise_1mm_still_completes(tmp_path, solver):
    """1 mm Gaussian noise on perceived x, y: the T is still recognised and completed in the
    fault-free number of moves."""
    s = kin(tmp_path, *SOLVERS[solver], "faults=noise", "faults.noise_std=0.001")
    assert s["success"] and s["moves"] == BASE_MOVES[solver]
    assert s["faults_injected"][0]["kind"] == "noise"


def test_noise_changes_percepts_not_the_world():
    """Perceived positions carry seeded noise of about noise_std; the world's state does not;
    the same seed and cycle give the same noise, the next cycle fresh noise."""
    layout = from_mapping({"name": "g", "generator": {"kind": "scattered", "count": 7}})
    cfg = FaultConfig("noise", seed=5, noise_std=0.002)
    w, w2 = FaultyWorld(KinematicWorld(layout), cfg), FaultyWorld(KinematicWorld(layout), cfg)
    true = w.world.block_positions()
    p1 = [p for p in w.percepts() if p.type == "block"]
    assert p1 == [p for p in w.percepts() if p.type == "block"] == [
        p for p in w2.percepts() if p.type == "block"]
    d = [p.get("x") - true[p.name][0] for p in p1] + [p.get("y") - true[p.name][1] for p in p1]
    assert all(abs(v) < 0.01 for v in d) and any(abs(v) > 1e-4 for v in d)
    assert all(p.get("z") == round(true[p.name][2], 6) for p in p1)  # noise_z off
    assert w.world.block_positions() == true
    w.advance()
    assert [p for p in w.percepts() if p.type == "block"] != p1


# -- unreachable -------------------------------------------------------------------------------
@pytest.mark.parametrize("solver", sorted(SOLVERS))
def test_unreachable_block_is_not_chosen(tmp_path, solver):
    """b7 lies out of reach (on the table): the solvers (and the up-front grounding) take
    b8 instead, in the fault-free number of moves, and b7 never moves."""
    s = kin(tmp_path, *layout_overrides(UNREACHABLE_BLOCK, tmp_path), *SOLVERS[solver],
            record=True)
    assert s["success"] and s["moves"] == BASE_MOVES[solver]
    assert not events(tmp_path / "run", "action-failed")
    rec = mcapio.read(tmp_path / "run" / "run.mcap")
    last = rec.topic("/icarus/cycle")[-1].json()["percepts"]
    b7 = next(a for t, n, a in last if n == "b7")
    assert (b7["x"], b7["y"]) == (0.35, 0.15)


@pytest.mark.parametrize("solver", sorted(SOLVERS))
def test_unreachable_spot_gets_another_placement(tmp_path, solver):
    """The cell where the cheapest T would put a block is out of reach: the solvers choose
    another placement (extended, optimal: 5 moves instead of 3), every block ends in reach,
    and no action fails."""
    s = kin(tmp_path, *layout_overrides(UNREACHABLE_SPOT, tmp_path), *SOLVERS[solver],
            record=True)
    assert s["success"] and not events(tmp_path / "run", "action-failed")
    assert s["moves"] == {"extended": 5, "optimal": 5, "original": 9}[solver]
    last = mcapio.read(tmp_path / "run" / "run.mcap").topic("/icarus/cycle")[-1].json()
    assert all(a["x"] <= 0.03 + 1e-9 for t, n, a in last["percepts"] if t == "block")


# -- every end ---------------------------------------------------------------------------------
@pytest.mark.parametrize("over, end, cause, text", [
    ([], "success", "goal-achieved", None),
    (["solver=original"], "failure", "unsatisfiable-goal",
     "goal unsatisfiable: the original problem solver treats the goal's variables"),
    ([SMALL_REACH], "failure", "unsatisfiable-goal",
     "no binding set is consistent with the goal and the state"),
    ([SMALL_REACH, "solver=optimal"], "failure", "unsatisfiable-goal",
     "no feasible placement of the letter on the table"),
    (["solver=original", "solver.grounding=name", "solver.depth_limit=1"], "failure",
     "no-applicable-skill", "failed: every remaining subgoal failed"),
    (["knowledge.files=[blocks.lisp,letters.lisp]", "solver.depth_limit=1"], "limit",
     "depth-limit", "depth limit 1 reached"),
    (["max_cycles=3"], "limit", "max-cycles", "max_cycles (3) reached before the goal held"),
], ids=["success", "unsatisfiable", "no-binding", "no-placement", "no-skill", "depth",
        "max-cycles"])
def test_every_run_ends_with_a_reason(tmp_path, over, end, cause, text):
    """Each kind of end, from a real run: ``end``, ``end_cause`` and the reason text (a
    T does not fit in a reach band 0.1 m deep: unsatisfiable)."""
    if SMALL_REACH in over:
        small = {**UNREACHABLE_SPOT, "name": "small_reach",
                 "reach": {"xmin": -0.6, "xmax": 0.6, "ymin": -0.05, "ymax": 0.05}}
        over = [o for o in over if o != SMALL_REACH] + layout_overrides(small, tmp_path)
    s = kin(tmp_path, *over)
    assert s["complete"] and (s["end"], s["end_cause"]) == (end, cause)
    assert s["success"] == (end == "success")
    if text is None:
        assert s["failure_reason"] is None
    else:
        assert text in s["failure_reason"]


def test_same_fault_config_same_bytes(tmp_path):
    """Faults are seeded: the same config gives byte-identical run.mcap files, another
    fault seed a different push."""
    over = ["faults=push", "faults.at_cycle=4"]
    a = kin(tmp_path / "a", *over, record=True)
    b = kin(tmp_path / "b", *over, record=True)
    c = kin(tmp_path / "c", *over, "faults.seed=7")
    assert sha(tmp_path / "a" / "run" / "run.mcap") == sha(tmp_path / "b" / "run" / "run.mcap")
    assert a["faults_injected"] == b["faults_injected"]
    assert c["faults_injected"] != a["faults_injected"]


def test_bad_fault_config_is_one_error_line(tmp_path):
    """A bad fault setting: one error line naming the setting, exit 1, no traceback."""
    r = run_cli("experiments/run.py", "sim=kinematic", "faults=slip", "faults.times=0",
                f"output_root={tmp_path}")
    assert r.returncode == 1 and "Traceback" not in r.stdout + r.stderr
    assert "error: faults: move and times must be >= 1" in r.stdout + r.stderr
    with pytest.raises(ValueError, match="unknown fault kind 'wobble'"):
        FaultConfig("wobble")
    with pytest.raises(ValueError, match="at_cycle must be 0 .off. or >= 2"):
        FaultConfig("push", at_cycle=1)
    r = run_cli("experiments/run.py", "sim=kinematic", "faults=push", "faults.block=b99",
                f"output_root={tmp_path}")
    assert r.returncode == 1 and "Traceback" not in r.stdout + r.stderr
    assert "error: faults.block: no block named 'b99' in layout 'partial_L'" in r.stderr
    assert not any(tmp_path.iterdir())  # nothing recorded


# -- MuJoCo ------------------------------------------------------------------------------------
def mujoco(tmp: Path, *over: str) -> tuple[dict, Path]:
    out = tmp / "run"
    s = run_one(["sim=mujoco", "layout=partial_L", *over], out, record=True)
    return s, out


@pytest.mark.parametrize("grasp, moves", [("weld", (4,)), ("friction", (4, 5, 6))])
def test_mujoco_push_is_repaired(tmp_path, grasp, moves):
    """MuJoCo: after move 1 the block just placed (b5) is pushed 3-6 cm (free joint set, at
    rest); the agent puts it back: with the weld, the T in 4 moves instead of 3. Pushed 4 mm
    off b3's face and beside b2 and b4, b5 has no hand yaw or shift that keeps the friction
    grasp's fingertips off its neighbours (they stall on b2's top), so the agent builds the T
    with other blocks: built, in at most 6 moves (6, as measured)."""
    s, _ = mujoco(tmp_path, "faults=push", "faults.move=1", "faults.block=b5",
                  f"sim.grasp={grasp}")
    (f,) = s["faults_injected"]
    assert f["block"] == "b5" and 0.03 <= f["distance"] <= 0.06
    assert s["success"] and s["moves"] in moves and s["end_cause"] == "goal-achieved"


def test_mujoco_slip_is_retried(tmp_path):
    """MuJoCo: the grasp lets go after the lift (the jaws spring open; with sim.grasp=weld,
    the weld also goes), the block falls to the table, the
    *release fails with the reason, the agent re-grasps it and completes the T in 3 moves;
    a second run gives the same run.mcap bytes."""
    s, out = mujoco(tmp_path, "faults=slip", "faults.move=1")
    (f,) = s["faults_injected"]
    assert f["kind"] == "slip" and f["from"][2] > 0.85  # lifted when it slipped
    (fail,) = events(out, "action-failed")
    assert fail["reason"] == f"*release: {f['block']} slipped from the gripper during the carry"
    assert s["success"] and s["moves"] == 3 and s["end_cause"] == "goal-achieved"
    _, again = mujoco(tmp_path / "again", "faults=slip", "faults.move=1")
    assert sha(out / "run.mcap") == sha(again / "run.mcap")  # seeded, deterministic physics


def test_mujoco_noise_1mm_completes_in_three_moves(tmp_path):
    """MuJoCo with 1 mm noise on perceived block positions: a put-down target computed a
    millimetre into a neighbour comes to rest against it; the T in 3 moves, no failed action."""
    s, out = mujoco(tmp_path, "faults=noise", "faults.noise_std=0.001")
    assert s["success"] and s["moves"] == 3 and s["end_cause"] == "goal-achieved"
    assert not events(out, "action-failed")


# -- faults on other layouts and letters --------------------------------------------------
def _letter_run(letter, seed, fault: FaultConfig, variant):
    from domains.blocks import DOMAIN as BLOCKS
    from domains.blocks.layout import from_mapping
    from icarus.agent import Agent, AgentConfig, SolverConfig
    from icarus.knowledge import parse_goal
    from icarus.runner import run_episode
    from tests.core_helpers import LETTERS, knowledge, letter_goal

    lay = from_mapping({"name": "r", "generator": {
        "kind": "random", "count": LETTERS[letter] + seed % 4, "seed": seed}}, "r")
    agent = Agent(knowledge(), parse_goal(letter_goal(letter)),
                  AgentConfig(SolverConfig(variant, "none", seed)), BLOCKS)
    list(run_episode(agent, FaultyWorld(KinematicWorld(lay), fault), 600))
    return agent


@pytest.mark.parametrize("variant", ["extended", "optimal"])
@pytest.mark.parametrize("letter,seed", [("t", 3), ("i", 3), ("e", 4), ("h", 4), ("u", 3),
                                         ("u", 4)])
def test_noise_on_random_layouts_and_letters(letter, seed, variant):
    """1 mm noise where a put-down spot next to the letter is a few mm narrower than a block:
    the release fails, the failed action stays banned while only noise changes, and after a
    second failure the solver backtracks to another binding set; the letter is completed."""
    agent = _letter_run(letter, seed, FaultConfig("noise", seed=seed, noise_std=0.001), variant)
    assert agent.success, agent.failure_reason


@pytest.mark.parametrize("variant", ["extended", "optimal"])
@pytest.mark.parametrize("letter,seed,move", [("t", 1, 2), ("u", 2, 3), ("e", 0, 1), ("f", 5, 3)])
def test_push_on_random_layouts_and_letters(letter, seed, move, variant):
    agent = _letter_run(letter, seed, FaultConfig("push", seed=seed, move=move), variant)
    assert agent.success, agent.failure_reason
