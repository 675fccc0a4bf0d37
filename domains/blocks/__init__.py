"""The blocks world of the paper: letters built from blocks on a table, by a humanoid.

Layouts (:mod:`.layout`), the kinematic world (:mod:`.world`; the MuJoCo world is in
``robot/``), faults injected into either (:mod:`.faults`), the letters' shapes and where the
world allows them (:mod:`.placement`). Knowledge: ``conf/knowledge/``. :data:`DOMAIN` is
what the solver may ask of it (:class:`icarus.domain.Domain`); importing this package
registers its ``optimal`` solver variant (:class:`Optimal`).
"""

from __future__ import annotations

from pathlib import Path

from icarus import bindings, strategies
from icarus.domain import Domain

from .geometry import shape
from .optimal import select_optimal
from .placement import placements

TOLERANCE = 0.005  # [m] numbers within this are equal (physics never repeats a coordinate)

DOMAIN = Domain(
    name="blocks",
    objects=("block",),  # interchangeable: any block may fill a letter's cell
    free="free",  # a block in no relation
    preferred="in-reach",  # blocks the robot cannot reach go last
    placements=placements,
    moves=frozenset({"*release"}),  # a move ends when a block is put down
    tolerance=TOLERANCE,
)

free_order = DOMAIN.instantiation_order


def letter_goal(letter: str, arity: int) -> str:
    """``(letter-x ?b1 ... ?bN)``: build the letter ``x`` from any ``arity`` blocks (the goal
    of ``conf/knowledge/letters.lisp``'s concept ``letter-x`` of that many arguments)."""
    return f"(letter-{letter.lower()} {' '.join(f'?b{i + 1}' for i in range(arity))})"


T_GOAL = letter_goal("t", 7)  # the paper's task: the T of seven blocks
# The shipped knowledge of the letter task (conf/knowledge/default.yaml lists the same, tested)
KNOWLEDGE_DIR = Path(__file__).resolve().parents[2] / "conf" / "knowledge"
KNOWLEDGE_FILES = ("blocks.lisp", "moves.lisp", "letters.lisp")


def knowledge_paths() -> list[Path]:
    """The shipped knowledge files of the letter task, as paths."""
    return [KNOWLEDGE_DIR / f for f in KNOWLEDGE_FILES]


def select_extended(concept, initial, pi, bi, free, tol, exclude=frozenset(), budget=None):
    """:func:`icarus.bindings.select_extended` with the blocks world's placements."""
    return bindings.select_extended(concept, initial, pi, bi, free, tol, exclude, budget,
                                    placements)


class Optimal(strategies.Strategy):
    """``optimal`` (beyond the paper): the fewest moves over the placements of a letter
    (:func:`domains.blocks.optimal.select_optimal`); a goal with no shape as ``extended``."""

    name = "optimal"

    def select(self, req: strategies.Request) -> bindings.Selection:
        if shape(req.concept) is None:  # no placement to count
            return super().select(req)
        return select_optimal(req.concept, req.initial, req.pi, req.tol, req.free, req.exclude,
                              req.budget)


strategies.register(Optimal())

__all__ = ["DOMAIN", "TOLERANCE", "Optimal", "free_order", "select_extended"]
