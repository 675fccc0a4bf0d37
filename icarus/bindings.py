"""Choosing bindings for an underspecified goal's subgoals (the paper's Section III-B).

``extended``: the binding sets that satisfy the most subgoals at once, consistent with the
goal (distinct objects, constants kept) and with the state (the satisfied subgoals form one
connected part of the goal; when the domain gives the goal a spatial shape, the
placement they imply is one the world allows: :class:`icarus.domain.Placer`). This is the paper's
"leave out 0, 1, 2, ... subgoals until a binding set exists": the connected sets of subgoals
that hold under one binding are grown outward through shared variables (each look-up after
the first constrained by a bound object), then tried largest first, so neither the n!/(n-k)!
bindings nor the 2^n subsets of subgoals are enumerated. The remaining variables are then
instantiated against the free objects. The objects bound by satisfied subgoals are the
*anchors*: the solver does not move them while it works on the goal.

The search is bounded like inference (:mod:`icarus.budget`): every belief it tries costs a
row, every binding set it holds :data:`~icarus.budget.SOLUTION_COST`, charged to the cycle's
budget; running out is an :class:`~icarus.budget.InferenceBudgetError` naming the concept.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .budget import SOLUTION_COST, Budget, OverBudget, budget_error, charge
from .domain import Placement, Placements
from .match import BeliefIndex, PerceptIndex
from .terms import Concept, Literal, Var
from .unparse import literal_text

MAX_RIVALS = 200  # consistent binding sets kept as alternatives
MAX_ORIGINS = 20  # placements tried as alternatives when nothing holds yet


@dataclass(frozen=True, slots=True)
class BindingSet:
    bindings: tuple[tuple[Var, object], ...]  # every object variable of the clause, by name
    satisfied: tuple[int, ...]  # subgoals that hold under these bindings
    left_out: tuple[int, ...]
    anchors: tuple[str, ...] = ()  # objects that stay where they are
    # the variables in the order their objects are to be put in place (() when the domain
    # gives none): the solver works on the subgoals in that order
    order: tuple[Var, ...] = ()
    # False: ``order`` is only the domain's preference (any order works): the solver tries
    # the subgoals in it first, and goes on to another when one cannot be worked on
    strict: bool = True

    def as_dict(self) -> dict[Var, object]:
        return dict(self.bindings)

    def to_json(self) -> dict:
        return {
            "bindings": {f"?{v.name}": val for v, val in self.bindings},
            "satisfied": list(self.satisfied),
            "left_out": list(self.left_out),
            "anchors": list(self.anchors),
        }


@dataclass(frozen=True, slots=True)
class Selection:
    chosen: BindingSet | None
    rivals: tuple[BindingSet, ...]
    reason: str = ""


def clause_objects(concept: Concept) -> dict[Var, str]:
    """Variable -> percept type, for the clause's percept patterns ``(block ?b1)``."""
    return {p.name: p.type for p in concept.percepts if isinstance(p.name, Var)}


def subgoals_of(concept: Concept) -> list[Literal]:
    return [r for r in concept.relations if not r.negated]


def bounded(search, concept: Concept, budget: Budget | None, *args) -> Selection:
    """Run a binding search ``search(concept, *args, budget)`` within ``budget`` (the cycle's;
    a fresh default one if None): running out raises the error naming the concept."""
    budget = Budget() if budget is None else budget
    try:
        return search(concept, *args, budget)
    except OverBudget:
        raise budget_error(f"binding sets for concept {literal_text(concept.head)}",
                           concept.pos, budget) from None


def select_extended(
    concept: Concept,
    initial: dict[Var, object],
    pi: PerceptIndex,
    bi: BeliefIndex,
    free_order: Sequence[str],
    tol: float,
    exclude: frozenset = frozenset(),
    budget: Budget | None = None,
    placements: Placements | None = None,
    reserved: frozenset = frozenset(),
) -> Selection:
    """``exclude``: binding tuples already tried (backtracking); the search then finds the
    best of the rest, leaving out more subgoals if it must. ``budget``: the cycle's work
    budget (see the module's note). ``placements``: the domain's oracle
    (:attr:`icarus.domain.Domain.placements`), None for no spatial shapes. ``reserved``:
    objects that serve another goal already; free variables get them last."""
    return bounded(_select_extended, concept, budget, initial, pi, bi, free_order, tol, exclude,
                   placements, reserved)


