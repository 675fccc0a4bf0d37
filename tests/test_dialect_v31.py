"""The ICARUS v3.1 dialect beside the Stanford one: operator-named skills with
:conditions/:effects/:action/:subskills, create-problems, goals as conjunctions with
negations, and t/nil as symbols (issue 12). The knowledge here is our own."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from icarus.env import Percept
from icarus.errors import IcarusError, KnowledgeError
from icarus.interp import compile_expr
from icarus.knowledge import load_knowledge, load_text, parse_goal, parse_goals
from icarus.match import BeliefIndex, PerceptIndex, plan, solve
from icarus.parser import parse_knowledge, parse_percept
from icarus.sexpr import read
from icarus.terms import STANFORD, V31, Call, Knowledge, Literal, Skill, Var
from icarus.unparse import unparse
from tests.core_helpers import DEFAULT, ROOT
from tests.test_unparse import _syntax_only

DISCS = """
(create-concepts
 ((on ?d ?p) :percepts ((disc ?d peg ?p)))
 ((smaller ?a ?b) :percepts ((disc ?a size ?sa) (disc ?b size ?sb)) :tests ((< ?sa ?sb)))
 ((covered ?d ?p) :percepts ((disc ?d) (disc ?c) (peg ?p))
   :relations ((on ?c ?p) (smaller ?c ?d)))
 ((lit ?l) :percepts ((lamp ?l on t))))

(create-skills
 ((shift ?d ?src ?dst)
   :percepts ((disc ?d) (peg ?dst))
   :conditions ((on ?d ?src) (not (covered ?d ?src)) (not (covered ?d ?dst)))
   :effects ((on ?d ?dst) (not (on ?d ?src)))
   :action (*shift ?d ?dst))
 ((shift-two ?d ?e ?dst)
   :conditions ((on ?d ?a) (on ?e ?b))
   :effects ((on ?d ?dst) (on ?e ?dst))
   :subskills ((shift ?e ?b ?dst) (shift ?d ?a ?dst)))
 ((stay ?d ?p) :conditions ((on ?d ?p)) :effects ((on ?d ?p)) :subskills ())
 ((switch-on ?l) :percepts ((lamp ?l on ?state)) :tests ((null ?state))
   :effects ((lit ?l)) :action (*toggle ?l)))

(create-problems ((on d1 p3) (on d2 p3)) ((not (on ?any p1))))
"""

STANFORD_TOO = """
(create-skills ((lit ?l) :percepts ((lamp ?l)) :actions ((*toggle ?l))))
(create-goals (lit l1) (not (on d1 p1)))
"""


def err(text: str) -> str:
    with pytest.raises(IcarusError) as e:
        load_text(text, "k.lisp")
    return str(e.value)


def test_v31_skill_is_a_skill_with_effects():
    """Head = operator name and arguments, :conditions -> start, :effects split into adds
    and deletes, :action -> the one call; the skill is found for a goal by its effects."""
    k = load_text(DISCS, "d.lisp")
    shift = k.skills[0]
    assert shift.dialect == V31 and shift.primitive
    assert shift.head == Literal("shift", (Var("d"), Var("src"), Var("dst")))
    assert [str(x) for x in shift.start] == [
        "(on ?d ?src)", "(not (covered ?d ?src))", "(not (covered ?d ?dst))"]
    assert shift.adds == (Literal("on", (Var("d"), Var("dst"))),)
    assert shift.deletes == (Literal("on", (Var("d"), Var("src"))),)
    assert shift.achieves == shift.adds
    assert shift.actions == (Call("*shift", (Var("d"), Var("dst"))),)
    goal = parse_goal("(on d1 p3)")
    assert [s.head.pred for s in k.skills_achieving(goal)] == ["shift", "shift-two", "stay"]
    (neg,) = parse_goals("(not (on ?any p1))")
    assert [s.head.pred for s in k.skills_achieving(neg)] == ["shift"]


def test_subskills_are_ordered_skill_calls_and_may_be_empty():
    k = load_text(DISCS, "d.lisp")
    two, stay, switch = k.skills[1:]
    assert not two.primitive and [str(x) for x in two.subskills] == [
        "(shift ?e ?b ?dst)", "(shift ?d ?a ?dst)"]
    assert stay.subskills == () and stay.actions == ()
    assert switch.tests == (Call("null", (Var("state"),)),)


def test_stanford_and_v31_mix_in_one_knowledge_base():
    """A Stanford skill's head is the concept it achieves; both kinds are retrieved."""
    k = load_text(DISCS + STANFORD_TOO, "d.lisp")
    lit = k.skills[-1]
    assert lit.dialect == STANFORD and lit.achieves == (lit.head,)
    assert [s.head.pred for s in k.skills_achieving(parse_goal("(lit l2)"))] == [
        "switch-on", "lit"]
    assert k.goals[1] == Literal("on", ("d1", "p1"), negated=True)


