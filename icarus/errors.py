"""One exception family. Every error carries what is needed to debug it."""

from __future__ import annotations

from dataclasses import dataclass

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback


@dataclass(frozen=True, slots=True)
class Pos:
    """A place in a source: file, 1-based line and column."""

    file: str
    line: int
    col: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}"


class IcarusError(Exception):
    """Base of every error the project raises on purpose."""


class LocatedError(IcarusError):
    """An error at a place in a file: ``file:line:col: message``."""

    def __init__(self, message: str, pos: Pos | None = None):
        self.message = message
        self.pos = pos
        super().__init__(f"{pos}: {message}" if pos else message)


class ParseError(LocatedError):
    """Syntax: the text is not well-formed s-expressions."""


class KnowledgeError(LocatedError):
    """Meaning: well-formed, but not valid concepts, skills or goals."""


class EvalError(IcarusError):
    """A test or action argument could not be evaluated (bad operand types)."""


class ActionError(IcarusError):
    """An action name no world knows; lists the registered ones."""

    def __init__(self, name: str, registered: tuple[str, ...]):
        self.name = name
        self.registered = registered
        super().__init__(
            f"unknown action {name!r}; registered actions: {', '.join(sorted(registered))}"
        )
