"""Text -> s-expressions with positions. The first layer of the knowledge reader.

Atoms: symbols (case-folded to lower case, as in Lisp), numbers, ``'sym`` (a quoted
symbol). Comments: ``;`` to end of line and ``#| ... |#`` (nestable).
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import ParseError, Pos


@dataclass(frozen=True, slots=True)
class Atom:
    value: str | int | float  # a symbol is a lower-case str
    pos: Pos
    quoted: bool = False

    @property
    def is_symbol(self) -> bool:
        return isinstance(self.value, str)


@dataclass(frozen=True, slots=True)
class SList:
    items: tuple[Atom | SList, ...]
    pos: Pos


SExpr = Atom | SList

MAX_DEPTH = 200  # nesting of lists; deeper input is an error, not a RecursionError
_QUOTES = "'\u2019\u2018"  # the paper's tables print the quote as a typographic one
_DELIMS = set("(); \t\r\n\f\"") | set(_QUOTES)
_WHITE = " \t\r\n\f"


def _is_control(c: str) -> bool:
    """A C0 control character other than whitespace, or DEL: binary data, not text."""
    return (c < " " and c not in _WHITE) or c == "\x7f"


def read(text: str, file: str = "<string>") -> list[SExpr]:
    """Read every top-level form of ``text``."""
    return _Reader(text, file).read_all()


class _Reader:
    def __init__(self, text: str, file: str):
        self.text, self.file = text, file
        self.i, self.line, self.col = 0, 1, 1

    def pos(self) -> Pos:
        return Pos(self.file, self.line, self.col)

    def _advance(self, n: int = 1) -> None:
        for _ in range(n):
            if self.text[self.i] == "\n":
                self.line, self.col = self.line + 1, 1
            else:
                self.col += 1
            self.i += 1

    def _skip(self) -> None:
        t = self.text
        while self.i < len(t):
            c = t[self.i]
            if c in _WHITE:
                self._advance()
            elif c == ";":
                while self.i < len(t) and t[self.i] != "\n":
                    self._advance()
            elif t.startswith("#|", self.i):
                start, depth = self.pos(), 0
                while True:
                    if self.i >= len(t):
                        raise ParseError("unterminated block comment: expected '|#'", start)
                    if t.startswith("#|", self.i):
                        depth += 1
                        self._advance(2)
                    elif t.startswith("|#", self.i):
                        depth -= 1
                        self._advance(2)
                        if depth == 0:
                            break
                    else:
                        self._advance()
            else:
                return

    def read_all(self) -> list[SExpr]:
        forms = []
        while True:
            self._skip()
            if self.i >= len(self.text):
                return forms
            if self.text[self.i] == ")":
                raise ParseError("unexpected ')': no list is open here", self.pos())
            forms.append(self.read_form())

    def read_form(self, depth: int = 0) -> SExpr:
        self._skip()
        if depth > MAX_DEPTH:
            raise ParseError(f"expressions nested more than {MAX_DEPTH} deep", self.pos())
        if self.i >= len(self.text):
            raise ParseError("unexpected end of file: expected an expression", self.pos())
        c = self.text[self.i]
        start = self.pos()
        if c == "(":
            self._advance()
            items = []
            while True:
                self._skip()
                if self.i >= len(self.text):
                    raise ParseError(f"unclosed '(' opened at {start}: expected ')'", self.pos())
                if self.text[self.i] == ")":
                    self._advance()
                    return SList(tuple(items), start)
                items.append(self.read_form(depth + 1))
        if c in _QUOTES:
            self._advance()
            if self.i >= len(self.text) or self.text[self.i] in _DELIMS:
                raise ParseError("a quote must be followed by a symbol", start)
            form = self.read_form()
            if not (isinstance(form, Atom) and form.is_symbol):
                raise ParseError("a quote must be followed by a symbol", start)
            return Atom(form.value, start, quoted=True)
        if c == ")":
            raise ParseError("unexpected ')': no list is open here", start)
        if c == '"':
            raise ParseError("strings are not part of the knowledge language; use a symbol", start)
        j = self.i
        while j < len(self.text) and self.text[j] not in _DELIMS:
            if _is_control(self.text[j]):
                self._advance(j - self.i)
                raise ParseError(
                    f"control character U+{ord(self.text[j]):04X} is not allowed here: "
                    "expected text (is this a binary file?)", self.pos())
            j += 1
        token = self.text[self.i : j]
        self._advance(j - self.i)
        return Atom(_atom_value(token), start)


def _atom_value(token: str) -> str | int | float:
    try:
        return int(token)
    except ValueError:
        pass
    try:
        value = float(token)
    except ValueError:
        return token.lower()
    if value != value or value in (float("inf"), float("-inf")):
        return token.lower()
    return value