def _select_extended(concept, initial, pi, bi, free_order, tol, exclude, placements, reserved,
                     budget) -> Selection:
    subgoals = subgoals_of(concept)
    types = clause_objects(concept)
    placer = placements(concept, pi, tol) if placements is not None else None
    cells = placer.variables if placer is not None else None
    n = len(subgoals)
    found: list[BindingSet] = []

    def accept(b: dict, sat: tuple[int, ...]) -> list[BindingSet]:
        if not _connected(subgoals, sat):
            return []
        if placer is None:
            full = _fill(concept, b, types, pi, free_order, reserved)
            if full is None:
                return []
            anchors = sorted({b[v] for i in sat for v in subgoals[i].vars()})
            return [_binding_set(concept, full, sat, n, anchors)]
        fixed = {v: o for v, o in b.items() if v in cells}
        anchored = {v: fixed[v] for i in sat for v in subgoals[i].vars()}
        if anchored:
            v0 = min(anchored, key=lambda v: v.name)
            origins = [(v0, anchored[v0])]
        else:  # nothing holds yet: anchor the shape on one free object that stays
            origins = [
                (v, o) for v in _var_order(concept) if v in cells and v not in fixed
                for o in free_order if placer.locates(o) and o not in fixed.values()
            ]
        out = []
        for v0, o0 in origins:
            charge(budget, len(cells))
            fx = dict(fixed)
            fx[v0] = o0
            p = placer.anchored(v0, o0, fx)
            if p is None:
                continue
            bs = bind_placement(concept, fx, p, free_order, sat, pi)
            if bs is not None:
                out.append(bs)
                if len(out) >= MAX_ORIGINS:
                    break
        return out

    leaves = _connected_matches(subgoals, initial, bi, pi, types, budget)
    for size in sorted({len(sat) for sat, _, _ in leaves}, reverse=True):
        group = [x for x in leaves if len(x[0]) == size]
        group.sort(key=lambda x: _dfs_key(subgoals, initial, bi, x[2], budget))
        for sat, b, _ in group:
            charge(budget)
            found.extend(x for x in accept(b, sat) if x.bindings not in exclude)
            if len(found) >= MAX_RIVALS:
                break
        if found:
            break
    if not found:  # nothing holds (or nothing that holds fits): place the shape afresh
        found.extend(x for x in accept(dict(initial), ()) if x.bindings not in exclude)
    if not found:
        return Selection(None, (), "no binding set is consistent with the goal and the state")
    return Selection(found[0], tuple(found[1:]))


def _connected_matches(subgoals, initial: dict, bi: BeliefIndex, pi: PerceptIndex, types: dict,
                       budget: Budget):
    """Every connected set of subgoals (sharing variables) that holds together under one
    binding of its variables (distinct objects of the right type, ``initial`` kept), as
    ``(satisfied indices, bindings, subgoal -> fact)``. Grown outward from each set's lowest
    subgoal through subgoals that share a variable with it, so every look-up after the
    first is constrained by a bound variable and disconnected combinations are never
    built (searching all subsets and filtering is exponential in the letter's size). Each
    belief tried costs a row of ``budget``, each match kept a solution's worth."""
    n = len(subgoals)
    var_sets = [set(g.vars()) for g in subgoals]
    adj = [{j for j in range(n) if j != i and var_sets[i] & var_sets[j]} for i in range(n)]

    def bind(k: int, fact: tuple, b: dict, used: set) -> list[Var] | None:
        return _bind(subgoals[k], fact, b, used, types, pi)

    out: list[tuple[tuple[int, ...], dict, dict]] = []

    def grow(sat: list[int], excluded: set, b: dict, used: set, chosen: dict) -> None:
        frontier = sorted({j for i in sat for j in adj[i]} - set(sat) - excluded)
        if not frontier:
            charge(budget, SOLUTION_COST)
            out.append((tuple(sorted(sat)), dict(b), dict(chosen)))
            return
        v = frontier[0]
        for fact in _facts(subgoals[v], b, bi):
            charge(budget)
            added = bind(v, fact, b, used)
            if added is None:
                continue
            sat.append(v)
            chosen[v] = fact
            grow(sat, excluded, b, used, chosen)
            sat.pop()
            del chosen[v]
            for x in added:
                used.discard(b.pop(x))
        excluded.add(v)
        grow(sat, excluded, b, used, chosen)
        excluded.discard(v)

    b0, used0 = dict(initial), set(initial.values())
    for s in range(n):
        for fact in _facts(subgoals[s], b0, bi):
            charge(budget)
            added = bind(s, fact, b0, used0)
            if added is None:
                continue
            grow([s], set(range(s)), b0, used0, {s: fact})
            for x in added:
                used0.discard(b0.pop(x))
    return out


def _bind(lit: Literal, fact: tuple, b: dict, used: set, types: dict,
          pi: PerceptIndex) -> list[Var] | None:
    """Extend ``b`` (and ``used``, the objects bound) so that ``lit`` matches ``fact``: a new
    variable takes a distinct object of its type. The variables added, or None (``b`` and
    ``used`` as they were) if ``fact`` does not fit."""
    added: list[Var] = []
    for a, v in zip(lit.args, fact, strict=True):
        if isinstance(a, Var):
            if a in b:
                ok = b[a] == v
            else:
                ok = v not in used and (a not in types or (types[a], v) in pi.by_name)
                if ok:
                    b[a] = v
                    used.add(v)
                    added.append(a)
        else:
            ok = a == v
        if not ok:
            for x in added:
                used.discard(b.pop(x))
            return None
    return added


