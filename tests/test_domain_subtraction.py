"""Multi-column subtraction (domains/subtraction): the sheet, real episodes on several
problems (the answer written is top - bottom), borrowing by problem solving when the borrow
skills are removed, learning, and runs through ``experiments/run.py domain=subtraction``."""

import dataclasses
import json

import pytest

from domains.subtraction import BORROW, KNOWLEDGE, SubtractionWorld, parse_number
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.env import Action, Environment, Status
from icarus.errors import ActionError
from icarus.knowledge import load_knowledge
from icarus.parser import parse_knowledge
from icarus.runner import run_episode
from tests.exp_helpers import run_cli

PROBLEMS = [  # (top, bottom): no borrow, one borrow, across zeros, multi-digit, ...
    (58, 23), (52, 17), (1000, 1), (90001, 12345), (302, 7), (210, 19), (7, 7), (0, 0),
    (123456789, 98765432),
]


def run(top, bottom, files=(KNOWLEDGE, BORROW), learned="", variant="extended",
        knowledge=None):
    k = knowledge or load_knowledge(list(files))
    if learned:
        k = k.merge(parse_knowledge(learned, "learned"))
    agent = Agent(k, None, AgentConfig(SolverConfig(variant)))  # create-goals: (all-processed)
    world = SubtractionWorld(top, bottom)
    recs = list(run_episode(agent, world, 300))
    return agent, world, recs


# -- the sheet ----------------------------------------------------------------------------


def test_sheet_percepts_actions_and_failures():
    w = SubtractionWorld(1000, 1)
    assert isinstance(w, Environment)
    assert [p.to_sexpr() for p in w.percepts()] == [
        "(column c3 pos 3 top 1 bottom 0 result nil crossed nil ten nil)",
        "(column c2 pos 2 top 0 bottom 0 result nil crossed nil ten nil)",
        "(column c1 pos 1 top 0 bottom 0 result nil crossed nil ten nil)",
        "(column c0 pos 0 top 0 bottom 1 result nil crossed nil ten nil)"]
    for action, why in [(("*decrement", ("c2",)), "top digit is 0"),
                        (("*add-ten", ("c2",)), "was not crossed out"),
                        (("*write", ("c9", 1)), "no column named"),
                        (("*write", ("c0", 10)), "a digit 0-9"),
                        (("*write", ("c0",)), "takes 2")]:
        w.start(Action(*action))
        assert w.status().status is Status.FAILED and why in w.status().reason
    for a in [("*decrement", ("c3",)), ("*add-ten", ("c2",)), ("*write", ("c3", 0))]:
        w.start(Action(*a))
        assert w.status().status is Status.SUCCEEDED, w.status().reason
    w.start(Action("*decrement", ("c3",)))
    assert "already written" in w.status().reason
    w.start(Action("*add-ten", ("c2",)))
    assert "already had ten" in w.status().reason
    assert w.percepts()[1].to_sexpr() == "(column c2 pos 2 top 10 bottom 0 result nil crossed nil ten t)"
    assert w.written() == "0___" and w.answer() is None and w.moves == 3
    with pytest.raises(ActionError):
        w.start(Action("*erase", ("c0",)))
    w.advance()
    assert w.sim_time == 1.0


@pytest.mark.parametrize("top, bottom, expected", [
    (-1, 0, "whole number"), ("12a", 0, "whole number"), (True, 0, "whole number"),
    (10**30, 0, "at most 30"), (5, 9, "larger than top"), (1.5, 0, "whole number"),
])
def test_sheet_refuses_bad_numbers(top, bottom, expected):
    with pytest.raises(ValueError) as e:
        SubtractionWorld(top, bottom)
    assert expected in str(e.value)
    assert parse_number(" 042 ", "top") == 42


# -- episodes -----------------------------------------------------------------------------


@pytest.mark.parametrize("top, bottom", PROBLEMS)
def test_subtraction_with_the_borrow_skills_needs_no_problem_solving(top, bottom):
    agent, world, _ = run(top, bottom)
    assert agent.success, agent.failure_reason
    assert world.answer() == top - bottom, world.written()
    assert agent.goal_status == (("(all-processed)", True),)
    assert agent.problem_solving_cycles == 0 and not agent.learned_skills


