"""Loading knowledge files and checking them as a whole (names, arities, loops)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .errors import KnowledgeError, Pos
from .infer import _stratify
from .parser import parse_goal, parse_goals, parse_knowledge
from .terms import V31, Knowledge, Literal, Skill
from .textfile import DEFAULT_MAX_BYTES, read_text_file

__all__ = [
    "DEFAULT_MAX_BYTES", "load_knowledge", "parse_file", "parse_goal", "parse_goals",
    "check_knowledge", "load_text",
]


def load_text(text: str, file: str = "<string>") -> Knowledge:
    k = parse_knowledge(text, file)
    check_knowledge(k)
    return k


def parse_file(path: str | Path, max_bytes: int = DEFAULT_MAX_BYTES) -> Knowledge:
    """Read and parse one knowledge file (checked on its own). The path must name a
    regular file of at most ``max_bytes`` bytes (see :func:`icarus.textfile.read_text_file`).
    An empty file (nothing but whitespace) is an error: a file meant to be empty says so
    in a comment."""
    text = read_text_file(path, "knowledge file", max_bytes, KnowledgeError)
    if not text.strip():
        raise KnowledgeError(
            "empty knowledge file: expected at least one form (create-concepts ...), "
            "(create-skills ...), (create-goals ...) or (create-problems ...); a file meant "
            "to be empty says so in a comment",
            Pos(str(path), 1, 1),
        )
    return parse_knowledge(text, str(path))


def load_knowledge(
    paths: Sequence[str | Path], max_bytes: int = DEFAULT_MAX_BYTES
) -> Knowledge:
    """Parse and merge knowledge files (each at most ``max_bytes``), then check the whole."""
    k = Knowledge()
    for p in paths:
        k = k.merge(parse_file(p, max_bytes))
    check_knowledge(k)
    return k


def check_knowledge(k: Knowledge) -> None:
    """Every referenced concept exists with one arity; no loop through negation. Stanford
    skill heads are concepts; v3.1 skill names are their own namespace (one arity per
    name), and every :subskills entry calls one of them."""
    arity: dict[str, tuple[int, Pos | None]] = {}
    ops: dict[str, tuple[int, Pos | None]] = {}

    def head(table: dict, lit: Literal, what: str) -> None:
        known = table.get(lit.pred)
        if known is None:
            table[lit.pred] = (lit.arity, lit.pos)
        elif known[0] != lit.arity:
            raise KnowledgeError(
                f"{what} ({lit.pred} ...) has {lit.arity} argument(s), but it has "
                f"{known[0]} at {known[1]}",
                lit.pos,
            )

    for c in k.concepts:
        head(arity, c.head, "concept head")
    defined = {c.head.pred for c in k.concepts}
    for s in k.skills:
        if s.dialect == V31:
            head(ops, s.head, "skill head")
        else:
            head(arity, s.head, "skill head")

    def use(lit: Literal, where: str) -> None:
        if lit.pred not in defined:
            near = ", ".join(sorted(defined)) or "none"
            raise KnowledgeError(
                f"{where} refers to unknown concept ({lit.pred} ...); defined concepts: {near}",
                lit.pos,
            )
        n = arity[lit.pred][0]
        if n != lit.arity:
            raise KnowledgeError(
                f"({lit.pred} ...) takes {n} argument(s), got {lit.arity}", lit.pos
            )

    for c in k.concepts:
        for r in c.relations:
            use(r, "a relation")
    for s in k.skills:
        _check_skill(s, use, ops, defined)
    for g in k.goals:
        use(g, "a goal")
    for problem in k.problems:
        for g in problem:
            use(g, "a goal")
    _stratify(k.concepts)


def _check_skill(s: Skill, use, ops: dict, defined: set[str]) -> None:
    for x in s.start:
        use(x, "a condition" if s.dialect == V31 else "a start condition")
    for x in s.requires:
        use(x, "a required condition")
    for x in s.subgoals:
        use(x, "a subgoal")
    for x in s.effects:
        use(x, "an effect")
    for x in s.subskills:
        known = ops.get(x.pred)
        if known is None:
            near = ", ".join(sorted(ops)) or "none"
            raise KnowledgeError(
                f"subskill ({x.pred} ...) names no v3.1 skill; defined skills: {near}", x.pos)
        if known[0] != x.arity:
            raise KnowledgeError(
                f"skill ({x.pred} ...) takes {known[0]} argument(s), got {x.arity}", x.pos)
    if s.dialect != V31 and s.head.pred not in defined:
        raise KnowledgeError(
            f"skill head ({s.head.pred} ...) achieves no known concept; skills are indexed "
            "by the concepts they achieve (a v3.1 skill names its :effects)",
            s.head.pos,
        )
