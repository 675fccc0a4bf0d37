"""Blocks stacking: towers of named blocks on a table, one hand (the Sussman anomaly).

Knowledge: ``stacking.lisp`` (Stanford ICARUS dialect). World: :class:`StackingWorld`.
"""

from pathlib import Path

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .world import StackingWorld, parse_stacks

KNOWLEDGE = Path(__file__).with_name("stacking.lisp")

__all__ = ["KNOWLEDGE", "StackingWorld", "parse_stacks"]
