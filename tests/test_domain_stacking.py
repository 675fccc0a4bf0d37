"""The blocks-stacking domain (domains/stacking): its world, and real episodes in it: the
Sussman anomaly, a negated goal, learning and the rerun with the learned skills."""

import pytest

from domains.stacking import KNOWLEDGE, StackingWorld, parse_stacks
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.env import Action, Environment, Status
from icarus.errors import ActionError
from icarus.knowledge import load_knowledge, parse_goal
from icarus.parser import parse_knowledge
from icarus.runner import run_episode
from icarus.terms import Literal

SUSSMAN = "a c; b"  # c on a; a and b on the table
VARIANTS = ("extended", "original", "optimal")


def goal(text: str) -> Literal:
    if text.startswith("(not "):
        g = parse_goal(text[5:-1])
        return Literal(g.pred, g.args, True)
    return parse_goal(text)


def run(stacks, goals, variant="extended", learned="", max_cycles=100):
    k = load_knowledge([KNOWLEDGE])
    if learned:
        k = k.merge(parse_knowledge(learned, "learned"))
    g = [goal(x) for x in goals]
    agent = Agent(k, g if len(g) > 1 else g[0], AgentConfig(SolverConfig(variant)))
    world = StackingWorld(stacks)
    recs = list(run_episode(agent, world, max_cycles))
    return agent, world, recs


# -- the world ----------------------------------------------------------------------------


def test_world_percepts_actions_and_failures():
    w = StackingWorld(SUSSMAN)
    assert isinstance(w, Environment)
    assert [p.to_sexpr() for p in w.percepts()] == [
        "(block a on table1)", "(block b on table1)", "(block c on a)", "(table table1)",
        "(hand hand1 status empty)"]
    w.start(Action("*pickup", ("a",)))
    assert w.status().status is Status.FAILED and "not clear" in w.status().reason
    w.start(Action("*unstack", ("c", "b")))
    assert w.status().status is Status.FAILED and "not on 'b'" in w.status().reason
    w.start(Action("*unstack", ("c", "a")))
    assert w.status().status is Status.SUCCEEDED
    assert ("status", "c") in w.percepts()[-1].attrs
    w.start(Action("*stack", ("c", "c")))
    assert w.status().status is Status.FAILED
    w.start(Action("*stack", ("c",)))
    assert w.status().status is Status.FAILED and "takes 2" in w.status().reason
    w.start(Action("*stack", ("c", "b")))
    assert w.towers() == [["a"], ["b", "c"]] and w.moves == 2
    with pytest.raises(ActionError):
        w.start(Action("*fly", ("a",)))
    w.advance()
    assert w.sim_time == 1.0


@pytest.mark.parametrize("bad, expected", [
    ("", "at least one block"), ("a a", "appears twice"), ("A", "lower-case"),
    ("table1", "not table1"), (" ; ".join(f"b{i}" for i in range(65)), "at most 64"),
    (3, "expected a string"),
])
def test_world_refuses_bad_stacks(bad, expected):
    with pytest.raises(ValueError) as e:
        parse_stacks(bad)
    assert expected in str(e.value)


# -- episodes -----------------------------------------------------------------------------


@pytest.mark.parametrize("variant", VARIANTS)
def test_sussman_anomaly_is_solved_and_each_goal_reported(variant):
    """((on a b) (on b c)) from c on a: solved (a goal undone by the other is worked on
    again); goal_status carries each goal with whether it holds at the end."""
    agent, world, recs = run(SUSSMAN, ["(on a b)", "(on b c)"], variant)
    assert agent.success, agent.failure_reason
    assert world.towers() == [["c", "b", "a"]]
    assert agent.goal_status == (("(on a b)", True), ("(on b c)", True))
    assert recs[0].impasse == "((on a b) (on b c))"
    assert recs[0].goal_stack[0] == "((on a b) (on b c))"
    assert agent.problem_solving_cycles > 0 and agent.learned_skills


@pytest.mark.parametrize("variant", VARIANTS)
def test_sussman_rerun_with_learned_skills_needs_no_problem_solving(variant):
    first, w1, _ = run(SUSSMAN, ["(on a b)", "(on b c)"], variant)
    again, w2, recs = run(SUSSMAN, ["(on a b)", "(on b c)"], variant,
                          learned=first.learned_skills_text())
    assert again.success and w2.towers() == [["c", "b", "a"]]
    assert first.problem_solving_cycles > 0
    assert again.problem_solving_cycles == 0 and not any(r.problem_solving for r in recs)
    assert w2.moves <= w1.moves


def test_goal_status_reports_an_unachieved_goal():
    """A goal that cannot be achieved (a block on itself is no block) ends the run with
    every goal's status: the achievable one holds, the other not."""
    agent, _, _ = run("a; b", ["(on a b)", "(on-table b hand1)"])
    assert agent.success is False
    assert dict(agent.goal_status) == {"(on a b)": True, "(on-table b hand1)": False}
    assert "(on-table b hand1)" in agent.failure_reason


def test_sussman_as_one_concept_goal():
    """(tower a b c): decomposed into (on a b) and (on b c); the subgoal that needs the
    built (on a b) taken apart is retried without keeping its objects in place."""
    agent, world, recs = run(SUSSMAN, ["(tower a b c)"])
    assert agent.success, agent.failure_reason
    assert world.towers() == [["c", "b", "a"]]
    assert any(e.get("next", "").startswith("the same bindings")
               for r in recs for e in r.to_json()["events"] if e["kind"] == "backtrack")


@pytest.mark.parametrize("variant", VARIANTS)
def test_negated_goal_clears_a_block(variant):
    """(not (on ?any a)) under c under d: achieved through (clear a), whose definition
    excludes it; the skill for (clear a) holds at its start but its subgoal (holding c)
    has no path, and is descended into. Rerun with the learned skills: no problem solving."""
    agent, world, recs = run("a c d; b", ["(not (on ?any a))"], variant)
    assert agent.success, agent.failure_reason
    assert ["a"] in world.towers() and world.moves == 3
    assert agent.goal_status == (("(not (on ?any a))", True),)
    kinds = [e for r in recs for e in r.to_json()["events"]]
    assert {"kind": "exclude", "goal": "(not (on ?any a))", "by": "(clear a)"} in kinds
    assert any(e["kind"] == "skill-chain" and "subgoal" in e for e in kinds)
    again, w2, _ = run("a c d; b", ["(not (on ?any a))"], variant,
                       learned=agent.learned_skills_text())
    assert again.success and again.problem_solving_cycles == 0 and w2.moves == 3


def test_tower_from_the_table_learns_a_skill_that_reruns_without_problem_solving():
    """Concept chaining on (tower a b c) with all three on the table: the learned tower
    skill (its subgoals in the order that worked) builds it with no problem solving."""
    first, _, _ = run("a; b; c", ["(tower a b c)"])
    assert first.success and first.problem_solving_cycles > 0
    tower = [s for s in first.learned_skills if s.head.pred == "tower"]
    assert tower and [g.args for g in tower[0].subgoals][0] == tower[0].head.args[1:]
    again, w2, _ = run("a; b; c", ["(tower a b c)"], learned=first.learned_skills_text())
    assert again.success and again.problem_solving_cycles == 0
    assert w2.towers() == [["c", "b", "a"]] and w2.moves == 4