def test_create_problems_are_goal_conjunctions():
    k = load_text(DISCS, "d.lisp")
    assert k.problems == (
        (Literal("on", ("d1", "p3")), Literal("on", ("d2", "p3"))),
        (Literal("on", (Var("any"), "p1"), negated=True),),
    )


def test_parse_goals_literal_conjunction_negation():
    """One literal, a conjunction, negated literals with variables; parse_goal unchanged."""
    assert parse_goals("(on a b)") == (Literal("on", ("a", "b")),)
    assert parse_goals("((on a b) (on b c))") == (
        Literal("on", ("a", "b")), Literal("on", ("b", "c")))
    assert parse_goals("((not (on ?any a)))") == (Literal("on", (Var("any"), "a"), True),)
    assert parse_goals("(not (on ?any a))") == (Literal("on", (Var("any"), "a"), True),)
    assert parse_goal("(on A B)") == Literal("on", ("a", "b"))
    for bad, what in [("()", "expected a goal"), ("((on a b) x)", "expected a problem"),
                      ("(on a b) (on b c)", "exactly one goal"), ("((not (on a b)) ())", "expected a goal")]:
        with pytest.raises(KnowledgeError, match=what):
            parse_goals(bad, "<g>")


@pytest.mark.parametrize("text,where,what", [
    ("((s ?x) :conditions ((on ?x ?y)) :start ((on ?x ?y)) :action (*go ?x))", "2:16",
     "do not mix"),
    ("((s ?x) :conditions ((on ?x ?y)) :action (*go ?x) :subskills ())", "2:16", "not both"),
    ("((s ?x) :conditions ((on ?x ?y)) :effects ((on ?x ?x)))", "2:16", "either :action"),
    ("((s ?x) :conditions ((on ?x ?y)) :action ((*go ?x)))", "2:57", "expected an action"),
    ("((s ?x) :conditions ((on ?x ?y)) :action (go ?x))", "2:58", "start with '*'"),
    ("((s ?x) :conditions ((on ?x ?y)) :effects ((gone ?x)) :action (*go ?x))", "2:59",
     "an effect refers to unknown concept (gone ...)"),
    ("((s ?x) :conditions ((on ?x)) :action (*go ?x))", "2:37", "takes 2 argument(s), got 1"),
    ("((s ?x) :subskills ((t ?x)))", "2:36", "subskill (t ...) names no v3.1 skill"),
    ("((s ?x) :subskills ((s ?x ?x)))", "2:36", "takes 1 argument(s), got 2"),
    ("((s ?x) :tests ((> ?z 1)) :subskills ())", "2:32", "?z in a test is bound nowhere"),
    ("((s ?x) :effects ((not (on ?x ?x) (on ?x ?x))) :subskills ())", "2:34",
     "takes exactly one literal"),
    ("((s ?x) :conditions ((on ?x ?y)) :action (*go ?z))", "2:57",
     "?z in an action is bound nowhere"),
])
def test_v31_errors_are_located(text, where, what):
    """Every malformed v3.1 skill is one error at file:line:column naming the problem."""
    msg = err("(create-concepts ((on ?a ?b) :percepts ((o ?a n ?b))))\n(create-skills " + text + ")")
    assert msg.startswith(f"k.lisp:{where}: ") and what in msg, msg


def test_create_problems_errors_are_located():
    base = "(create-concepts ((on ?a ?b) :percepts ((o ?a n ?b))))\n"
    assert err(base + "(create-problems ((on a)))").startswith("k.lisp:2:19: (on ...) takes 2")
    assert err(base + "(create-problems (on a b))").startswith("k.lisp:2:18: expected a problem")
    assert "goal and binding constraints" in err("(create-constraints ((x) :type y))")


