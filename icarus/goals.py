"""Goals as ICARUS states them: a conjunction of literals, positive or negated.

A positive goal's variables are existential (some instance must hold); a negated goal's
variables are universal: ``(not (on ?any a))`` holds when no instance of ``(on ?any a)``
does. A negated literal is achieved by a skill that deletes it (:mod:`icarus.execute`) or
by achieving a concept whose definition excludes it (:func:`excluders`).
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Mapping, Sequence

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .bindings import clause_objects
from .domain import Domain
from .match import BeliefIndex, PerceptIndex, substitute
from .terms import Concept, Literal, Var
from .unparse import literal_text


def as_goals(goal: Literal | Sequence[Literal] | None, fallback: Sequence[Literal] = ()
             ) -> tuple[Literal, ...]:
    """A goal argument as a conjunction: one literal, a sequence of them, or (None) the
    knowledge's own goals (``create-goals``)."""
    if goal is None:
        goals = tuple(fallback)
    elif isinstance(goal, Literal):
        goals = (goal,)
    else:
        goals = tuple(goal)
    if not goals or not all(isinstance(g, Literal) for g in goals):
        raise ValueError("a goal is one literal or a list of literals; none was given "
                         "(and the knowledge states no create-goals)")
    return tuple(dict.fromkeys(goals))


def goals_text(goals: Iterable[Literal]) -> str:
    """``((on a b) (on b c))``: the conjunction as ``create-problems`` writes it."""
    return "(" + " ".join(literal_text(g) for g in goals) + ")"


def universal_vars(c: Concept) -> set[Var]:
    """The variables of a clause that occur only inside its negated relations."""
    bound = set(c.head.vars())
    for p in c.percepts:
        bound.update(p.vars())
    for r in c.relations:
        if not r.negated:
            bound.update(r.vars())
    return {v for r in c.relations if r.negated for v in r.vars() if v not in bound}


def excluders(goal: Literal, concepts: Mapping[str, Sequence[Concept]]) -> list[Literal]:
    """Concept instances whose definition excludes every instance of the negated ``goal``:
    a clause with a relation ``(not P)`` where ``P`` covers the goal's literal (its
    variables the clause's universal ones, its constants bound through the head)."""
    if not goal.negated:
        return []
    out: list[Literal] = []
    for clauses in concepts.values():
        for c in clauses:
            univ = universal_vars(c)
            for r in c.relations:
                if r.negated and r.pred == goal.pred and r.arity == goal.arity:
                    b = _cover(r, goal, univ, set(c.head.vars()))
                    if b is not None:
                        lit = substitute(c.head, b)
                        if lit not in out:
                            out.append(lit)
    return out


def _cover(r: Literal, goal: Literal, univ: set[Var], head: set[Var]) -> dict | None:
    """Bindings of the clause's head variables under which ``(not r)`` implies the goal:
    each of the goal's variables (any value) meets a universal variable of the clause; each
    of its constants a universal variable, a head variable (bound to it) or itself."""
    m: dict[Var, object] = {}
    for ra, ga in zip(r.args, goal.args, strict=True):
        if isinstance(ra, Var):
            if ra not in univ and (ra not in head or isinstance(ga, Var)):
                return None
            if m.setdefault(ra, ga) != ga:
                return None
        elif isinstance(ga, Var) or ra != ga:
            return None
    goal_vars = [ga for ga in m.values() if isinstance(ga, Var)]
    if len(set(goal_vars)) != len(goal_vars):  # one goal variable, two clause variables
        return None
    return {v: x for v, x in m.items() if v in head}


def ground(goal: Literal, concepts: Iterable[Concept], pi: PerceptIndex, bi: BeliefIndex,
           domain: Domain, shuffle_seed: int | None = None) -> tuple[Literal, dict[Var, object]]:
    """Bind the goal's variables up front (the published solver's grounding): objects of
    each type in name order (or, with ``shuffle_seed``, a seeded shuffle), those without the
    domain's ``preferred`` belief last; a variable of no percept type gets an object of the
    domain's first interchangeable type. Returns the grounded goal and the bindings."""
    types = {}  # goal variable -> percept type, from the goal concept's first clause
    c = next((c for c in concepts if c.head.pred == goal.pred), None)
    if c is not None:
        objects = clause_objects(c)
        for h, g in zip(c.head.args, goal.args, strict=True):
            if isinstance(g, Var) and h in objects:
                types[g] = objects[h]
    used = {a for a in goal.args if not isinstance(a, Var)}
    reach = {a[0] for a in bi.facts.get(domain.preferred, ())}
    default = domain.objects[0] if domain.objects else ""
    pool: dict[str, list[str]] = {}
    for p in pi.percepts:
        if p.name not in used:
            pool.setdefault(p.type, []).append(p.name)
    for names in pool.values():
        names.sort()
        if shuffle_seed is not None:
            random.Random(shuffle_seed).shuffle(names)
        names.sort(key=lambda n: n not in reach)  # stable: keeps the order otherwise
    b: dict[Var, object] = {}
    for v in dict.fromkeys(goal.vars()):
        names = pool.get(types.get(v, default), [])
        if names:
            b[v] = names.pop(0)
    return substitute(goal, b), b
