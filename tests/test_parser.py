"""Knowledge objects from s-expressions, and the load-time checks."""

import pytest

from icarus.errors import IcarusError, KnowledgeError, ParseError
from icarus.knowledge import load_text, parse_goal
from icarus.terms import Literal, Var


def err(text: str) -> str:
    with pytest.raises(IcarusError) as e:
        load_text(text, "k.lisp")
    return str(e.value)


def test_disjunction_and_recursion_allowed():
    """Several clauses with one head form a disjunction; a concept may recurse."""
    k = load_text("""
    (create-concepts
      ((link ?a ?b) :percepts ((node ?a next ?b)))
      ((reach ?a ?b) :relations ((link ?a ?b)))
      ((reach ?a ?c) :relations ((link ?a ?b) (reach ?b ?c))))""")
    assert [c.head.pred for c in k.concepts] == ["link", "reach", "reach"]


def test_constants_t_nil_and_quoted():
    """t and nil are symbols (not Python True/None: issue 12); 'sym is a symbol constant."""
    k = load_text("(create-concepts ((c ?x) :percepts ((o ?x s ?s)) :tests ((eq ?s 'nil) (eq t t))))")
    t = k.concepts[0].tests
    assert t[0].args[1] == "nil" and t[1].args == ("t", "t")


def test_goal_with_variables_and_constants():
    """A goal keeps its constants and variables."""
    g = parse_goal("(letter-t ?b1 B5 ?b3)")
    assert g == Literal("letter-t", (Var("b1"), "b5", Var("b3")))


def test_unknown_keyword_lists_valid_ones():
    """:bogus is rejected with the valid keywords."""
    msg = err("(create-skills ((s ?x) :percepts ((o ?x)) :bogus ((a ?x)) :actions ((*go ?x))))")
    assert "k.lisp:1:" in msg and ":bogus" in msg
    assert ":start" in msg and ":requires" in msg and ":subgoals" in msg


def test_unknown_function_is_load_time_error():
    """An unknown function in :tests names itself and where it is."""
    msg = err("(create-concepts\n ((c ?x) :percepts ((o ?x v ?v)) :tests ((sqrt ?v))))")
    assert "k.lisp:2:43" in msg and "'sqrt'" in msg


def test_unbound_variable_in_tests_and_actions():
    """A variable used in :tests or :actions but bound nowhere is an error."""
    msg = err("(create-concepts ((c ?x) :percepts ((o ?x)) :tests ((> ?y 1))))")
    assert "?y" in msg and "bound nowhere" in msg
    msg = err("(create-concepts ((c ?x) :percepts ((o ?x))))\n"
              "(create-skills ((c ?x) :percepts ((o ?x)) :actions ((*go ?x ?z))))")
    assert "?z" in msg and "k.lisp:2:" in msg


def test_head_arity_must_agree_between_clauses():
    """One name, one arity."""
    msg = err("(create-concepts ((c ?x) :percepts ((o ?x))) ((c ?x ?y) :percepts ((o ?x) (o ?y))))")
    assert "has 2 argument(s)" in msg and "k.lisp:1:" in msg


def test_unknown_concept_referenced():
    """A relation naming no concept is an error listing the defined ones."""
    msg = err("(create-concepts ((c ?x) :percepts ((o ?x)) :relations ((nope ?x))))")
    assert "unknown concept (nope ...)" in msg and "c" in msg


def test_negation_loop_is_reported():
    """p defined through (not p) is a definition loop, not a hang."""
    msg = err("(create-concepts ((p ?x) :percepts ((o ?x)) :relations ((not (q ?x)))) "
              "((q ?x) :percepts ((o ?x)) :relations ((not (p ?x)))))")
    assert "definition loop through negation" in msg


@pytest.mark.parametrize("text", [
    "(create-concepts ((c ?x) :percepts (o ?x)))",   # percept not a list of lists
    "(create-concepts ((c ?x) :percepts ((o ?x a))))",  # attribute without value
    "(create-skills ((s ?x) :percepts ((o ?x))))",     # neither subgoals nor actions
    "(create-concepts ((c ?x) :percepts ((o ?x)) :tests ((+ 1)) :tests ()))",
    "(frobnicate)",
    "(create-concepts ((c ?x) :percepts ((o ?x)) :tests ((abs 1 2))))",
    "(create-concepts ((c ?y) :percepts ((o ?x))))",   # head variable bound nowhere
])
def test_malformed_knowledge_is_a_located_error(text):
    """Every malformed clause raises an error of the family with file:line:col."""
    with pytest.raises((KnowledgeError, ParseError)) as e:
        load_text(text, "k.lisp")
    assert str(e.value).startswith("k.lisp:")
