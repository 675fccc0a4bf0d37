"""Knowledge objects: frozen, hashable, tuples not lists. Positions never affect equality."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .errors import Pos
from .sexpr import atom_value

Const = str | int | float  # a symbol (a lower-case str, t and nil among them) or a number

STANFORD = "stanford"  # skills indexed by the concept they achieve: :start :subgoals :actions
V31 = "v3.1"  # operator-named skills: :conditions :effects :action | :subskills


def lisp_value(v):
    """A world's value as the language sees it: Python ``None``/``False`` are the symbol
    ``nil``, ``True`` is ``t``; anything else is itself. (So a world may report ``None``
    for nil, and no Python bool ever equals a number: ``True == 1`` in Python.)"""
    if v is None or v is False:
        return "nil"
    if v is True:
        return "t"
    return v


@dataclass(frozen=True, slots=True, order=True)
class Var:
    """A variable, ``?name`` in the syntax (``name`` is stored without the ``?``)."""

    name: str

    def __str__(self) -> str:
        return "?" + self.name


def canonical_bindings(b) -> tuple:
    """A binding (variable -> value) in its one canonical form: its items sorted by the
    variable's name (hashable, the same whatever order the binding was built in)."""
    return tuple(sorted(b.items(), key=lambda kv: kv[0].name))


Term = Var | Const


@dataclass(frozen=True, slots=True)
class Call:
    """A function application in ``:tests`` or an action argument: ``(+ ?x 1)``."""

    fn: str
    args: tuple[Expr, ...]
    pos: Pos | None = field(default=None, compare=False, hash=False)


Expr = Call | Var | Const


def expr_vars(e: Expr) -> Iterator[Var]:
    """The variables of an expression, in order (repeats included)."""
    if isinstance(e, Var):
        yield e
    elif isinstance(e, Call):
        for a in e.args:
            yield from expr_vars(a)


@dataclass(frozen=True, slots=True)
class Literal:
    """A concept instance or pattern: ``(next-on-x-axis ?a ?b)``; ``negated`` for ``(not ...)``."""

    pred: str
    args: tuple[Term, ...]
    negated: bool = False
    pos: Pos | None = field(default=None, compare=False, hash=False)

    @property
    def arity(self) -> int:
        return len(self.args)

    def vars(self) -> tuple[Var, ...]:
        return tuple(a for a in self.args if isinstance(a, Var))

    def positive(self) -> Literal:
        return Literal(self.pred, self.args, False, self.pos)

    def __str__(self) -> str:
        return literal_text(self)


@dataclass(frozen=True, slots=True)
class PerceptPattern:
    """``(block ?b x ?x width ?w)``: matches a percept by type and name, attributes by name."""

    type: str
    name: Term
    attrs: tuple[tuple[str, Term], ...] = ()
    pos: Pos | None = field(default=None, compare=False, hash=False)

    def vars(self) -> tuple[Var, ...]:
        out = [self.name] if isinstance(self.name, Var) else []
        out += [t for _, t in self.attrs if isinstance(t, Var)]
        return tuple(out)


@dataclass(frozen=True, slots=True)
class Concept:
    head: Literal
    percepts: tuple[PerceptPattern, ...] = ()
    relations: tuple[Literal, ...] = ()
    tests: tuple[Expr, ...] = ()
    pos: Pos | None = field(default=None, compare=False, hash=False)


@dataclass(frozen=True, slots=True)
class Skill:
    """A skill clause of either dialect.

    Stanford (``dialect == STANFORD``): the head is the concept the skill achieves;
    ``start``/``requires`` are its conditions; ``subgoals`` (concept goals, in order) or
    ``actions``. v3.1 (``dialect == V31``): the head names an operator, ``(move ?disk ?from
    ?to)``; ``:conditions`` are kept in ``start``, ``:tests`` in ``tests``, ``:effects``
    (positive and negated literals) in ``effects``, ``:action`` as the one call of
    ``actions``, ``:subskills`` (calls of v3.1 skills, in order) in ``subskills``.
    """

    head: Literal
    percepts: tuple[PerceptPattern, ...] = ()
    start: tuple[Literal, ...] = ()
    requires: tuple[Literal, ...] = ()
    subgoals: tuple[Literal, ...] = ()
    actions: tuple[Call, ...] = ()
    pos: Pos | None = field(default=None, compare=False, hash=False)
    effects: tuple[Literal, ...] = ()
    subskills: tuple[Literal, ...] = ()
    tests: tuple[Expr, ...] = ()
    dialect: str = STANFORD

    @property
    def primitive(self) -> bool:
        return bool(self.actions)

    @property
    def adds(self) -> tuple[Literal, ...]:
        """The positive effects: what the skill makes true."""
        return tuple(e for e in self.effects if not e.negated)

    @property
    def deletes(self) -> tuple[Literal, ...]:
        """The negated effects, as positive literals: what the skill makes false."""
        return tuple(e.positive() for e in self.effects if e.negated)

    @property
    def achieves(self) -> tuple[Literal, ...]:
        """The literals a goal is matched against to retrieve this skill: the head of a
        Stanford skill, the positive effects of a v3.1 skill."""
        return (self.head,) if self.dialect == STANFORD else self.adds


@dataclass(frozen=True, slots=True)
class Knowledge:
    concepts: tuple[Concept, ...] = ()
    skills: tuple[Skill, ...] = ()
    goals: tuple[Literal, ...] = ()  # create-goals: each literal a top-level goal
    problems: tuple[tuple[Literal, ...], ...] = ()  # create-problems: goal conjunctions

    def merge(self, other: Knowledge) -> Knowledge:
        return Knowledge(
            self.concepts + other.concepts, self.skills + other.skills,
            self.goals + other.goals, self.problems + other.problems,
        )

    def skills_achieving(self, goal: Literal) -> tuple[Skill, ...]:
        """Skills that may achieve ``goal``: those with a literal of its predicate and arity
        among what they achieve, or for a negated goal among what they delete."""
        out = []
        for s in self.skills:
            pool = s.deletes if goal.negated else s.achieves
            if any(x.pred == goal.pred and x.arity == goal.arity for x in pool):
                out.append(s)
        return tuple(out)


# -- text in the knowledge syntax (icarus.unparse prints whole knowledge) -------------------
def term_text(t) -> str:
    if isinstance(t, Var):
        return str(t)
    if t is None:
        return "nil"
    if t is True:
        return "t"
    if t is False:
        return "nil"
    if isinstance(t, float):
        return repr(t)
    if isinstance(t, str) and _needs_quote(t):
        return "'" + t
    return str(t)


def _needs_quote(s: str) -> bool:
    try:
        plain = atom_value(s) == s
    except ValueError:  # reads as a number out of range
        plain = False
    return s.startswith("?") or not plain


def literal_text(lit: Literal) -> str:
    inner = "(" + " ".join([lit.pred, *(term_text(a) for a in lit.args)]) + ")"
    return f"(not {inner})" if lit.negated else inner
