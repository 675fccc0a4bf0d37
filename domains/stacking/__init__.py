"""Blocks stacking: towers of named blocks on a table, one hand (the Sussman anomaly).

Knowledge: ``stacking.lisp`` (Stanford ICARUS dialect) or ``stacking-v31.lisp`` (the same
world as v3.1 operators, with the Sussman anomaly as its problem). World:
:class:`StackingWorld`.
"""

from pathlib import Path

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .world import StackingWorld, parse_stacks

KNOWLEDGE = Path(__file__).with_name("stacking.lisp")
KNOWLEDGE_V31 = Path(__file__).with_name("stacking-v31.lisp")

__all__ = ["KNOWLEDGE", "KNOWLEDGE_V31", "StackingWorld", "parse_stacks"]
