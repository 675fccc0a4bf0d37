"""v3.1 skills execute (issue 12): retrieval by effects, :conditions as start conditions,
:action as the one call, :subskills as an ordered list of calls worked through with a
pointer, :tests as filters; problem solving and learning through v3.1 skills;
create-problems in order. The knowledge and the world here are our own."""

from __future__ import annotations

from icarus.agent import Agent
from icarus.env import Action, ActionStatus, Percept, Status
from icarus.knowledge import load_text, parse_goals
from icarus.parser import parse_knowledge
from icarus.runner import run_episode
from icarus.terms import STANFORD
from icarus.unparse import unparse

CONCEPTS = """
(create-concepts
 ((at ?t ?p) :percepts ((token ?t at ?p)))
 ((place ?p) :percepts ((spot ?p)))
 ((heavy ?t) :percepts ((token ?t weight ?w)) :tests ((> ?w 5)))
 ((holding ?t) :percepts ((hand ?h holds ?t) (token ?t)))
 ((relayed ?x ?y) :relations ((at ?x c) (at ?y b))))
"""

PUT = """
 ((put ?t ?p) :percepts ((token ?t) (spot ?p)) :conditions ((place ?p))
   :effects ((at ?t ?p)) :action (*put ?t ?p))
"""


class TokenWorld:
    """Tokens on spots a, b, c; a hand. ``*put T P`` moves a token, ``*beep T`` does
    nothing, ``*grab T`` puts it in the hand (``*put`` then needs it held if ``strict``)."""

    def __init__(self, tokens=(("t1", "a", 1), ("t2", "a", 9)), strict=False):
        self.at = {t: p for t, p, _ in tokens}
        self.weight = {t: w for t, _, w in tokens}
        self.held = "nil"
        self.strict = strict
        self.log: list[str] = []
        self._status = ActionStatus(None, Status.IDLE)
        self._steps = 0

    def percepts(self):
        out = [Percept("spot", p) for p in "abc"]
        out += [Percept("token", t, (("at", self.at[t]), ("weight", self.weight[t])))
                for t in sorted(self.at)]
        return tuple(out + [Percept("hand", "h1", (("holds", self.held),))])

    def start(self, action: Action) -> None:
        self.log.append(action.to_sexpr())
        why = ""
        if action.name == "*put":
            t, p = action.args
            if self.strict and self.held != t:
                why = f"{t} is not held"
            else:
                self.at[t], self.held = p, "nil"
        elif action.name == "*grab":
            self.held = action.args[0]
        self._status = ActionStatus(action, Status.FAILED if why else Status.SUCCEEDED, why)

    def status(self):
        return self._status

    def advance(self):
        self._steps += 1

    @property
    def sim_time(self):
        return float(self._steps)


def run(text: str, goal: str | None, world=None, cycles=40):
    k = load_text(CONCEPTS + text, "k.lisp")
    agent = Agent(k, parse_goals(goal) if goal else None)
    world = world or TokenWorld()
    recs = list(run_episode(agent, world, cycles))
    return agent, world, recs


def test_primitive_retrieved_by_its_positive_effect():
    agent, world, _ = run(f"(create-skills {PUT})", "(at t1 c)")
    assert agent.success and world.log == ["(*put t1 c)"]


def test_negated_goal_retrieved_by_a_deleting_effect():
    skills = """(create-skills
      ((clear-off ?t ?p) :percepts ((token ?t) (spot ?to)) :conditions ((at ?t ?p))
        :tests ((neq ?to ?p)) :effects ((not (at ?t ?p))) :action (*put ?t ?to)))"""
    agent, world, _ = run(skills, "(not (at ?any a))")
    assert agent.success, agent.failure_reason
    assert "a" not in world.at.values() and len(world.log) == 2


def test_subskills_advance_with_a_pointer_and_never_go_back():
    """Step 2 undoes step 1's effect; the macro goes on to step 3 (re-evaluating the list
    from its first call each cycle would put t1 back on b forever)."""
    skills = f"""(create-skills {PUT}
      ((relay ?x ?y) :conditions ((at ?x a) (at ?y a))
        :effects ((relayed ?x ?y))
        :subskills ((put ?x b) (put ?x c) (put ?y b))))"""
    agent, world, recs = run(skills, "(relayed t1 t2)")
    assert agent.success, agent.failure_reason
    assert world.log == ["(*put t1 b)", "(*put t1 c)", "(*put t2 b)"]
    assert agent.problem_solving_cycles == 0
    assert [p["skill"] for p in recs[1].to_json()["skill_path"]] == ["(relay t1 t2)", "(put t1 c)"]


