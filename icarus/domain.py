"""What the architecture may ask of a domain: one small declared interface.

ICARUS knows no domain. A domain is knowledge, a world implementing
:class:`icarus.env.Environment` and problems; what the problem solver and the agent may use
beyond those is declared here, in a :class:`Domain` the agent is given:

- ``objects``: the percept types of interchangeable objects, given to a goal's free
  variables (in :meth:`Domain.instantiation_order`);
- ``free``: a one-argument belief marking an object free to use (such objects come first);
- ``preferred``: a one-argument belief marking an object preferable, e.g. within reach
  (objects without it come last);
- ``placements``: an optional feasibility oracle for goals with a spatial shape
  (:class:`Placer`): the extended solver then only chooses bindings the world can build;
- ``moves``: the action names that count as a move (None: every action that succeeds);
- ``tolerance``: how far apart two numbers may be and still be equal (0: exactly).

:data:`NEUTRAL` declares none of it and runs with the paper's extended solver. A domain may
also register binding strategies of its own (:mod:`icarus.strategies`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from typing import Protocol

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .match import BeliefIndex, PerceptIndex
from .terms import Concept, Var


class Placement(Protocol):
    """A feasible placement of a goal's shape: the variables whose cells an object already
    fills (those objects stay where they are), those whose cells an object is moved into
    (one in the way, which must move anyway), and the order the empty cells must be filled
    in when only one order works, or the one the domain prefers when any does (``ordered``
    false), or () when it has none."""

    in_place: tuple[tuple[Var, str], ...]
    movers: tuple[tuple[Var, str], ...]
    fill: tuple[Var, ...]  # the empty cells' variables in the order to fill them, or ()
    # optional (getattr, default True): False when ``fill`` is only the order the domain
    # prefers and any other works too (the solver then tries it first, not only it)
    ordered: bool
    # optional (read with getattr, default ()): free objects to give the goal's variables
    # before the others, e.g. ones standing where the work on its empty places will box
    # them in; they go to the variables the solver works on first
    first: tuple[str, ...]


class Placer(Protocol):
    """The shape of one goal concept in one state, and where the world allows it."""

    variables: Collection[Var]  # the variables the shape places

    def locates(self, obj: str) -> bool:
        """Whether ``obj`` has a position a placement can be anchored at."""
        ...

    def anchored(self, var: Var, obj: str, fixed: Mapping[Var, object]) -> Placement | None:
        """The placement that puts ``var``'s cell where ``obj`` is, with ``fixed`` variables
        bound to objects (their cells hold no other object), or None if the world does not
        allow it."""
        ...


Placements = Callable[[Concept, PerceptIndex, float], "Placer | None"]


@dataclass(frozen=True)
class Domain:
    """See the module's note; every field is optional."""

    name: str = "neutral"
    objects: tuple[str, ...] = ()
    free: str = ""
    preferred: str = ""
    placements: Placements | None = None  # (concept, percepts, tolerance) -> Placer | None
    moves: frozenset[str] | None = None
    tolerance: float = 0.0

    def __post_init__(self):
        if not isinstance(self.objects, tuple) or not all(isinstance(t, str) for t in self.objects):
            raise ValueError(f"domain {self.name}: objects must be a tuple of percept types")
        if not (isinstance(self.tolerance, (int, float)) and math.isfinite(self.tolerance)
                and self.tolerance >= 0):
            raise ValueError(f"domain {self.name}: tolerance must be a finite number >= 0, "
                             f"got {self.tolerance!r}")
        if self.placements is not None and not callable(self.placements):
            raise ValueError(f"domain {self.name}: placements must be callable")

    def is_move(self, action_name: str) -> bool:
        """Whether a succeeded action of this name counts as a move."""
        return self.moves is None or action_name in self.moves

    def instantiation_order(self, pi: PerceptIndex, bi: BeliefIndex) -> list[str]:
        """The interchangeable objects, in the order free variables get them: by name, the
        ``free`` ones first, the ones lacking ``preferred`` after all the others."""
        names = sorted({p.name for p in pi.percepts if p.type in self.objects})
        free = {a[0] for a in bi.facts.get(self.free, ())} if self.free else None
        pref = {a[0] for a in bi.facts.get(self.preferred, ())} if self.preferred else None
        return sorted(names, key=lambda n: (pref is not None and n not in pref,
                                            free is not None and n not in free))

    def placer(self, concept: Concept, pi: PerceptIndex, tol: float) -> Placer | None:
        """The concept's shape in this state, if the domain has placements and it has one."""
        return None if self.placements is None else self.placements(concept, pi, tol)


NEUTRAL = Domain()
