"""Text -> s-expressions with positions. The first layer of the knowledge reader.

Atoms: symbols (case-folded to lower case, as in Lisp), numbers, ``'sym`` (a quoted
symbol). Comments: ``;`` to end of line and ``#| ... |#`` (nestable).

The reader's work is linear in the text: tokens are found by one regular expression,
lists are built with an explicit stack (no recursion, nesting bounded by
:data:`MAX_DEPTH`), and an atom keeps only its offset; its line and column are computed
when asked for (an error message, a knowledge object's position).

Numbers are Lisp's: ``12``, ``-3``, ``0.5``, ``.5``, ``1e-3``, ``2.5E3`` (ASCII digits).
An integer must fit in 64 bits and a real must be finite: ``1e999`` or a 400-digit
literal is an error at its place, not a value that fails later. Any other token is a
symbol (``nan``, ``inf``, ``1_000`` and ``1/2`` are symbols).
"""

from __future__ import annotations

import gc
import re
from bisect import bisect_right
from contextlib import contextmanager

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .errors import ParseError, Pos

MAX_DEPTH = 200  # nesting of lists; deeper input is an error, not a RecursionError
INT_LIMIT = 2**63 - 1  # integers in [-INT_LIMIT, INT_LIMIT]
_QUOTES = "'\u2019\u2018"  # the paper's tables print the quote as a typographic one

# One token after optional whitespace; the group number says which kind.
_TOKEN = re.compile(
    r"""[ \t\r\n\f]*(?:
        (\#\|)                             # 1 block comment
      | ([^(); \t\r\n\f"'\u2019\u2018]+)   # 2 atom
      | (\()                               # 3 open
      | (\))                               # 4 close
      | (;[^\n]*)                           # 5 line comment
      | (['\u2019\u2018])                    # 6 quote
      | (")                                # 7 string
      | \Z)""",
    re.X,
)
_BLOCK, _ATOM, _OPEN, _CLOSE, _COMMENT, _QUOTE, _STRING = range(1, 8)
_BLOCK_MARK = re.compile(r"\#\||\|\#")
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0e-\x1f\x7f]")  # C0 controls but whitespace, DEL
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_INTEGER = re.compile(r"[+-]?[0-9]+")


class Source:
    """One text and its file name: turns offsets into :class:`Pos` (line, column)."""

    __slots__ = ("file", "_starts", "_text")

    def __init__(self, text: str, file: str):
        self.file, self._text, self._starts = file, text, None

    def pos(self, off: int) -> Pos:
        if self._starts is None:
            self._starts = [0] + [m.end() for m in re.finditer("\n", self._text)]
        line = bisect_right(self._starts, off)
        return Pos(self.file, line, off - self._starts[line - 1] + 1)


class Atom:
    """A symbol (a lower-case str) or a number, at an offset of its source."""

    __slots__ = ("value", "quoted", "_src", "_off")

    def __init__(self, value: str | int | float, src: Source, off: int, quoted: bool = False):
        self.value, self.quoted, self._src, self._off = value, quoted, src, off

    @property
    def pos(self) -> Pos:
        return self._src.pos(self._off)

    @property
    def is_symbol(self) -> bool:
        return isinstance(self.value, str)

    def __repr__(self) -> str:
        return f"Atom({self.value!r}{', quoted' if self.quoted else ''} at {self.pos})"


class SList:
    """A parenthesised list of forms, at the offset of its ``(``."""

    __slots__ = ("items", "_src", "_off")

    def __init__(self, items: tuple[Atom | SList, ...], src: Source, off: int):
        self.items, self._src, self._off = items, src, off

    @property
    def pos(self) -> Pos:
        return self._src.pos(self._off)

    def __repr__(self) -> str:
        return f"SList({len(self.items)} items at {self.pos})"


SExpr = Atom | SList


def atom_value(token: str) -> str | int | float:
    """The value of one token: a number, or a lower-case symbol. Raises ValueError
    (with the reason) for a number out of range."""
    if not _NUMBER.fullmatch(token):
        return token.lower()
    shown = token if len(token) <= 24 else token[:20] + "..."
    if _INTEGER.fullmatch(token):
        digits = len(token.lstrip("+-").lstrip("0"))
        value = int(token) if digits <= 19 else INT_LIMIT + 1
        if abs(value) > INT_LIMIT:
            raise ValueError(
                f"integer {shown} ({digits} digits) is out of range: integers must lie "
                f"within +-{INT_LIMIT}"
            )
        return value
    real = float(token)
    if real in (float("inf"), float("-inf")):
        raise ValueError(f"number {shown} is out of range: a real must be finite (|x| < 1.8e308)")
    return real


