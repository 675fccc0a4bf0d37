"""Package delivery (domains/delivery): the world, real episodes (one package, several,
a goal with a free variable for the extended solver), actions counted, learning, and runs
through ``experiments/run.py domain=delivery``."""

import json

import pytest

from domains.delivery import KNOWLEDGE, DeliveryWorld, parse_places, parse_roads
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.env import Action, Environment, Status
from icarus.errors import ActionError
from icarus.knowledge import load_knowledge, parse_goals
from icarus.parser import parse_knowledge
from icarus.runner import run_episode
from tests.exp_helpers import run_cli

VARIANTS = ("extended", "original", "optimal")
LINE = dict(roads="a-b b-c c-d d-e b-f", trucks="t1@a t2@e", packages="p1@a p2@f p3@e")


def run(goal, world=None, learned="", variant="extended", max_cycles=200):
    k = load_knowledge([KNOWLEDGE])
    if learned:
        k = k.merge(parse_knowledge(learned, "learned"))
    agent = Agent(k, parse_goals(goal) if goal else None, AgentConfig(SolverConfig(variant)))
    w = DeliveryWorld(**(world or {}))
    recs = list(run_episode(agent, w, max_cycles))
    return agent, w, recs


def succeeded(recs) -> int:
    return sum(1 for r in recs for e in r.to_json()["events"] if e["kind"] == "action-succeeded")


# -- the world ----------------------------------------------------------------------------


def test_world_percepts_actions_and_failures():
    w = DeliveryWorld("a-b", "t1@a", "p1@a p2@b", capacity=1)
    assert isinstance(w, Environment) and w.action_names() == ("*load", "*unload", "*drive")
    assert [p.to_sexpr() for p in w.percepts()] == [
        "(location a)", "(location b)", "(road r-a-b from a to b)", "(road r-b-a from b to a)",
        "(truck t1 at a)", "(package p1 at a)", "(package p2 at b)"]
    for action, why in [(("*load", ("p2", "t1")), "not where truck t1 is"),
                        (("*unload", ("p1", "t1")), "not in truck t1"),
                        (("*drive", ("t1", "b", "a")), "not at 'b'"),
                        (("*drive", ("t1", "a", "c")), "no road"),
                        (("*load", ("p9", "t1")), "no package"),
                        (("*drive", ("t1", "a")), "takes 3")]:
        w.start(Action(*action))
        assert w.status().status is Status.FAILED and why in w.status().reason
    for a in [("*load", ("p1", "t1")), ("*drive", ("t1", "a", "b"))]:
        w.start(Action(*a))
        assert w.status().status is Status.SUCCEEDED, w.status().reason
    w.start(Action("*load", ("p2", "t1")))
    assert "full" in w.status().reason
    w.start(Action("*unload", ("p1", "t1")))
    assert w.report()["packages"] == {"p1": "b", "p2": "b"} and w.moves == 3
    with pytest.raises(ActionError):
        w.start(Action("*fly", ("t1",)))


@pytest.mark.parametrize("kwargs, expected", [
    ({"roads": ""}, "at least one road"), ({"roads": "a-a"}, "to itself"),
    ({"roads": "a-b b-a"}, "twice"), ({"roads": "a-b-c"}, "not a road"),
    ({"roads": "A-b"}, "lower-case"), ({"trucks": ""}, "at least one truck"),
    ({"trucks": "t1@zz"}, "no road reaches"), ({"packages": "p1@nowhere"}, "no location"),
    ({"trucks": "t1@loc1 t1@loc2"}, "twice"), ({"packages": "loc1@loc2"}, "two objects"),
    ({"packages": "p1"}, "NAME@PLACE"), ({"capacity": 0}, "capacity"),
    ({"roads": " ".join(f"a{i}-b{i}" for i in range(65))}, "at most 64"),
    ({"roads": 5}, "expected a string"),
])
def test_world_refuses_bad_worlds(kwargs, expected):
    with pytest.raises(ValueError) as e:
        DeliveryWorld(**kwargs)
    assert expected in str(e.value)
    assert parse_roads([["a", "b"]]) == [("a", "b")]
    assert parse_places({"t1": "a"}, "trucks") == {"t1": "a"}


# -- episodes -----------------------------------------------------------------------------


