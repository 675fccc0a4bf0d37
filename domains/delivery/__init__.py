"""Package delivery, logistics style (Stanford ICARUS dialect): trucks, packages and a
graph of roads. Knowledge: ``delivery.lisp``. World: :class:`DeliveryWorld`.
"""

if __name__ == "__main__":  # a library module, not a script
    raise SystemExit(f"error: {__file__} is a library module, not a script; "
                     "the commands: icarus, icarus-run, icarus-replay, icarus-compare")

from pathlib import Path

from .world import DeliveryWorld, parse_places, parse_roads

KNOWLEDGE = Path(__file__).with_name("delivery.lisp")

__all__ = ["KNOWLEDGE", "DeliveryWorld", "parse_places", "parse_roads"]