def test_check_cli_accepts_both_dialects(tmp_path):
    a, b = tmp_path / "discs.lisp", tmp_path / "more.lisp"
    a.write_text(DISCS)
    b.write_text(STANFORD_TOO)
    r = subprocess.run([sys.executable, "-m", "icarus", "check", str(a), str(b)], cwd=ROOT,
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.splitlines() == [
        f"{a}: ok (4 concepts, 4 skills, 2 problems)", f"{b}: ok (0 concepts, 1 skills, 2 goals)"]


# -- round trips ---------------------------------------------------------------------

V31_SAVED = sorted(Path("/tmp/v31").glob("*.lisp"))  # public Domains/ files, if saved here


def test_unparse_round_trips_both_dialects():
    k = load_text(DISCS + STANFORD_TOO, "d.lisp")
    assert load_text(unparse(k), "rt") == k
    shipped = load_knowledge(DEFAULT)
    assert parse_knowledge(unparse(shipped), "rt") == shipped


@pytest.mark.skipif(not V31_SAVED, reason="no v3.1 files saved under /tmp/v31")
def test_saved_v31_files_round_trip():
    n = 0
    for path in V31_SAVED:
        try:
            k = load_knowledge([path])
        except IcarusError:
            continue
        assert parse_knowledge(unparse(k), "rt") == k, path
        n += 1
    assert n > 0


var = st.builds(Var, st.sampled_from(["x", "y", "disk", "from"]))
const = st.one_of(st.sampled_from(["a", "peg-c", "t", "nil", "x1"]), st.integers(-9, 9))
term = st.one_of(var, const)
pred = st.sampled_from(["on", "clear", "holding"])
lit = st.builds(Literal, pred, st.lists(term, max_size=3).map(tuple))
neg_lit = st.builds(Literal, pred, st.lists(term, max_size=3).map(tuple), st.booleans())
expr = st.one_of(term, st.builds(Call, st.sampled_from(["<", "eq"]),
                                 st.lists(term, min_size=2, max_size=2).map(tuple)))
call = st.builds(Call, st.sampled_from(["*move", "*lift"]), st.lists(term, max_size=3).map(tuple))
pattern = st.text("abc", min_size=1, max_size=2).map(lambda s: f"(disc ?{s} size ?w{s})")


@st.composite
def v31_skill(draw):
    op = Literal(draw(st.sampled_from(["move", "lift", "stack"])),
                 tuple(draw(st.lists(var, max_size=3))))
    primitive = draw(st.booleans())
    return Skill(
        op, tuple(parse_percept(read(p)[0]) for p in draw(st.lists(pattern, max_size=2))),
        tuple(draw(st.lists(neg_lit, max_size=3))), (), (),
        (draw(call),) if primitive else (), None,
        effects=tuple(draw(st.lists(neg_lit, max_size=3))),
        subskills=() if primitive else tuple(draw(st.lists(lit, max_size=3))),
        tests=tuple(draw(st.lists(expr, max_size=2))), dialect=V31)


@settings(max_examples=100, deadline=None)
@given(skills=st.lists(v31_skill(), max_size=3),
       problems=st.lists(st.lists(neg_lit, min_size=1, max_size=3).map(tuple), max_size=2))
def test_generated_v31_knowledge_round_trips(skills, problems):
    k = Knowledge(skills=tuple(skills), problems=tuple(problems))
    assert _syntax_only(unparse(k)) == k


# -- typed values ----------------------------------------------------------------------

def _matches(pattern: str, value) -> bool:
    p = parse_percept(read(pattern)[0])
    pi = PerceptIndex([Percept("lamp", "l1", (("on", value),))])
    return bool(list(solve(plan((p,), (), (), frozenset()), pi, BeliefIndex())))


@pytest.mark.parametrize("pattern,value,expected", [
    ("(lamp ?l on t)", "t", True),      # a world reporting the symbol t matched nothing
    ("(lamp ?l on t)", True, True),     # a Python world's True is t
    ("(lamp ?l on t)", 1, False),       # 1 matched t
    ("(lamp ?l on t)", 1.0, False),
    ("(lamp ?l on nil)", 0, False),
    ("(lamp ?l on nil)", None, True),   # a world's None is nil
    ("(lamp ?l on nil)", "nil", True),
    ("(lamp ?l on 'nil)", None, True),  # 'nil is nil
    ("(lamp ?l on 1)", "1", False),     # numbers and symbols never match
    ("(lamp ?l on 1)", True, False),
    ("(lamp ?l on 1)", 1.0, True),
])
def test_t_and_nil_are_symbols_and_never_numbers(pattern, value, expected):
    assert _matches(pattern, value) is expected


def test_tests_see_t_and_nil_as_symbols():
    b = {Var("v"): "nil", Var("w"): "t", Var("n"): 1}
    k = load_text("(create-concepts ((c ?v) :percepts ((o ?v w ?w n ?n)) :tests ("
                  "(null ?v) (eq ?w t) (not (eq ?n t)) (not ?v) (eq (< 1 2) t) (neq ?n 'nil))))")
    assert [compile_expr(t)(b) for t in k.concepts[0].tests] == [True] * 6
    (eq_nil,) = load_text("(create-concepts ((c ?v) :percepts ((o ?v)) :tests ((eq ?v 0))))"
                          ).concepts[0].tests
    assert compile_expr(eq_nil)({Var("v"): "nil"}) is None
