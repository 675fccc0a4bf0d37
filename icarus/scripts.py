"""Library modules are not scripts: ``python icarus/agent.py`` (or ``python -m icarus.agent``)
ends with one ``error:`` line naming the commands, not a traceback nor a silent exit 0.

The one home of that rule. :func:`refuse_library_run` runs when the project's first package
is imported (every package's ``__init__`` imports this module, and a module that imports no
project package first imports it itself), reads what the interpreter was asked to run
(``sys.orig_argv``: a file or ``-m`` a module) and, if that is a module of the project's
packages that is not a script, exits. A script is a module with an
``if __name__ == "__main__":`` block at its top level.
"""

from __future__ import annotations

import ast
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("icarus", "experiments", "analysis", "robot", "domains")
COMMANDS = "icarus, icarus-run, icarus-replay, icarus-compare"
_WITH_VALUE = {"-X", "-W", "--check-hash-based-pycs"}  # interpreter options taking a value


def target(argv: list[str]) -> tuple[str, str] | None:
    """What the interpreter command line ``argv`` runs: ("file", path), ("module", name), or
    None (``-c``, the prompt, stdin)."""
    args = iter(argv[1:])
    for a in args:
        if a in _WITH_VALUE:
            next(args, None)
        elif a == "-m" or (a.startswith("-m") and not a.startswith("--")):
            name = a[2:] or next(args, "")
            return ("module", name) if name else None
        elif a == "-c" or (a.startswith("-c") and not a.startswith("--")) or a == "-":
            return None
        elif not a.startswith("-"):
            return "file", a
    return None


def module_file(name: str) -> Path | None:
    """The source of the project module ``name`` (a package: its ``__main__.py``), found
    without importing it."""
    parts = name.split(".")
    if parts[0] not in PACKAGES or not all(p.isidentifier() for p in parts):
        return None
    base = ROOT.joinpath(*parts)
    for f in (base.with_suffix(".py"), base / "__main__.py"):
        if f.is_file():
            return f
    return None


def is_script(source: str) -> bool:
    """The module has a top-level ``if __name__ == "__main__":`` block."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError):
        return True  # not ours to judge: Python reports it
    for node in tree.body:
        t = node.test if isinstance(node, ast.If) else None
        if isinstance(t, ast.Compare) and isinstance(t.left, ast.Name) \
                and t.left.id == "__name__" and len(t.comparators) == 1 \
                and isinstance(t.comparators[0], ast.Constant) \
                and t.comparators[0].value == "__main__":
            return True
    return False


def library_module(argv: list[str]) -> Path | None:
    """The project's library module that ``argv`` asks to run as a script, if it does."""
    what = target(argv)
    if what is None:
        return None
    kind, name = what
    if kind == "module":
        path = module_file(name)
    else:
        path = Path(os.path.abspath(name))
        try:
            rel = path.resolve().relative_to(ROOT)
        except (OSError, ValueError):
            return None
        if len(rel.parts) < 2 or rel.parts[0] not in PACKAGES or path.suffix != ".py":
            return None
    if path is None or not path.is_file():
        return None
    try:
        return None if is_script(path.read_text(encoding="utf-8")) else path
    except (OSError, UnicodeDecodeError):
        return None


def refuse_library_run() -> None:
    """Exit with one line if this process was asked to run a library module as a script."""
    path = library_module(list(getattr(sys, "orig_argv", sys.argv)))
    if path is not None:
        raise SystemExit(f"error: {path} is a library module, not a script; the commands: "
                         f"{COMMANDS}")


refuse_library_run()
