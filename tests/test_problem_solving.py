"""Means-ends problem solving beyond the blocks world, on a small world of switches written
here (no domain word in icarus/): descent into a subgoal with no path, the clauses of a
disjunctive concept, negated start conditions and goals, failure reasons, goal
conjunctions and create-goals, and the reruns with learned skills."""

from dataclasses import dataclass

import pytest

from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.env import Action, ActionStatus, Percept, Status
from icarus.errors import ActionError
from icarus.parser import parse_knowledge
from icarus.runner import run_episode
from icarus.terms import Knowledge, Literal, Skill
from tests.core_helpers import StepWorld
from tests.test_domain_stacking import goal

KNOWLEDGE = """
(create-concepts
 ((lit ?s) :percepts ((switch ?s state on)))
 ((locked ?s) :percepts ((switch ?s lock yes)))
 ((unlocked ?s) :percepts ((switch ?s)) :relations ((not (locked ?s))))
 ((have ?k) :percepts ((key ?k status held)))
 ;; the panel shows the board done: no relations to decompose it by
 ((board-done) :percepts ((panel ?p shows done)))
 ((broken ?s) :percepts ((switch ?s state broken)))
 ;; a disjunctive concept: ready when broken (nothing makes that so) or when lit
 ((ready ?s) :relations ((broken ?s)))
 ((ready ?s) :relations ((lit ?s))))

(create-skills
 ((board-done) :subgoals ((lit s1) (lit s2)))
 ((have ?k) :percepts ((key ?k)) :actions ((*take ?k)))
 ((lit ?s) :percepts ((switch ?s) (key ?k))
  :start ((have ?k) (not (locked ?s)))
  :actions ((*flip ?s ?k))))
"""
UNLOCK = """
(create-skills ((unlocked ?s) :percepts ((switch ?s)) :actions ((*unlock ?s))))
"""


class Switches(StepWorld):
    """Switches (off, some locked), one key to take, a panel that shows ``done`` when
    every switch is on. ``*flip S K`` needs the key held and S unlocked."""

    def __init__(self, locked=()):
        self.on = {"s1": False, "s2": False}
        self.locked = set(locked)
        self.held = False
        self.moves = 0
        self._status = ActionStatus(None, Status.IDLE)
        self._t = 0

    def percepts(self):
        out = [Percept("switch", s, (("state", "on" if v else "off"),
                                     ("lock", "yes" if s in self.locked else "no")))
               for s, v in sorted(self.on.items())]
        out.append(Percept("key", "k1", (("status", "held" if self.held else "floor"),)))
        out.append(Percept("panel", "p1", (("shows", "done" if all(self.on.values())
                                            else "work"),)))
        return tuple(out)

    def start(self, action: Action):
        a = action.args
        if action.name == "*take":
            reason = "" if a == ("k1",) else f"no key {a}"
            self.held = self.held or not reason
        elif action.name == "*flip":
            reason = ("the key is not held" if not self.held else
                      f"{a[0]} is locked" if a[0] in self.locked else "")
            if not reason:
                self.on[a[0]] = True
        elif action.name == "*unlock":
            reason = ""
            self.locked.discard(a[0])
        else:
            raise ActionError(action.name, ("*take", "*flip", "*unlock"))
        self.moves += not reason
        self._status = ActionStatus(action, Status.FAILED if reason else Status.SUCCEEDED,
                                    reason)


def run(goals, extra="", variant="extended", knowledge=None, locked=(), learned=""):
    k = knowledge or parse_knowledge(KNOWLEDGE + extra, "switches")
    if learned:
        k = k.merge(parse_knowledge(learned, "learned"))
    if isinstance(goals, list):
        goals = [goal(g) if isinstance(g, str) else g for g in goals]
        goals = goals if len(goals) > 1 else goals[0]
    agent = Agent(k, goals, AgentConfig(SolverConfig(variant)))
    world = Switches(locked)
    recs = list(run_episode(agent, world, 60))
    return agent, world, recs


def kinds(recs, kind):
    return [e for r in recs for e in r.to_json()["events"] if e["kind"] == kind]


@pytest.mark.parametrize("variant", ["extended", "original"])
def test_descends_into_the_subgoal_of_a_skill_whose_start_holds(variant):
    """(board-done) has a skill (no start) whose subgoal (lit s1) has no path (the key is
    not held) and no definition to decompose: the solver works on that subgoal (before
    the fix: "no skill achieves (board-done) and no definition decomposes it")."""
    agent, world, recs = run(["(board-done)"], variant=variant)
    assert agent.success, agent.failure_reason
    assert world.on == {"s1": True, "s2": True} and world.moves == 3
    (first, *_) = kinds(recs, "skill-chain")
    assert first["goal"] == "(board-done)" and first["subgoal"] == "(lit s1)"
    again, w2, _ = run(["(board-done)"], variant=variant, learned=agent.learned_skills_text())
    assert again.success and again.problem_solving_cycles == 0 and w2.moves == 3


