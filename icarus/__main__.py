"""``python -m icarus check FILE...``: parse knowledge files; one line per file.

Each file is read and checked on its own (syntax, clause meaning); then all files that
parsed are checked together (every referenced concept defined, one arity per name, no
loop through negation), since a letters file refers to concepts of the blocks file.
Exit status 1 if any file has an error.
"""

from __future__ import annotations

import sys

from .errors import IcarusError, LocatedError
from .knowledge import check_knowledge, parse_file
from .terms import Knowledge

USAGE = "usage: python -m icarus check FILE..."


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) < 2 or args[0] != "check":
        print(USAGE, file=sys.stderr)
        return 2
    paths = args[1:]
    parsed: dict[str, Knowledge] = {}
    errors: dict[str, str] = {}
    for path in paths:
        try:
            parsed[path] = parse_file(path)
        except IcarusError as exc:
            errors[path] = str(exc)
    merged = Knowledge()
    for k in parsed.values():
        merged = merged.merge(k)
    try:
        check_knowledge(merged)
    except IcarusError as exc:
        where = exc.pos.file if isinstance(exc, LocatedError) and exc.pos else paths[0]
        errors.setdefault(where if where in parsed else paths[0], str(exc))
    for path in paths:
        if path in errors:
            print(errors[path])
        else:
            k = parsed[path]
            print(f"{path}: ok ({len(k.concepts)} concepts, {len(k.skills)} skills"
                  + (f", {len(k.goals)} goals" if k.goals else "") + ")")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
