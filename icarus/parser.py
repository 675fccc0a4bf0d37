"""S-expressions -> knowledge objects, with semantic checks at load time.

Layers: :mod:`icarus.sexpr` (syntax, :class:`ParseError`) -> this module (meaning,
:class:`KnowledgeError`). Every error names file:line:column and what was expected.
"""

from __future__ import annotations

from collections.abc import Iterable

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .errors import KnowledgeError, Pos
from .interp import FUNCTIONS, check_arity
from .sexpr import Atom, SExpr, SList, no_gc, read
from .terms import (
    V31,
    Call,
    Concept,
    Expr,
    Knowledge,
    Literal,
    PerceptPattern,
    Skill,
    Term,
    Var,
)

CONCEPT_KEYS = (":percepts", ":relations", ":tests")
STANFORD_SKILL_KEYS = (":percepts", ":start", ":requires", ":subgoals", ":actions")
V31_SKILL_KEYS = (":percepts", ":tests", ":conditions", ":effects", ":action", ":subskills")
SKILL_KEYS = STANFORD_SKILL_KEYS + V31_SKILL_KEYS[1:]
_V31_ONLY = frozenset(V31_SKILL_KEYS) - {":percepts"}
_STANFORD_ONLY = frozenset(STANFORD_SKILL_KEYS) - {":percepts"}
TOP_FORMS = ("create-concepts", "create-skills", "create-goals", "create-problems")
_UNSUPPORTED = {
    "create-constraints": " (goal and binding constraints of the iterative-sampling "
    "planner are not part of the ICARUS language read here)",
}


def parse_knowledge(text: str, file: str = "<string>") -> Knowledge:
    """Parse a knowledge file of ``(create-concepts ...)``, ``(create-skills ...)``,
    ``(create-goals LIT ...)`` and ``(create-problems (LIT ...) ...)`` forms, each clause
    checked on its own (the whole: :func:`icarus.knowledge.check_knowledge`)."""
    with no_gc():
        return _parse_forms(read(text, file))


def _parse_forms(forms: list[SExpr]) -> Knowledge:
    k = Knowledge()
    for form in forms:
        if not isinstance(form, SList) or not form.items or not _is_sym(form.items[0]):
            raise KnowledgeError(
                f"expected a top-level form ({' | '.join(TOP_FORMS)} ...)", form.pos
            )
        kind = form.items[0].value
        body = form.items[1:]
        if kind == "create-concepts":
            k = k.merge(Knowledge(concepts=tuple(parse_concept(c) for c in body)))
        elif kind == "create-skills":
            k = k.merge(Knowledge(skills=tuple(parse_skill(s) for s in body)))
        elif kind == "create-goals":
            k = k.merge(Knowledge(goals=tuple(
                parse_literal(g, "a goal", allow_not=True) for g in body)))
        elif kind == "create-problems":
            k = k.merge(Knowledge(problems=tuple(_problem(p) for p in body)))
        else:
            extra = _UNSUPPORTED.get(kind, "")
            raise KnowledgeError(
                f"unknown top-level form {kind!r}{extra}; expected one of: {', '.join(TOP_FORMS)}",
                form.items[0].pos,
            )
    return k


def parse_concepts(text: str, file: str = "<string>") -> tuple[Concept, ...]:
    """Bare concept clauses, as the paper's Table I prints them."""
    return tuple(parse_concept(f) for f in read(text, file))


def parse_skills(text: str, file: str = "<string>") -> tuple[Skill, ...]:
    """Bare skill clauses, as the paper's Table II prints them."""
    return tuple(parse_skill(f) for f in read(text, file))


def parse_goal(text: str, source: str = "<goal>") -> Literal:
    """One positive goal literal, ``(on a b)``."""
    return parse_literal(_one_form(text, source, "goal literal"), "a goal")


def parse_goals(text: str, source: str = "<goal>") -> tuple[Literal, ...]:
    """A goal as ICARUS states it: one literal ``(on a b)`` or ``(not (on ?any a))``, or
    a conjunction ``((on a b) (on b c))`` as in ``create-problems``; negated literals
    (with variables: no instance may hold) allowed."""
    form = _one_form(text, source, "goal")
    if isinstance(form, SList) and form.items and isinstance(form.items[0], SList):
        return _problem(form)
    return (parse_literal(form, "a goal", allow_not=True),)


def _one_form(text: str, source: str, what: str) -> SExpr:
    forms = read(text, source)
    if len(forms) != 1:
        pos = forms[1].pos if forms else Pos(source, 1, 1)
        raise KnowledgeError(f"expected exactly one {what}, got {len(forms)} forms", pos)
    return forms[0]


def _problem(form: SExpr) -> tuple[Literal, ...]:
    """One problem of ``create-problems``: a non-empty list of goal literals."""
    if not isinstance(form, SList) or not form.items or not all(
            isinstance(x, SList) for x in form.items):
        raise KnowledgeError(
            "expected a problem: a list of goal literals ((name arg ...) (not (name ...)) ...)",
            form.pos)
    return tuple(parse_literal(g, "a goal", allow_not=True) for g in form.items)


