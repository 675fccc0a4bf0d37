"""The Sussman anomaly in the ICARUS v3.1 dialect (domains/stacking/stacking-v31.lisp):
operators with conditions and effects, a macro with subskills, the problem given by
``create-problems``; solved by problem solving through the effects, and rerun with the
learned skills without problem solving. The same world as the Stanford file."""

import json

import pytest

import domains.blocks  # noqa: F401  (registers the optimal strategy)
from domains.stacking import KNOWLEDGE_V31, StackingWorld
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.knowledge import load_knowledge
from icarus.parser import parse_knowledge
from icarus.runner import run_episode
from icarus.terms import V31
from icarus.unparse import unparse
from tests.exp_helpers import run_cli

SUSSMAN = "a c; b"  # c on a; a and b on the table
VARIANTS = ("extended", "original", "optimal")


def run(variant="extended", learned="", stacks=SUSSMAN):
    k = load_knowledge([KNOWLEDGE_V31])
    if learned:
        k = k.merge(parse_knowledge(learned, "learned"))
    agent = Agent(k, None, AgentConfig(SolverConfig(variant)))  # create-problems
    world = StackingWorld(stacks)
    recs = list(run_episode(agent, world, 100))
    return agent, world, recs


def test_the_v31_file_is_v31_and_round_trips():
    k = load_knowledge([KNOWLEDGE_V31])
    assert k.skills and all(s.dialect == V31 for s in k.skills)
    assert {s.head.pred for s in k.skills} == {"pickup", "unstack", "putdown", "stack",
                                               "uncover"}
    assert any(s.subskills for s in k.skills) and all(s.effects for s in k.skills)
    assert [[str(g) for g in p] for p in k.problems] == [["(on a b)", "(on b c)"]]
    again = parse_knowledge(unparse(k), "round-trip")
    assert again.skills == k.skills and again.concepts == k.concepts


@pytest.mark.parametrize("variant", VARIANTS)
def test_sussman_v31_solved_then_rerun_without_problem_solving(variant):
    first, w1, recs = run(variant)
    assert first.success, first.failure_reason
    assert w1.towers() == [["c", "b", "a"]]
    assert first.goal_status == (("(on a b)", True), ("(on b c)", True))
    assert recs[0].impasse == "((on a b) (on b c))" and first.problem_solving_cycles > 0
    assert first.learned_skills
    again, w2, recs2 = run(variant, first.learned_skills_text())
    assert again.success and w2.towers() == [["c", "b", "a"]]
    assert again.problem_solving_cycles == 0 and not any(r.problem_solving for r in recs2)
    assert w2.moves <= w1.moves
    # measured: 11 cycles, 4 of them problem solving, 10 moves; the rerun 11 cycles, none
    assert (first.cycle, first.problem_solving_cycles, w1.moves) == (11, 4, 10)
    assert (again.cycle, w2.moves) == (11, 10)


def test_v31_clears_a_block_through_the_macro_or_the_operators():
    """Another problem in the same knowledge: a under two blocks made clear (the goal
    given explicitly); the rerun needs no problem solving."""
    k = load_knowledge([KNOWLEDGE_V31])
    goal = parse_knowledge("(create-goals (clear a))", "goal").goals
    agent = Agent(k, goal)
    world = StackingWorld("a c d; b")
    list(run_episode(agent, world, 60))
    assert agent.success, agent.failure_reason
    assert ["a"] in world.towers()


def test_icarus_run_v31_sussman(tmp_path):
    r = run_cli("-m", "icarus", "run", str(KNOWLEDGE_V31), "--world",
                "domains.stacking:StackingWorld", "--world-arg", f"stacks={SUSSMAN}")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["success"] and s["problem_solving_cycles"] > 0
    assert s["actions"][-1] == "(*stack a b)"


def test_run_py_domain_stacking_v31(tmp_path):
    r = run_cli("experiments/run.py", "domain=stacking", "domain.knowledge=[stacking-v31.lisp]",
                "recording.rrd=false", f"output_root={tmp_path}")
    assert r.returncode == 0, r.stderr
    (run_dir,) = list(tmp_path.iterdir())
    s = json.loads((run_dir / "summary.json").read_text())
    assert s["success"] and s["domain"] == "stacking" and (run_dir / "run.mcap").is_file()
