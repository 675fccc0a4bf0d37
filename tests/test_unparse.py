"""unparse prints knowledge back in the same syntax: parse(unparse(k)) == k."""

from hypothesis import given, settings
from hypothesis import strategies as st

from icarus.knowledge import load_knowledge
from icarus.parser import parse_knowledge
from icarus.terms import Call, Concept, Knowledge, Literal, PerceptPattern, Skill, Var
from icarus.unparse import unparse
from tests.core_helpers import DEFAULT

names = st.sampled_from(["a", "b", "block", "next-on-x-axis", "g-right", "t", "nil", "x1", "?q"])
var = st.builds(Var, st.sampled_from(["x", "y", "block1", "w"]))
const = st.one_of(
    names, st.integers(-5, 5), st.floats(-2, 2, allow_nan=False).map(lambda f: round(f, 3)),
    st.just("t"), st.just("nil"),  # t and nil are symbols of the language
)
term = st.one_of(var, const)
pred = st.sampled_from(["on", "next-on-x-axis", "free", "holding"])
lit = st.builds(Literal, pred, st.lists(term, max_size=3).map(tuple))
neg_lit = st.builds(Literal, pred, st.lists(term, max_size=3).map(tuple), st.booleans())
pattern = st.builds(
    PerceptPattern, st.sampled_from(["block", "gripper"]), term,
    st.lists(st.tuples(st.sampled_from(["x", "y", "status"]), term), max_size=3).map(tuple),
)
ARITY = {"+": 3, "-": 2, "<=": 2, "equal": 2, "and": 2, "not": 1, "abs": 1}
expr = st.recursive(
    term, lambda inner: st.sampled_from(sorted(ARITY)).flatmap(
        lambda fn: st.lists(inner, min_size=ARITY[fn], max_size=ARITY[fn]).map(
            lambda args, fn=fn: Call(fn, tuple(args)))), max_leaves=5)
call = st.builds(Call, st.sampled_from(["*grasp", "*release"]), st.lists(expr, max_size=4).map(tuple))
concept = st.builds(
    Concept, lit, st.lists(pattern, max_size=3).map(tuple), st.lists(neg_lit, max_size=3).map(tuple),
    st.lists(expr, max_size=2).map(tuple))
skill = st.builds(
    Skill, lit, st.lists(pattern, max_size=2).map(tuple), st.lists(neg_lit, max_size=2).map(tuple),
    st.lists(neg_lit, max_size=2).map(tuple), st.lists(lit, max_size=2).map(tuple),
    st.lists(call, max_size=2).map(tuple))
knowledge = st.builds(
    Knowledge, st.lists(concept, max_size=3).map(tuple), st.lists(skill, max_size=3).map(tuple),
    st.lists(lit, max_size=2).map(tuple))


def _fix(k: Knowledge) -> Knowledge:
    # The syntax allows only one of :subgoals / :actions; concept heads are variables.
    skills = tuple(Skill(s.head, s.percepts, s.start, s.requires, s.subgoals, () if s.subgoals
                         else (s.actions or (Call("*go", ()),))) for s in k.skills)
    concepts = tuple(
        Concept(h, c.percepts + tuple(PerceptPattern("o", v) for v in h.args), c.relations, c.tests)
        for c in k.concepts
        for h in [Literal(c.head.pred, tuple(a for a in c.head.args if isinstance(a, Var)))]
    )
    return Knowledge(concepts, skills, k.goals)


def _syntax_only(text: str) -> Knowledge:
    # Round trip at the object layer: whether variables are bound is not the point here.
    import icarus.parser as p

    saved = p._check_bound
    p._check_bound = lambda *a: None
    try:
        return parse_knowledge(text, "rt")
    finally:
        p._check_bound = saved


@settings(max_examples=120, deadline=None)
@given(k=knowledge)
def test_parse_unparse_round_trip(k):
    """Any knowledge object survives unparse -> parse unchanged."""
    k = _fix(k)
    assert _syntax_only(unparse(k)) == k


def test_shipped_knowledge_round_trips():
    """The shipped knowledge files print back to equal knowledge."""
    k = load_knowledge(DEFAULT)
    assert parse_knowledge(unparse(k), "rt") == k
