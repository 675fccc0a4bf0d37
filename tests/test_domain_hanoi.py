"""The Tower of Hanoi (domains/hanoi, v3.1 dialect): its world, and real episodes with
n = 1..5 disks through ``python -m icarus run`` (moves against 2^n - 1; a rerun with the
skills learned needs no problem solving)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from domains.hanoi import KNOWLEDGE, HanoiWorld
from icarus.env import Action, Environment, Status
from icarus.errors import ActionError
from icarus.knowledge import load_knowledge
from icarus.terms import V31
from tests.core_helpers import ROOT

WORLD = "domains.hanoi.world:HanoiWorld"


def test_world_moves_and_refusals():
    w = HanoiWorld(3)
    assert isinstance(w, Environment) and w.action_names() == ("*move",)
    assert [p.to_sexpr() for p in w.percepts()] == [
        "(peg pega)", "(peg pegb)", "(peg pegc)", "(disk disk1 size 1 peg pega)",
        "(disk disk2 size 2 peg pega)", "(disk disk3 size 3 peg pega)"]
    for args, why in [(("disk2", "pega", "pegb"), "not the top disk"),
                      (("disk1", "pega", "pega"), "already on"),
                      (("disk1", "pega", "pegz"), "no peg named"),
                      (("disk1", "pega"), "takes 3 arguments")]:
        w.start(Action("*move", args))
        assert w.status().status is Status.FAILED and why in w.status().reason
    w.start(Action("*move", ("disk1", "pega", "pegb")))
    w.start(Action("*move", ("disk2", "pega", "pegb")))
    assert w.status().status is Status.FAILED and "smaller" in w.status().reason
    assert w.moves == 1 and not w.solved()
    with pytest.raises(ActionError):
        w.start(Action("*fly", ()))
    assert [p.name for p in HanoiWorld(1, pegs=5).percepts()][:5] == [
        "pega", "pegb", "pegc", "pegd", "pege"]
    for bad in ({"disks": 0}, {"disks": 13}, {"disks": "3"}, {"pegs": 2}, {"disks": True}):
        with pytest.raises(ValueError):
            HanoiWorld(**bad)


def test_knowledge_is_v31():
    k = load_knowledge([KNOWLEDGE])
    assert {s.dialect for s in k.skills} == {V31}
    assert [s.head.pred for s in k.skills] == ["move", "move-tower", "move-tower"]
    assert k.problems and not k.goals


def run(*argv, cwd=ROOT):
    r = subprocess.run([sys.executable, "-m", "icarus", "run", *map(str, argv)],
                       capture_output=True, text=True, cwd=cwd, timeout=120)
    assert r.stderr == "", r.stderr
    return r.returncode, json.loads(r.stdout)


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_hanoi_solved_in_the_fewest_moves_and_rerun_needs_no_problem_solving(n, tmp_path):
    """Every disk on pegc (create-problems); the moves are the 2^n - 1 of the optimal
    solution, issued by the recursive skill; the skill learned for (all-on ?peg) runs the
    same moves again with no problem solving."""
    code, first = run(KNOWLEDGE, "--world", WORLD, "--world-arg", f"disks={n}",
                      "--record", tmp_path)
    assert code == 0 and first["success"], first["failure_reason"]
    assert first["goals"] == [{"goal": "(all-on pegc)", "holds": True}]
    assert first["problem_solving_cycles"] > 0 and first["learned_skills"]
    moves = first["actions"]
    assert len(moves) == first["actions_succeeded"] == 2 ** n - 1
    assert moves[-1 if n == 1 else 2 ** (n - 1) - 1] == f"(*move disk{n} pega pegc)"
    code, again = run(KNOWLEDGE, tmp_path / "learned_skills.lisp", "--world", WORLD,
                      "--world-arg", f"disks={n}")
    assert code == 0 and again["success"] and again["problem_solving_cycles"] == 0
    assert again["actions"] == moves and again["learned_skills"] == []
    print(f"hanoi n={n}: {len(moves)} moves (2^n-1 = {2 ** n - 1}), cycles "
          f"{first['cycles']} with {first['problem_solving_cycles']} problem solving; "
          f"rerun with learned skills {again['cycles']} cycles, 0 problem solving")


def test_hanoi_goal_from_the_command_line_and_four_pegs():
    """--goal replaces create-problems: the tower of disk2 on pegb (3 moves); with four
    pegs the recursive skill still solves it (not in the fewest moves for four pegs)."""
    code, s = run(KNOWLEDGE, "--world", WORLD, "--world-arg", "disks=3",
                  "--goal", "(tower disk2 pegb)")
    assert code == 0 and len(s["actions"]) == 3 and s["problem_solving_cycles"] == 0
    code, s = run(KNOWLEDGE, "--world", WORLD, "--world-arg", "disks=3", "--world-arg",
                  "pegs=4", "--goal", "((tower disk3 pegc) (not (on-peg ?any pega)))")
    assert code == 0 and s["success"] and len(s["actions"]) == 7