def read(text: str, file: str = "<string>") -> list[SExpr]:
    """Read every top-level form of ``text``."""
    with no_gc():
        return _Reader(text, file).run()


class _Reader:
    def __init__(self, text: str, file: str):
        self.text, self.src = text, Source(text, file)
        self.top: list[SExpr] = []
        self.out = self.top  # the list being filled: the innermost open one, or the top
        self.stack: list[tuple[list[SExpr], int]] = []  # enclosing: their items, '(' offset
        self.quote_at = -1  # offset of a quote waiting for its symbol
        self.controls = _CONTROL.search(text) is not None  # else no atom needs the check

    def run(self) -> list[SExpr]:
        i = 0
        while i >= 0:
            i = self._scan(i)
        src, stack = self.src, self.stack
        if self.quote_at >= 0:
            raise ParseError("a quote must be followed by a symbol", src.pos(self.quote_at))
        if stack:
            raise ParseError(f"unclosed '(' opened at {src.pos(stack[-1][1])}: expected ')'",
                             src.pos(len(self.text)))
        return self.top

    def _scan(self, i: int) -> int:
        """Read tokens from offset ``i``; return where to go on after a block comment, or
        -1 at the end of the text."""
        src, stack, out, controls = self.src, self.stack, self.out, self.controls
        try:
            for m in _TOKEN.finditer(self.text, i):
                kind = m.lastindex
                if kind == _ATOM:
                    start = m.start(kind)
                    if self.quote_at >= 0:
                        if start != self.quote_at + 1:
                            break
                        out.append(_atom(m.group(kind), start, src, self.quote_at, controls))
                        self.quote_at = -1
                        continue
                    if len(stack) > MAX_DEPTH:
                        self._too_deep(start)
                    out.append(_atom(m.group(kind), start, src, -1, controls))
                elif self.quote_at >= 0:
                    break
                elif kind == _OPEN:
                    start = m.start(kind)
                    if len(stack) > MAX_DEPTH:
                        self._too_deep(start)
                    stack.append((out, start))
                    out = []
                elif kind == _CLOSE:
                    if not stack:
                        raise ParseError("unexpected ')': no list is open here",
                                         src.pos(m.start(kind)))
                    done = out
                    out, opened = stack.pop()
                    out.append(SList(tuple(done), src, opened))
                elif kind == _COMMENT:
                    continue
                elif kind == _BLOCK:
                    return _skip_block(self.text, m.start(kind), src)
                elif kind == _QUOTE:
                    if len(stack) > MAX_DEPTH:
                        self._too_deep(m.start(kind))
                    self.quote_at = m.start(kind)
                elif kind == _STRING:
                    raise ParseError("strings are not part of the knowledge language; use a "
                                     "symbol", src.pos(m.start(kind)))
                else:  # the end
                    return -1
            raise ParseError("a quote must be followed by a symbol", src.pos(self.quote_at))
        finally:
            self.out = out

    def _too_deep(self, at: int):
        raise ParseError(f"expressions nested more than {MAX_DEPTH} deep", self.src.pos(at))


@contextmanager
def no_gc():
    """The reader builds many objects and no cycles: the cyclic collector would only scan
    them again and again (a third of the time on a large file)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _atom(token: str, start: int, src: Source, quote_at: int, controls: bool) -> Atom:
    if controls:
        bad = _CONTROL.search(token)
        if bad:
            raise ParseError(
                f"control character U+{ord(bad.group()):04X} is not allowed here: expected "
                "text (is this a binary file?)", src.pos(start + bad.start()))
    if token[0] in _NUMERIC_START:
        try:
            value = atom_value(token)
        except ValueError as exc:
            raise ParseError(str(exc), src.pos(start)) from None
    else:
        value = token.lower()
    if quote_at >= 0:
        if not isinstance(value, str):
            raise ParseError("a quote must be followed by a symbol", src.pos(quote_at))
        return Atom(value, src, quote_at, quoted=True)
    return Atom(value, src, start)


_NUMERIC_START = frozenset("0123456789+-.")


def _skip_block(text: str, start: int, src: Source) -> int:
    """The offset after the block comment opened at ``start`` (nested ``#| |#`` count)."""
    depth, i = 1, start + 2
    while depth:
        m = _BLOCK_MARK.search(text, i)
        if m is None:
            raise ParseError("unterminated block comment: expected '|#'", src.pos(start))
        depth += 1 if m.group() == "#|" else -1
        i = m.end()
    return i
