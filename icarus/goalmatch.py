"""Whether a goal literal holds in the beliefs, by which belief, and how a skill head unifies
with it: the matching the executor, the solver and learning share."""

from __future__ import annotations

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .indexes import BeliefIndex
from .terms import Literal, Var


def unify_head(head: Literal, goal: Literal) -> dict[Var, object] | None:
    """Bindings of the head's variables to the goal's constants, or None if they clash.
    Goal variables stay unbound, for matching to bind."""
    if head.arity != goal.arity:
        return None
    b: dict[Var, object] = {}
    for h, g in zip(head.args, goal.args, strict=True):
        if isinstance(g, Var):
            continue
        if isinstance(h, Var):
            if b.setdefault(h, g) != g:
                return None
        elif h != g:
            return None
    return b


def holds(goal: Literal, bi: BeliefIndex) -> bool:
    """Whether some belief matches ``goal`` (its variables existential)."""
    result = witness(goal, bi) is not None
    return (not result) if goal.negated else result


def witness(goal: Literal, bi: BeliefIndex) -> tuple | None:
    """The first belief (in sorted order) by which a positive ``goal`` holds, or None."""
    mask = tuple(i for i, a in enumerate(goal.args) if not isinstance(a, Var))
    key = tuple(goal.args[i] for i in mask)
    return next((f for f in bi.lookup(goal.pred, mask, key) if _consistent(goal.args, f)), None)


def _consistent(args, fact) -> bool:
    seen: dict[Var, object] = {}
    for a, v in zip(args, fact, strict=False):
        if isinstance(a, Var):
            if seen.setdefault(a, v) != v:
                return False
    return len(args) == len(fact)
