"""Rewrite a truncated or damaged ``run.mcap`` (crash, kill, bad bytes) into a valid one.

``python experiments/recover.py BROKEN.mcap FIXED.mcap``: keeps every record before the damage
(schemas, channels, messages, metadata) and adds an ``icarus.recovered`` metadata record;
prints ``FIXED: recovered, N messages, ends after cycle K; ...``. FIXED must not be BROKEN
(compared by device and inode: a hard link or symlink to it is refused too); it is written
to a temporary file beside it and renamed into place only when complete.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from experiments.mcapio import recover
from icarus.errors import IcarusError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("broken", type=Path)
    ap.add_argument("fixed", type=Path)
    args = ap.parse_args(argv)
    try:
        result = recover(args.broken, args.fixed)
    except IcarusError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except (OSError, ValueError) as exc:
        print(f"error: {args.broken}: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    print(f"{args.fixed}: {result.note()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