# -- clauses ---------------------------------------------------------------------------


def _fields(form: SExpr, what: str, keys: tuple[str, ...]) -> tuple[Literal, dict[str, SList]]:
    if not isinstance(form, SList) or not form.items:
        raise KnowledgeError(f"expected a {what} clause ((head ...) :key (...) ...)", form.pos)
    head = parse_literal(form.items[0], f"the {what} head")
    if head.negated:
        raise KnowledgeError(f"a {what} head cannot be negated", form.items[0].pos)
    for a in head.args:
        if not isinstance(a, Var) and what == "concept":
            raise KnowledgeError("concept head arguments must be variables", head.pos)
    fields: dict[str, SList] = {}
    rest = form.items[1:]
    i = 0
    while i < len(rest):
        key = rest[i]
        if not _is_sym(key) or key.value not in keys:
            shown = key.value if isinstance(key, Atom) else "a list"
            raise KnowledgeError(
                f"unknown {what} keyword {shown!r}; valid keywords: {', '.join(keys)}", key.pos
            )
        if key.value in fields:
            raise KnowledgeError(f"keyword {key.value} given twice", key.pos)
        if i + 1 >= len(rest) or not isinstance(rest[i + 1], SList):
            raise KnowledgeError(f"expected a list after {key.value}", key.pos)
        fields[key.value] = rest[i + 1]
        i += 2
    return head, fields


def parse_concept(form: SExpr) -> Concept:
    head, f = _fields(form, "concept", CONCEPT_KEYS)
    percepts = tuple(parse_percept(p) for p in _items(f, ":percepts"))
    relations = tuple(parse_literal(r, "a relation", allow_not=True) for r in _items(f, ":relations"))
    tests = tuple(parse_expr(t) for t in _items(f, ":tests"))
    c = Concept(head, percepts, relations, tests, form.pos)
    bound = _bound(c.percepts, (r for r in relations if not r.negated))
    for t in tests:
        _check_bound(t, bound, "a test")
    for r in relations:
        if r.negated:
            continue
    for v in head.vars():
        if v not in bound:
            raise KnowledgeError(
                f"head variable {v} is bound by no percept or relation of the concept", head.pos
            )
    return c


def parse_skill(form: SExpr) -> Skill:
    head, f = _fields(form, "skill", SKILL_KEYS)
    v31 = [k for k in f if k in _V31_ONLY]
    stanford = [k for k in f if k in _STANFORD_ONLY]
    if v31 and stanford:
        raise KnowledgeError(
            f"a skill is written in one dialect: {stanford[0]} (Stanford: :start :requires "
            f":subgoals :actions) and {v31[0]} (v3.1: :conditions :effects :tests :action "
            ":subskills) do not mix", form.pos)
    percepts = tuple(parse_percept(p) for p in _items(f, ":percepts"))
    if v31:
        return _v31_skill(form, head, f, percepts)
    start = tuple(parse_literal(x, "a start condition", allow_not=True) for x in _items(f, ":start"))
    requires = tuple(
        parse_literal(x, "a required condition", allow_not=True) for x in _items(f, ":requires")
    )
    subgoals = tuple(parse_literal(x, "a subgoal", allow_not=True) for x in _items(f, ":subgoals"))
    actions = tuple(_parse_action(a) for a in _items(f, ":actions"))
    if subgoals and actions:
        raise KnowledgeError("a skill has either :subgoals or :actions, not both", form.pos)
    if not subgoals and not actions:
        raise KnowledgeError(
            "a skill needs :subgoals or :actions (Stanford), or :action or :subskills (v3.1)",
            form.pos)
    s = Skill(head, percepts, start, requires, subgoals, actions, form.pos)
    bound = set(head.vars()) | _bound(percepts, (x for x in start + requires if not x.negated))
    for a in actions:
        _check_bound(a, bound, "an action")
    return s


def _v31_skill(form: SExpr, head: Literal, f: dict[str, SList], percepts) -> Skill:
    """``(name arg ...) :percepts :tests :conditions :effects`` and ``:action (*call ...)``
    or ``:subskills ((skill arg ...) ...)`` (empty: nothing left to do)."""
    if (":action" in f) == (":subskills" in f):
        raise KnowledgeError(
            "a v3.1 skill has either :action (one call) or :subskills (a list of skills)"
            + (", not both" if ":action" in f else ""), form.pos)
    conditions = tuple(
        parse_literal(x, "a condition", allow_not=True) for x in _items(f, ":conditions"))
    effects = tuple(parse_literal(x, "an effect", allow_not=True) for x in _items(f, ":effects"))
    tests = tuple(parse_expr(t) for t in _items(f, ":tests"))
    subskills = tuple(parse_literal(x, "a subskill") for x in _items(f, ":subskills"))
    actions = (_parse_action(f[":action"]),) if ":action" in f else ()
    bound = set(head.vars()) | _bound(percepts, (x for x in conditions if not x.negated))
    for t in tests:
        _check_bound(t, bound, "a test")
    for a in actions:
        _check_bound(a, bound, "an action")
    return Skill(head, percepts, conditions, (), (), actions, form.pos, effects=effects,
                 subskills=subskills, tests=tests, dialect=V31)


