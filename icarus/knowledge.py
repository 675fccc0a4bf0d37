"""Loading knowledge files and checking them as a whole (names, arities, loops)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from .errors import KnowledgeError, Pos
from .infer import _stratify
from .parser import parse_goal, parse_knowledge
from .terms import Knowledge, Literal
from .textfile import DEFAULT_MAX_BYTES, read_text_file

__all__ = [
    "DEFAULT_MAX_BYTES", "load_knowledge", "parse_file", "parse_goal", "check_knowledge", "load_text",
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
    """Every referenced concept exists with one arity; no loop through negation."""
    arity: dict[str, tuple[int, Pos | None]] = {}

    def head(lit: Literal, what: str) -> None:
        known = arity.get(lit.pred)
        if known is None:
            arity[lit.pred] = (lit.arity, lit.pos)
        elif known[0] != lit.arity:
            raise KnowledgeError(
                f"{what} ({lit.pred} ...) has {lit.arity} argument(s), but it has "
                f"{known[0]} at {known[1]}",
                lit.pos,
            )

    for c in k.concepts:
        head(c.head, "concept head")
    defined = {c.head.pred for c in k.concepts}
    for s in k.skills:
        head(s.head, "skill head")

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
        for x in s.start:
            use(x, "a start condition")
        for x in s.requires:
            use(x, "a required condition")
        for x in s.subgoals:
            use(x, "a subgoal")
        if s.head.pred not in defined:
            raise KnowledgeError(
                f"skill head ({s.head.pred} ...) achieves no known concept; skills are indexed "
                "by the concepts they achieve",
                s.head.pos,
            )
    for g in k.goals:
        use(g, "a goal")
    _stratify(k.concepts)