def test_a_call_whose_effects_hold_is_passed_over_and_null_effects_run_once():
    skills = f"""(create-skills
      ((tour ?x) :conditions ((at ?x a))
        :effects ((at ?x c))
        :subskills ((put ?x a) (beep ?x) (put ?x c)))
      ((beep ?t) :percepts ((token ?t)) :action (*beep ?t)) {PUT})"""
    agent, world, _ = run(skills, "(at t1 c)")
    assert agent.success and world.log == ["(*beep t1)", "(*put t1 c)"]


def test_tests_filter_skill_bindings():
    """Two skills for (at ?t c): the one whose :tests reject a light token is not used."""
    skills = """(create-skills
      ((haul ?t) :percepts ((token ?t weight ?w)) :tests ((> ?w 5))
        :effects ((at ?t c)) :action (*haul ?t))
      ((carry ?t) :percepts ((token ?t weight ?w)) :tests ((<= ?w 5))
        :effects ((at ?t c)) :action (*put ?t c)))"""
    agent, world, _ = run(skills, "(at t1 c)")
    assert world.log == ["(*put t1 c)"] and agent.success


def test_a_call_with_no_path_is_an_impasse_not_a_hang():
    """The call's skill has no instance (no spot named nowhere); put itself needs t1 on b,
    which only put achieves: the run fails at its impasse, nothing issued."""
    skills = f"""(create-skills
      ((stuck ?x) :effects ((at ?x c)) :subskills ((put ?x nowhere))) {PUT})"""
    agent, world, recs = run(skills.replace("(place ?p)", "(place ?p) (at ?t b)"),
                             "(at t1 c)", cycles=10)
    assert agent.success is False and agent.done and len(recs) < 10 and world.log == []
    assert recs[0].impasse == "(at t1 c)"


GRAB = """(create-skills
  ((grab ?t) :percepts ((token ?t)) :effects ((holding ?t)) :action (*grab ?t))
  ((drop ?t ?p) :percepts ((token ?t) (spot ?p)) :conditions ((holding ?t))
    :effects ((at ?t ?p) (not (holding ?t))) :action (*put ?t ?p)))"""


def test_problem_solving_chains_through_v31_effects_and_learns():
    """(at t1 c): drop needs (holding t1), which grab's effect achieves: skill chaining on
    v3.1 skills. The learned skill's head is the goal chained on (not the operator name);
    it unparses, re-parses, and a rerun with it needs no problem solving."""
    agent, world, recs = run(GRAB, "(at t1 c)", TokenWorld(strict=True))
    assert agent.success, agent.failure_reason
    assert world.log == ["(*grab t1)", "(*put t1 c)"] and agent.problem_solving_cycles > 0
    chains = [e for r in recs for e in r.to_json()["events"] if e["kind"] == "skill-chain"]
    assert chains[0]["skill"] == "(drop ?t ?p)" and chains[0]["precondition"] == "(holding t1)"
    (learned,) = agent.learned_skills
    assert learned.dialect == STANFORD and learned.head.pred == "at"
    text = agent.learned_skills_text()
    again = parse_knowledge(text, "learned.lisp")
    assert unparse(again) == unparse(parse_knowledge(unparse(again), "x"))
    rerun, w2, _ = run(GRAB + text, "(at t1 c)", TokenWorld(strict=True))
    assert rerun.success and rerun.problem_solving_cycles == 0
    assert w2.log == world.log


def test_create_problems_run_in_order_and_each_goal_is_reported():
    """The first problem, then the second; a problem that holds when its turn comes is
    passed over; goal_status carries every problem's goals."""
    problems = f"""(create-skills {PUT})
      (create-problems ((at t1 b)) ((at t2 a)) ((at t2 c) (at t1 a)))"""
    agent, world, recs = run(problems, None)
    assert agent.success, agent.failure_reason
    assert world.log == ["(*put t1 b)", "(*put t2 c)", "(*put t1 a)"]
    assert agent.goal_status == (("(at t1 b)", False), ("(at t2 a)", False),
                                 ("(at t2 c)", True), ("(at t1 a)", True))
    assert [e["index"] for r in recs for e in r.to_json()["events"] if e["kind"] == "problem"] == [1, 2]