@pytest.mark.parametrize("variant", VARIANTS)
def test_one_package_is_delivered_and_the_rerun_needs_no_problem_solving(variant):
    """(at pkg1 loc3), the knowledge's create-goals: load, drive two roads, unload."""
    first, w, recs = run(None, variant=variant)
    assert first.success, first.failure_reason
    assert w.package_at["pkg1"] == "loc3" and w.moves == 4 == succeeded(recs)
    assert w.actions_done == ["(*load pkg1 truck1)", "(*drive truck1 loc1 loc2)",
                              "(*drive truck1 loc2 loc3)", "(*unload pkg1 truck1)"]
    assert first.problem_solving_cycles > 0 and first.learned_skills
    again, w2, recs2 = run(None, learned=first.learned_skills_text(), variant=variant)
    assert again.success and w2.moves == 4
    assert again.problem_solving_cycles == 0 and not any(r.problem_solving for r in recs2)


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("world, goal", [
    ({}, "((at pkg1 loc3) (at pkg2 loc1))"),
    (LINE, "((at p1 e) (at p2 a) (at p3 c))"),  # two trucks, three packages
])
def test_several_packages(world, goal, variant):
    first, w, recs = run(goal, world, variant=variant)
    assert first.success, first.failure_reason
    goals = parse_goals(goal)
    assert all(w.package_at[g.args[0]] == g.args[1] for g in goals)
    assert first.goal_status == tuple((str(g), True) for g in goals)
    assert w.moves == succeeded(recs) and w.moves >= 2 * len(goals)
    again, w2, _ = run(goal, world, first.learned_skills_text(), variant)
    assert again.success and again.problem_solving_cycles == 0
    assert all(w2.package_at[g.args[0]] == g.args[1] for g in goals)


@pytest.mark.parametrize("world, goal, moves", [
    ({}, "(delivered ?p loc3)", 4),
    (dict(roads="a-b b-c c-d", trucks="t1@a", packages="p1@d p2@d"), "(delivered ?p a)", 8),
])
def test_a_free_variable_goal_needs_the_extended_solver(world, goal, moves):
    """(delivered ?p L) for any package: the extended solver binds ?p (the paper's
    extension); the original treats ?p as a constant and finds the goal unsatisfiable."""
    for variant in ("extended", "optimal"):
        first, w, recs = run(goal, world, variant=variant)
        assert first.success, first.failure_reason
        loc = parse_goals(goal)[0].args[1]
        assert loc in w.package_at.values() and w.moves == moves == succeeded(recs)
        assert any(e["kind"] == "bindings" for r in recs for e in r.to_json()["events"])
        again, w2, _ = run(goal, world, first.learned_skills_text(), variant)
        assert again.success and again.problem_solving_cycles == 0 and w2.moves == moves
    original, w, _ = run(goal, world, variant="original")
    assert original.success is False and "treats the goal's variables" in \
        original.failure_reason and w.moves == 0


TWO_FREE = (dict(roads="a-b b-c c-d", trucks="t1@a", packages="p1@d p2@b"),
            "((delivered ?p a) (delivered ?q c))")


def test_two_free_variable_goals_are_both_achieved():
    first, w, _ = run(TWO_FREE[1], TWO_FREE[0])
    assert first.success, first.failure_reason
    assert sorted(w.package_at.values()) == ["a", "c"]


def test_two_free_variable_goals_rerun_needs_no_problem_solving():
    first, w, _ = run(TWO_FREE[1], TWO_FREE[0])
    again, _, _ = run(TWO_FREE[1], TWO_FREE[0], first.learned_skills_text())
    assert w.moves <= 12 and again.problem_solving_cycles == 0


def test_a_package_serving_one_free_goal_is_not_taken_for_another():
    """Three free-variable goals: each is bound to a package no other held goal uses (p1
    and p3 already serve two of them where they stand); in the rerun the executor's
    bindings keep away from them too."""
    world = dict(roads="a-b b-c c-d", trucks="t1@a", packages="p1@d p2@b p3@c")
    goal = "((delivered ?p a) (delivered ?q c) (delivered ?r d))"
    first, w, _ = run(goal, world)
    assert first.success and w.package_at == {"p1": "d", "p2": "a", "p3": "c"}
    assert w.moves == 4
    again, w2, _ = run(goal, world, first.learned_skills_text())
    assert again.success and again.problem_solving_cycles == 0 and w2.moves == 4


# -- through experiments/run.py -----------------------------------------------------------


def test_run_py_domain_delivery(tmp_path):
    r = run_cli("experiments/run.py", "domain=delivery", "goal=((at pkg1 loc3) (at pkg2 loc1))",
                "recording.rrd=false", f"output_root={tmp_path}")
    assert r.returncode == 0, r.stderr
    (run_dir,) = list(tmp_path.iterdir())
    s = json.loads((run_dir / "summary.json").read_text())
    assert s["success"] and s["complete"] and s["domain"] == "delivery"
    assert s["world"]["packages"] == {"pkg1": "loc3", "pkg2": "loc1"}
    assert s["world"]["actions"] == len(s["world"]["actions_done"]) > 0
    assert s["goal"] == "((at pkg1 loc3) (at pkg2 loc1))" and (run_dir / "run.mcap").is_file()
