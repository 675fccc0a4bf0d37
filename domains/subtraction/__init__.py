"""Multi-column subtraction with borrowing (Stanford ICARUS dialect).

Knowledge: ``subtraction.lisp`` (concepts, the column skills and ``create-goals``) and
``borrow.lisp`` (the borrow skills; without them the problem solver borrows by decomposing
``(borrowed ?left ?right)``). World: :class:`SubtractionWorld`.
"""

from pathlib import Path

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .world import SubtractionWorld, parse_number

HERE = Path(__file__).parent
KNOWLEDGE = HERE / "subtraction.lisp"
BORROW = HERE / "borrow.lisp"
GOAL = "(all-processed)"

__all__ = ["BORROW", "GOAL", "KNOWLEDGE", "SubtractionWorld", "parse_number"]
