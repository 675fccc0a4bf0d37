"""``python -m icarus check [--max-bytes N] FILE...``: parse knowledge files; one line each.
``python -m icarus run KNOWLEDGE.lisp... --world MODULE:CLASS ...``: run them in a world
(:mod:`icarus.cli`).

Each file is read and checked on its own (syntax, clause meaning); then all files that
parsed are checked together (every referenced concept defined, one arity per name, no
loop through negation), since a letters file refers to concepts of the blocks file.
Exit status 1 if any file has an error, 2 for a bad command line, 0 otherwise.
"""

from __future__ import annotations

if __name__ == "__main__" and not __package__:  # run as a file: relative imports fail
    raise SystemExit("error: run this as `icarus ...` or `python -m icarus ...`")

import argparse
import os
import sys

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .cli import add_run_parser
from .errors import IcarusError, LocatedError
from .knowledge import DEFAULT_MAX_BYTES, check_knowledge, parse_file
from .terms import Knowledge

MODULE_PROG = "python -m icarus"


def prog_name(argv0: str | None = None) -> str:
    """The command as the user typed it, for the usage lines: the basename of ``argv[0]``
    (``icarus`` for the console script), ``python -m icarus`` when run as a module (then
    ``argv[0]`` is the path of this file)."""
    name = os.path.basename(sys.argv[0] if argv0 is None else argv0)
    if not name or name in ("-c", "-m") or name.endswith(".py"):
        return MODULE_PROG
    return name


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The command line: one subcommand per verb (``check``, ``run``); ``prog`` defaults to
    :func:`prog_name`."""
    top = argparse.ArgumentParser(
        prog=prog or prog_name(), description="The ICARUS cognitive architecture: tools."
    )
    verbs = top.add_subparsers(dest="verb", metavar="COMMAND", required=True)
    check = verbs.add_parser(
        "check", help="parse and check knowledge files (both dialects)",
        description="Parse knowledge files (Stanford ICARUS or v3.1 dialect), check each on "
        "its own and all together; print one line per file.",
    )
    check.add_argument("files", nargs="+", metavar="FILE", help="a knowledge file (.lisp)")
    check.add_argument(
        "--max-bytes", type=_byte_count, default=DEFAULT_MAX_BYTES, metavar="N",
        help=f"refuse files larger than N bytes (default {DEFAULT_MAX_BYTES})",
    )
    check.set_defaults(run=_check)
    add_run_parser(verbs)
    return top


def _byte_count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number of bytes, got {text!r}") from None
    if n < 0:
        raise argparse.ArgumentTypeError(f"expected a number of bytes >= 0, got {n}")
    return n


def _check(args: argparse.Namespace) -> int:
    paths = args.files
    parsed: dict[str, Knowledge] = {}
    errors: dict[str, str] = {}
    for path in paths:
        try:
            parsed[path] = parse_file(path, args.max_bytes)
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
        print(errors[path] if path in errors else f"{path}: ok ({_counts(parsed[path])})")
    return 1 if errors else 0


def _counts(k: Knowledge) -> str:
    parts = [f"{len(k.concepts)} concepts", f"{len(k.skills)} skills"]
    if k.goals:
        parts.append(f"{len(k.goals)} goals")
    if k.problems:
        parts.append(f"{len(k.problems)} problems")
    return ", ".join(parts)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        return args.run(args)
    except BrokenPipeError:  # `icarus run ... | head`: the reader left; no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
