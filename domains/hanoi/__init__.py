"""The Tower of Hanoi (domains/hanoi): n disks, three (or more) pegs.

Knowledge: ``hanoi.lisp`` (the ICARUS v3.1 dialect). World: :class:`HanoiWorld`. Run it:
``python -m icarus run domains/hanoi/hanoi.lisp --world domains.hanoi.world:HanoiWorld
--world-arg disks=4``.
"""

from pathlib import Path

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .world import HanoiWorld

KNOWLEDGE = Path(__file__).with_name("hanoi.lisp")

__all__ = ["KNOWLEDGE", "HanoiWorld"]
