"""Package delivery, logistics style (Stanford ICARUS dialect): trucks, packages and a
graph of roads. Knowledge: ``delivery.lisp``. World: :class:`DeliveryWorld`.
"""

from pathlib import Path

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .world import DeliveryWorld, parse_places, parse_roads

KNOWLEDGE = Path(__file__).with_name("delivery.lisp")

__all__ = ["KNOWLEDGE", "DeliveryWorld", "parse_places", "parse_roads"]
