"""Blocks stacking: towers of named blocks on a table, one hand (the Sussman anomaly).

Knowledge: ``stacking.lisp`` (Stanford ICARUS dialect) or ``stacking-v31.lisp`` (the same
world as v3.1 operators, with the Sussman anomaly as its problem). World:
:class:`StackingWorld`.
"""

if __name__ == "__main__":  # a library module, not a script
    raise SystemExit(f"error: {__file__} is a library module, not a script; "
                     "the commands: icarus, icarus-run, icarus-replay, icarus-compare")

from pathlib import Path

from .world import StackingWorld, parse_stacks

KNOWLEDGE = Path(__file__).with_name("stacking.lisp")
KNOWLEDGE_V31 = Path(__file__).with_name("stacking-v31.lisp")

__all__ = ["KNOWLEDGE", "KNOWLEDGE_V31", "StackingWorld", "parse_stacks"]
