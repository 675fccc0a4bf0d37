"""S-expressions -> knowledge objects, with semantic checks at load time.

Layers: :mod:`icarus.sexpr` (syntax, :class:`ParseError`) -> this module (meaning,
:class:`KnowledgeError`). Every error names file:line:column and what was expected.
"""

from __future__ import annotations

from collections.abc import Iterable

from .errors import KnowledgeError, Pos
from .interp import FUNCTIONS, check_arity
from .sexpr import Atom, SExpr, SList, read
from .terms import Call, Concept, Expr, Knowledge, Literal, PerceptPattern, Skill, Term, Var

CONCEPT_KEYS = (":percepts", ":relations", ":tests")
SKILL_KEYS = (":percepts", ":start", ":requires", ":subgoals", ":actions")
TOP_FORMS = ("create-concepts", "create-skills", "create-goals")


def parse_knowledge(text: str, file: str = "<string>") -> Knowledge:
    """Parse a knowledge file of ``(create-concepts ...)``, ``(create-skills ...)`` and
    ``(create-goals ...)`` forms and check it on its own (see :func:`check_knowledge`)."""
    k = Knowledge()
    for form in read(text, file):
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
            k = k.merge(Knowledge(goals=tuple(parse_literal(g, "a goal") for g in body)))
        else:
            raise KnowledgeError(
                f"unknown top-level form {kind!r}; expected one of: {', '.join(TOP_FORMS)}",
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
    forms = read(text, source)
    if len(forms) != 1:
        pos = forms[1].pos if forms else Pos(source, 1, 1)
        raise KnowledgeError(f"expected exactly one goal literal, got {len(forms)} forms", pos)
    return parse_literal(forms[0], "a goal")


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
    percepts = tuple(parse_percept(p) for p in _items(f, ":percepts"))
    start = tuple(parse_literal(x, "a start condition", allow_not=True) for x in _items(f, ":start"))
    requires = tuple(
        parse_literal(x, "a required condition", allow_not=True) for x in _items(f, ":requires")
    )
    subgoals = tuple(parse_literal(x, "a subgoal", allow_not=True) for x in _items(f, ":subgoals"))
    actions = tuple(_parse_action(a) for a in _items(f, ":actions"))
    if subgoals and actions:
        raise KnowledgeError("a skill has either :subgoals or :actions, not both", form.pos)
    if not subgoals and not actions:
        raise KnowledgeError("a skill needs :subgoals or :actions", form.pos)
    s = Skill(head, percepts, start, requires, subgoals, actions, form.pos)
    bound = set(head.vars()) | _bound(percepts, (x for x in start + requires if not x.negated))
    for a in actions:
        _check_bound(a, bound, "an action")
    return s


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
        if v == "t":
            return True
        if v == "nil":
            return None
    return v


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
