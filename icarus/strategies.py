"""The solver variants: binding strategies registered by name.

A strategy decides how a decomposed goal's variables get their bindings, and whether the
solver works as the paper's extension does. The core registers two:

- ``original``: the published solver. The goal's variables are constants (an
  underspecified goal is unsatisfiable unless grounded up front); nothing is kept in place.
- ``extended``: the paper's Section III-B (:func:`icarus.bindings.select_extended`): the
  bindings that satisfy the most subgoals, objects of satisfied subgoals kept in place.

A domain registers its own (the blocks domain: ``optimal``) with :func:`register`;
:func:`get` of an unknown name lists the registered ones.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .bindings import Selection, select_extended
from .budget import Budget
from .domain import Domain
from .match import BeliefIndex, PerceptIndex
from .terms import Concept, Var


@dataclass(frozen=True)
class Request:
    """What a strategy is asked: bindings for ``concept``'s clause, ``initial`` ones kept."""

    concept: Concept
    initial: dict[Var, object]
    pi: PerceptIndex
    bi: BeliefIndex
    free: list[str]  # the domain's interchangeable objects, in instantiation order
    tol: float
    domain: Domain
    exclude: frozenset = frozenset()  # binding tuples already tried
    budget: Budget | None = None  # the cycle's work budget (icarus.budget)
    reserved: frozenset = frozenset()  # objects serving another goal: given to variables last


class Strategy:
    """The base of every strategy: the paper's extended selection, the extension on."""

    name: ClassVar[str] = ""
    # the goal's variables are constants (the published solver)
    constants: ClassVar[bool] = False
    # the paper's extension: an underspecified goal is decomposed before skill chaining,
    # objects of satisfied subgoals stay in place and are worked outward from, and a failed
    # subgoal gives up its parent's binding set
    anchored: ClassVar[bool] = True

    def select(self, req: Request) -> Selection:
        return select_extended(req.concept, req.initial, req.pi, req.bi, req.free, req.tol,
                               req.exclude, req.budget, req.domain.placements, req.reserved)


class Original(Strategy):
    name = "original"
    constants = True
    anchored = False


class Extended(Strategy):
    name = "extended"


_REGISTRY: dict[str, Strategy] = {}


def register(strategy: Strategy) -> Strategy:
    """Register ``strategy`` under its name; registering the same class again is a no-op,
    another class under a taken name a ValueError."""
    if not isinstance(strategy, Strategy) or not strategy.name:
        raise ValueError(f"not a named strategy: {strategy!r}")
    known = _REGISTRY.get(strategy.name)
    if known is not None and type(known) is not type(strategy):
        raise ValueError(f"solver variant {strategy.name!r} is already registered "
                         f"({type(known).__qualname__})")
    _REGISTRY.setdefault(strategy.name, strategy)
    return _REGISTRY[strategy.name]


def registered() -> tuple[str, ...]:
    return tuple(_REGISTRY)


def get(name: str) -> Strategy:
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown solver variant {name!r}; known: "
                         f"{', '.join(registered())}") from None


register(Original())
register(Extended())