def _facts(lit: Literal, b: dict, bi: BeliefIndex):
    """The beliefs matching ``lit`` on its constants and bound variables."""
    mask = tuple(i for i, a in enumerate(lit.args) if not isinstance(a, Var) or a in b)
    return bi.lookup(lit.pred, mask, tuple(b.get(lit.args[i], lit.args[i]) for i in mask))


def _dfs_key(subgoals, initial: dict, bi: BeliefIndex, chosen: dict[int, tuple],
             budget: Budget) -> tuple:
    """Orders matches as a depth-first search over the subgoals in clause order (facts in
    look-up order before leaving a subgoal out) would meet them."""
    b, key = dict(initial), []
    for k, lit in enumerate(subgoals):
        if k in chosen:
            facts = list(_facts(lit, b, bi))
            charge(budget, len(facts))
            key.append((0, facts.index(chosen[k])))
            for a, v in zip(lit.args, chosen[k], strict=True):
                if isinstance(a, Var):
                    b[a] = v
        else:
            key.append((1, 0))
    return tuple(key)


def bind_placement(
    concept: Concept, fixed: dict, p: Placement, free_order: Sequence[str],
    sat: tuple[int, ...] | None = None, pi: PerceptIndex | None = None,
) -> BindingSet | None:
    """Bindings for a placement: objects in place keep their cells, objects it moves into
    cells (strays) go there, the rest are free objects."""
    b: dict[Var, object] = dict(fixed)
    b.update(dict(p.in_place))
    b.update(dict(p.movers))
    anchors = sorted(o for _, o in p.in_place)
    types = clause_objects(concept)
    first = getattr(p, "first", ())
    if first:  # the placement's preferred objects first, the others in the domain's order
        free_order = [o for o in first if o in free_order] + \
            [o for o in free_order if o not in first]
    full = _fill(concept, b, types, pi, free_order, order=tuple(p.fill))
    if full is None:
        return None
    subgoals = subgoals_of(concept)
    stay = set(anchors)
    if sat is None:
        sat = tuple(i for i, r in enumerate(subgoals) if all(full[a] in stay for a in r.vars()))
    return _binding_set(concept, full, sat, len(subgoals), anchors, tuple(p.fill),
                        getattr(p, "ordered", True))


def _binding_set(concept, full, sat, n, anchors, order=(), strict=True) -> BindingSet:
    vars_ = sorted(set(clause_objects(concept)) | set(concept.head.vars()), key=lambda v: v.name)
    left = tuple(i for i in range(n) if i not in sat)
    return BindingSet(tuple((v, full[v]) for v in vars_ if v in full), tuple(sat), left,
                      tuple(anchors), order, strict)


def _fill(concept, b: dict, types, pi: PerceptIndex | None, free_order: Sequence[str],
          reserved: frozenset = frozenset(), order: Sequence[Var] = ()) -> dict | None:
    """Bind the remaining object variables to free objects of their type: the domain's
    interchangeable objects in ``free_order``, objects of other types by name; the
    ``reserved`` ones (serving another goal) after all the others. The variables in ``order``
    (the order the solver fills them in) get theirs first, then the rest in clause order."""
    full = dict(b)
    used = set(full.values())
    pools: dict[str, list[str]] = {}
    for v in [*order, *(u for u in _var_order(concept) if u not in order)]:
        if v in full or v not in types:
            continue
        t = types[v]
        if t not in pools:
            pools[t] = sorted(_pool(t, pi, free_order, used), key=lambda o: o in reserved)
        if not pools[t]:
            return None
        full[v] = pools[t].pop(0)
        used.add(full[v])
    return full


def _pool(t: str, pi: PerceptIndex | None, free_order: Sequence[str], used: set) -> list[str]:
    """Unused objects of type ``t``: those in ``free_order`` in its order, else by name."""
    if pi is None:
        return [o for o in free_order if o not in used]
    ranked = [o for o in free_order if o not in used and (t, o) in pi.by_name]
    if ranked:
        return ranked
    return [o for o in sorted({p.name for p in pi.percepts if p.type == t}) if o not in used]


def _connected(subgoals: Sequence[Literal], sat: tuple[int, ...]) -> bool:
    if len(sat) <= 1:
        return True
    seen, frontier = {sat[0]}, [sat[0]]
    while frontier:
        i = frontier.pop()
        vi = set(subgoals[i].vars())
        for j in sat:
            if j not in seen and vi & set(subgoals[j].vars()):
                seen.add(j)
                frontier.append(j)
    return len(seen) == len(sat)


def _var_order(concept: Concept) -> list[Var]:
    seen: dict[Var, None] = {}
    for v in list(concept.head.vars()) + [v for r in concept.relations for v in r.vars()]:
        seen.setdefault(v)
    for p in concept.percepts:
        for v in p.vars():
            seen.setdefault(v)
    return list(seen)
