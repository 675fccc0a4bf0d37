"""A symbolic multi-column subtraction sheet: TOP - BOTTOM written column by column.

Percepts, one per column, left to right (``c0`` is the rightmost column, ``pos`` 0):

- ``(column cI pos I top T bottom B result R crossed X ten Y)``: T the top digit as it
  stands now (up to 19 once ten was added), B the bottom digit (0 where BOTTOM has fewer
  digits), R the digit written under the column or ``nil``, X ``t`` once the top digit
  was crossed out and decremented (else ``nil``), Y ``t`` once ten was added to it.

Actions: ``(*write COL DIGIT)`` writes a digit 0-9 under an unwritten column (any digit:
the sheet does not check the arithmetic), ``(*decrement COL)`` crosses out a positive top
digit of an unwritten column and writes one less (once per column), ``(*add-ten COL)``
adds ten to a top digit below ten of an unwritten column whose left neighbour was
decremented (once per column: the ten borrowed from it). So the sheet always shows the
same number TOP, however it was borrowed. An action whose
conditions do not hold fails with a reason; an unknown action name raises
:class:`icarus.errors.ActionError`. Every action takes one cycle.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from icarus.env import Percept

from ..symbolic import CYCLE_TIME, SymbolicWorld

MAX_DIGITS = 30
_DIGITS = re.compile(rf"[0-9]{{1,{MAX_DIGITS}}}")


def parse_number(value, what: str) -> int:
    """A whole number >= 0 of at most MAX_DIGITS digits, given as an int or a digit string."""
    if isinstance(value, bool) or not isinstance(value, (int, str)):
        raise ValueError(f"{what}: expected a whole number >= 0, got {value!r:.40}")
    text = str(value).strip() if isinstance(value, str) else str(value)
    if not _DIGITS.fullmatch(text):
        raise ValueError(f"{what}: expected a whole number >= 0 of at most {MAX_DIGITS} "
                         f"digits, got {value!r:.40}")
    return int(text)


@dataclass(eq=False)
class _Column:
    top: int
    bottom: int
    result: int | None = None
    crossed: bool = False
    ten: bool = False


class SubtractionWorld(SymbolicWorld):
    """Implements :class:`icarus.env.Environment`."""

    ARITY = {"*write": 2, "*decrement": 1, "*add-ten": 1}

    def __init__(self, top: int | str = 52, bottom: int | str = 17,
                 cycle_time: float = CYCLE_TIME):
        self.top = parse_number(top, "top")
        self.bottom = parse_number(bottom, "bottom")
        if self.bottom > self.top:
            raise ValueError(f"bottom: {self.bottom} is larger than top {self.top} "
                             "(the sheet has no negative answers)")
        digits = str(self.top)
        low = str(self.bottom).rjust(len(digits), "0")
        # index 0 = pos 0 = the rightmost column
        self.columns = [_Column(int(t), int(b)) for t, b in zip(digits[::-1], low[::-1],
                                                                strict=True)]
        super().__init__(cycle_time)
        self._actions = {"*write": self._write, "*decrement": self._decrement,
                         "*add-ten": self._add_ten}

    # -- Environment ----------------------------------------------------------------------

    def percepts(self) -> tuple[Percept, ...]:
        out = []
        for i in range(len(self.columns) - 1, -1, -1):
            c = self.columns[i]
            out.append(Percept("column", f"c{i}", (
                ("pos", i), ("top", c.top), ("bottom", c.bottom), ("result", c.result),
                ("crossed", "t" if c.crossed else "nil"), ("ten", "t" if c.ten else "nil"))))
        return tuple(out)

    def _do(self, name: str, args: tuple) -> str:
        return self._column(args[0])[1] or self._actions[name](*args)

    # -- the sheet ------------------------------------------------------------------------

    def written(self) -> str:
        """The digits written under the columns, left to right; ``_`` where none is yet."""
        return "".join("_" if c.result is None else str(c.result) for c in self.columns[::-1])

    def answer(self) -> int | None:
        """The number written, once every column has its digit; else None."""
        text = self.written()
        return None if "_" in text else int(text)

    def report(self) -> dict:
        """The sheet's outcome, JSON-native (a run's summary carries it)."""
        answer = self.answer()
        return {"top": self.top, "bottom": self.bottom, "expected": self.top - self.bottom,
                "written": self.written(), "answer": answer,
                "correct": answer == self.top - self.bottom, "actions": self.moves,
                "actions_done": list(self.actions_done)}

    # -- actions --------------------------------------------------------------------------

    def _column(self, name) -> tuple[_Column | None, str]:
        m = re.fullmatch(r"c([0-9]{1,3})", name) if isinstance(name, str) else None
        if m is None or int(m.group(1)) >= len(self.columns):
            return None, f"no column named {name!r:.40}"
        c = self.columns[int(m.group(1))]
        if c.result is not None:
            return c, f"column {name} is already written ({c.result})"
        return c, ""

    def _write(self, name, digit) -> str:
        if isinstance(digit, bool) or not isinstance(digit, int) or not 0 <= digit <= 9:
            return f"*write: expected a digit 0-9, got {digit!r:.40}"
        self._column(name)[0].result = digit
        return ""

    def _decrement(self, name) -> str:
        c = self._column(name)[0]
        if c.crossed:
            return f"column {name} was already decremented"
        if c.top <= 0:
            return f"column {name}: the top digit is 0 (nothing to take one from)"
        c.top, c.crossed = c.top - 1, True
        return ""

    def _add_ten(self, name) -> str:
        c = self._column(name)[0]
        if c.ten or c.top >= 10:
            return f"column {name} already had ten added"
        i = next(j for j, x in enumerate(self.columns) if x is c)
        if i + 1 >= len(self.columns) or not self.columns[i + 1].crossed:
            return (f"column {name}: no ten to add (the column to its left was not crossed "
                    "out and decremented)")
        c.top, c.ten = c.top + 10, True
        return ""