@pytest.mark.parametrize("variant", ["extended", "original", "optimal"])
@pytest.mark.parametrize("top, bottom", [(52, 17), (1000, 1), (90001, 12345), (302, 7)])
def test_without_the_borrow_skills_problem_solving_borrows_then_learning_suffices(
        top, bottom, variant):
    """No skill achieves (borrowed ?left ?right): the skill for (processed c0) holds at its
    start, its subgoal (borrowed c1 c0) has no path; the solver descends into it and
    decomposes it by its definition (across zeros: again and again, leftward). A rerun with
    the skills learned needs no problem solving."""
    first, w1, recs = run(top, bottom, [KNOWLEDGE], variant=variant)
    assert first.success, first.failure_reason
    assert w1.answer() == top - bottom, w1.written()
    events = [e for r in recs for e in r.to_json()["events"]]
    assert any(e["kind"] == "skill-chain" and e.get("subgoal", "").startswith("(borrowed")
               for e in events)
    assert any(e["kind"] == "decompose" and e["goal"].startswith("(borrowed") for e in events)
    assert first.problem_solving_cycles > 0
    assert any(s.head.pred == "borrowed" for s in first.learned_skills)
    again, w2, recs2 = run(top, bottom, [KNOWLEDGE], first.learned_skills_text(), variant)
    assert again.success and w2.answer() == top - bottom
    assert again.problem_solving_cycles == 0 and not any(r.problem_solving for r in recs2)


def test_skills_learned_on_one_problem_serve_another():
    """Borrowing across zeros learned on 1000 - 1 serves 90001 - 12345 without problem
    solving."""
    first, _, _ = run(1000, 1, [KNOWLEDGE])
    again, w, _ = run(90001, 12345, [KNOWLEDGE], first.learned_skills_text())
    assert again.success and w.answer() == 90001 - 12345
    assert again.problem_solving_cycles == 0


def _without_decrement():
    """Without the borrow skills and without the skill for (decremented ?col): borrowing
    has no path (the top digit of 52 - 17 cannot be made large enough)."""
    k = load_knowledge([KNOWLEDGE])
    k = dataclasses.replace(k, skills=tuple(s for s in k.skills if s.head.pred != "decremented"))
    return run(52, 17, knowledge=k)


LEAF = "no skill achieves (decremented c1) and no definition decomposes it"


def test_a_literal_with_no_skill_and_no_definition_fails_in_the_search():
    agent, world, recs = _without_decrement()
    assert agent.success is False and world.written() == "__"
    assert {"kind": "failed", "goal": "(decremented c1)", "reason": LEAF} in [
        e for r in recs for e in r.to_json()["events"]]


def test_the_failure_reason_names_the_literal_that_blocked_the_goal():
    agent, _, _ = _without_decrement()
    assert LEAF in agent.failure_reason


@pytest.mark.parametrize("removed, top, bottom, leaf", [
    ("added-ten", 52, 17, "(added-ten c0)"),
    ("top-positive", 302, 7, "(top-positive c1)"),
])
def test_the_failure_reason_names_the_deepest_dead_end(removed, top, bottom, leaf):
    """Another skill removed: the reason names the literal where the search went deepest
    (not the last one searched, the all-processed decomposition's negated subgoal)."""
    k = load_knowledge([KNOWLEDGE])
    k = dataclasses.replace(k, skills=tuple(s for s in k.skills if s.head.pred != removed))
    agent, _, _ = run(top, bottom, knowledge=k)
    assert agent.success is False
    assert f"no skill achieves {leaf} and no definition decomposes it" in agent.failure_reason


# -- through experiments/run.py -----------------------------------------------------------


def _summary(out, *args):
    r = run_cli("experiments/run.py", *args, f"output_root={out}")
    assert r.returncode == 0, r.stderr
    (run_dir,) = [d for d in out.iterdir() if d.is_dir()]
    assert (run_dir / "run.mcap").is_file()
    return run_dir, json.loads((run_dir / "summary.json").read_text())


def test_run_py_domain_subtraction_records_the_answer(tmp_path):
    run_dir, s = _summary(tmp_path, "domain=subtraction", "domain.top=1000", "domain.bottom=1")
    assert s["success"] and s["complete"] and s["end_cause"] == "goal-achieved"
    assert s["domain"] == "subtraction" and s["run_id"].startswith("subtraction-extended-s0-")
    assert s["world"]["answer"] == 999 and s["world"]["written"] == "0999"
    assert s["problem_solving_cycles"] == 0
    assert s["config"]["domain"] == {"name": "subtraction", "top": 1000, "bottom": 1,
                                     "knowledge": ["subtraction.lisp", "borrow.lisp"]}
    assert "layout" not in s["config"] and s["config"]["sim"] == {"kind": "symbolic"}
    r = run_cli("experiments/replay.py", str(run_dir / "run.mcap"), "--verify")
    assert r.returncode == 0 and "identical" in r.stdout, r.stdout + r.stderr


def test_run_py_subtraction_without_borrow_skills(tmp_path):
    _, s = _summary(tmp_path, "domain=subtraction", "domain.top=90001", "domain.bottom=12345",
                    "domain.knowledge=[subtraction.lisp]", "recording.rrd=false")
    assert s["success"] and s["world"]["answer"] == 77656
    assert s["problem_solving_cycles"] > 0 and s["learned_skill_count"] > 0