def test_a_failed_clause_gives_way_to_the_next_clause():
    """(ready s1): the first clause's (broken s1) has neither skill nor definition; the
    second clause, (lit s1), is achieved."""
    agent, world, recs = run(["(ready s1)"])
    assert agent.success, agent.failure_reason
    assert world.on["s1"]
    assert [e["goal"] for e in kinds(recs, "failed")][:1] == ["(broken s1)"]
    assert any(e.get("next_clause") == 1 for e in kinds(recs, "backtrack"))
    learned = agent.learned_skills_text()
    assert "(ready ?s)" in learned
    again, _, _ = run(["(ready s1)"], learned=learned)
    assert again.success and again.problem_solving_cycles == 0


def test_the_failure_reason_names_the_literal_with_neither_skill_nor_definition():
    """A goal conjunction whose one goal cannot be achieved: the reason names the literal
    deepest down that had neither a skill nor a definition."""
    k = parse_knowledge(KNOWLEDGE + "(create-concepts ((fixed ?s) :relations ((broken ?s))))",
                        "switches")
    agent, _, _ = run(["(lit s1)", "(fixed s2)"], knowledge=k, variant="original")
    assert agent.success is False
    assert "no skill achieves (broken s2) and no definition decomposes it" in \
        agent.failure_reason
    assert dict(agent.goal_status) == {"(lit s1)": True, "(fixed s2)": False}


def test_a_negated_start_condition_is_achieved_through_an_excluding_concept():
    """(lit s2) needs (not (locked s2)); (unlocked s2) excludes (locked s2) and has a skill."""
    agent, world, recs = run(["(lit s2)"], extra=UNLOCK, locked=("s2",))
    assert agent.success, agent.failure_reason
    assert world.on["s2"] and not world.locked
    assert any(e.get("precondition") == "(not (locked s2))" for e in kinds(recs, "skill-chain"))
    again, _, _ = run(["(lit s2)"], extra=UNLOCK, locked=("s2",),
                      learned=agent.learned_skills_text())
    assert again.success and again.problem_solving_cycles == 0


def test_a_negated_goal_with_no_way_to_it_fails_with_the_literal():
    agent, _, _ = run(["(not (locked s2))"], locked=("s2",))
    assert agent.success is False
    assert "(not (locked s2))" in agent.failure_reason


@dataclass(frozen=True, slots=True)
class EffectSkill(Skill):
    """A skill with an effects view (as the v3.1 dialect states them)."""

    effects: tuple = ()


def test_a_negated_goal_is_achieved_by_a_skill_whose_effects_delete_it():
    base = parse_knowledge(KNOWLEDGE, "switches")
    op = parse_knowledge("(create-skills ((release ?s) :percepts ((switch ?s)) "
                         ":actions ((*unlock ?s))))", "op").skills[0]
    deleter = EffectSkill(op.head, op.percepts, op.start, op.requires, op.subgoals,
                          op.actions, effects=(goal("(not (locked ?s))"),))
    k = Knowledge(base.concepts, base.skills + (deleter,))
    agent, world, recs = run(["(not (locked ?any))"], knowledge=k, locked=("s1", "s2"))
    assert agent.success, agent.failure_reason
    assert not world.locked and world.moves == 2
    assert agent.problem_solving_cycles == 0  # executed: the skill is found by its effect


def test_goals_come_from_create_goals_when_none_is_given():
    k = parse_knowledge(KNOWLEDGE + "(create-goals (lit s1) (lit s2))", "switches")
    agent, world, _ = run(None, knowledge=k)
    assert agent.success and world.on == {"s1": True, "s2": True}
    assert agent.goal_status == (("(lit s1)", True), ("(lit s2)", True))
    with pytest.raises(ValueError):
        Agent(parse_knowledge(KNOWLEDGE, "switches"), None)


def test_one_literal_and_a_one_goal_list_run_the_same():
    a, _, ra = run(goal("(board-done)"))
    b, _, rb = run([goal("(board-done)")])
    assert a.success and b.success and ra == rb
    assert a.goals == b.goals == (goal("(board-done)"),)
    assert isinstance(a.goal, Literal)



def test_a_subgoal_undone_and_redone_is_learned_in_its_final_place(tmp_path):
    """original grounded by name on partial_L undoes and redoes y relations: the learned
    letter skill orders each subgoal by its last achievement, so the rerun needs no problem
    solving (with the first achievements kept it looped: 10 problem-solving cycles)."""
    from tests.core_helpers import episode, layout

    first, _, _ = episode(layout("partial_L"), variant="original", grounding="name")
    (t,) = [s for s in first.learned_skills if s.head.pred == "letter-t"]
    assert len(t.subgoals) == len(set(t.subgoals)) == 6
    path = tmp_path / "learned.lisp"
    path.write_text(first.learned_skills_text())
    again, _, _ = episode(layout("partial_L"), variant="original", grounding="name",
                          extra=[path])
    assert again.success and again.problem_solving_cycles == 0
    assert again.moves <= first.moves
