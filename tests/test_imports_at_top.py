"""Imports at the top of modules (issue 14): an import inside a function is allowed only for a
heavy optional dependency, and then says so with a ``# deferred: why`` comment on its line
(or the line above). Read with ``ast``; a hidden import hides the import graph."""

from __future__ import annotations

import ast
from pathlib import Path

from tests.exp_helpers import ROOT

PACKAGES = ("icarus", "experiments", "analysis", "robot", "domains")
MARK = "# deferred:"
# Modules other work of issue 14 is rewriting at the time of writing (the no-cycles and
# typed-records changes); their function-level imports are counted, not yet marked: a new
# one there fails too. Empty this when that work lands.
PENDING: dict[str, int] = {}


def unmarked(path: Path) -> list[int]:
    """Lines of the function-level imports of ``path`` that carry no ``# deferred:``."""
    src = path.read_text(encoding="utf-8")
    lines = src.splitlines()
    out = []
    for fn in ast.walk(ast.parse(src)):
        if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
            continue
        for node in ast.walk(fn):
            if isinstance(node, ast.Import | ast.ImportFrom):
                here = lines[node.lineno - 1]
                above = lines[node.lineno - 2] if node.lineno > 1 else ""
                if MARK not in here and not above.strip().startswith(MARK):
                    out.append(node.lineno)
    return sorted(set(out))


def test_function_level_imports_are_deferred_on_purpose():
    bad, pending = [], {}
    for pkg in PACKAGES:
        for f in sorted((ROOT / pkg).rglob("*.py")):
            rel = str(f.relative_to(ROOT))
            lines = unmarked(f)
            if rel in PENDING:
                pending[rel] = len(lines)
            else:
                bad += [f"{rel}:{n}" for n in lines]
    assert bad == []
    assert all(pending[k] <= v for k, v in PENDING.items()), pending


def test_an_unmarked_import_is_found(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("import os\n\ndef f():\n    import json\n    # deferred: heavy\n"
                 "    import pandas\n    import numpy  # deferred: heavy\n"
                 "    g = lambda: __import__('x')\n\nclass C:\n    def m(self):\n"
                 "        from a import b\n")
    assert unmarked(f) == [4, 12]