def _parse_action(form: SExpr) -> Call:
    if not isinstance(form, SList) or not form.items or not _is_sym(form.items[0]):
        raise KnowledgeError("expected an action (*name arg ...)", form.pos)
    name = form.items[0].value
    if not name.startswith("*"):
        raise KnowledgeError(f"action names start with '*', got {name!r}", form.items[0].pos)
    return Call(name, tuple(parse_expr(a) for a in form.items[1:]), form.pos)


# -- pieces ----------------------------------------------------------------------------


def parse_term(a: SExpr, what: str = "a term") -> Term:
    if not isinstance(a, Atom):
        raise KnowledgeError(f"expected {what} (a variable or a constant), got a list", a.pos)
    return _atom_term(a)


def _atom_term(a: Atom) -> Term:
    v = a.value
    if isinstance(v, str) and not a.quoted:
        if v.startswith("?"):
            if len(v) == 1:
                raise KnowledgeError("a variable needs a name after '?'", a.pos)
            return Var(v[1:])
    return v  # t and nil are symbols like any other


def parse_literal(form: SExpr, what: str, allow_not: bool = False) -> Literal:
    if not isinstance(form, SList) or not form.items or not _is_sym(form.items[0]):
        raise KnowledgeError(f"expected {what}: a list (name arg ...)", form.pos)
    pred = form.items[0].value
    if pred == "not":
        if not allow_not:
            raise KnowledgeError(f"{what} cannot be negated", form.pos)
        if len(form.items) != 2:
            raise KnowledgeError("(not ...) takes exactly one literal", form.pos)
        inner = parse_literal(form.items[1], what)
        return Literal(inner.pred, inner.args, True, form.pos)
    if pred.startswith("?") or pred.startswith("*"):
        raise KnowledgeError(f"expected a concept name, got {pred!r}", form.items[0].pos)
    return Literal(pred, tuple(parse_term(a, "an argument") for a in form.items[1:]), False, form.pos)


def parse_percept(form: SExpr) -> PerceptPattern:
    if not isinstance(form, SList) or len(form.items) < 2 or not _is_sym(form.items[0]):
        raise KnowledgeError("expected a percept pattern (type name attr value ...)", form.pos)
    ptype = form.items[0].value
    if ptype.startswith("?"):
        raise KnowledgeError(f"a percept type must be a symbol, got the variable {ptype}",
                             form.items[0].pos)
    name = parse_term(form.items[1], "the object name")
    rest = form.items[2:]
    if len(rest) % 2:
        raise KnowledgeError(
            f"percept ({ptype} ...) has an attribute without a value: expected attr value pairs",
            rest[-1].pos,
        )
    attrs = []
    for k, v in zip(rest[::2], rest[1::2], strict=True):
        if not _is_sym(k) or k.value.startswith("?"):
            raise KnowledgeError("expected an attribute name (a symbol)", k.pos)
        attrs.append((k.value, parse_term(v, f"the value of {k.value}")))
    return PerceptPattern(ptype, name, tuple(attrs), form.pos)


def parse_expr(form: SExpr) -> Expr:
    if isinstance(form, Atom):
        return _atom_term(form)
    if not form.items or not _is_sym(form.items[0]):
        raise KnowledgeError("expected an expression (function arg ...)", form.pos)
    fn = form.items[0].value
    if fn not in FUNCTIONS:
        raise KnowledgeError(
            f"unknown function {fn!r}; known functions: {' '.join(FUNCTIONS)}", form.items[0].pos
        )
    args = tuple(parse_expr(a) for a in form.items[1:])
    problem = check_arity(fn, len(args))
    if problem:
        raise KnowledgeError(problem, form.pos)
    return Call(fn, args, form.pos)


# -- checks ----------------------------------------------------------------------------


def _bound(percepts: Iterable[PerceptPattern], literals: Iterable[Literal]) -> set[Var]:
    out: set[Var] = set()
    for p in percepts:
        out.update(p.vars())
    for lit in literals:
        out.update(lit.vars())
    return out


def _check_bound(e: Expr, bound: set[Var], where: str) -> None:
    for v, pos in _expr_vars(e):
        if v not in bound:
            raise KnowledgeError(
                f"variable {v} in {where} is bound nowhere (not in the head, a percept or a "
                f"positive condition)",
                pos,
            )


def _expr_vars(e: Expr, pos: Pos | None = None):
    if isinstance(e, Var):
        yield e, pos
    elif isinstance(e, Call):
        for a in e.args:
            yield from _expr_vars(a, e.pos or pos)


def _items(fields: dict[str, SList], key: str) -> tuple[SExpr, ...]:
    return fields[key].items if key in fields else ()


def _is_sym(a: SExpr) -> bool:
    return isinstance(a, Atom) and a.is_symbol and not a.quoted
