"""A small interpreter for ``:tests`` and action arguments over a fixed vocabulary.

Never Python ``eval``/``exec``: expressions are compiled to closures over this table.

Numeric comparison uses a tolerance ``tol`` [m] (default 0.005): physics never puts two
blocks at exactly equal coordinates, so ``(= a b)``/``equal`` hold when ``|a - b| <= tol``,
``(<= a b)`` when ``a <= b + tol``, ``(< a b)`` when ``a < b - tol`` (and mirrored for
``>=``/``>``). With the 0.05 m blocks this accepts blocks within +-3 mm of their ideal spot
and rejects blocks 1 cm off.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .errors import EvalError
from .terms import Call, Expr, Var, lisp_value

Fn = Callable[[Mapping[Var, object]], object]

# name -> (min args, max args or None)
FUNCTIONS: dict[str, tuple[int, int | None]] = {
    "+": (0, None), "-": (1, None), "*": (0, None), "/": (1, None),
    "1+": (1, 1), "1-": (1, 1), "abs": (1, 1), "min": (1, None), "max": (1, None),
    "=": (2, None), "/=": (2, 2), "<": (2, None), ">": (2, None), "<=": (2, None),
    ">=": (2, None), "eq": (2, 2), "equal": (2, 2), "neq": (2, 2), "null": (1, 1),
    "not": (1, 1), "and": (0, None), "or": (0, None),
}  # fmt: skip

DEFAULT_TOLERANCE = 0.005  # [m]


def check_arity(fn: str, n: int) -> str | None:
    lo, hi = FUNCTIONS[fn]
    if n < lo or (hi is not None and n > hi):
        want = f"{lo}" if lo == hi else (f"at least {lo}" if hi is None else f"{lo} to {hi}")
        return f"({fn} ...) takes {want} argument(s), got {n}"
    return None


def _num(x, fn: str):
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise EvalError(f"({fn} ...) expects numbers, got {x!r}")
    return x


def _truthy(x) -> bool:
    """Lisp truth: everything but nil (the symbol; Python None/False stand for it too)."""
    return x is not None and x is not False and x != "nil"


UNBOUND = object()  # an empty slot of a slot-indexed environment


def compile_expr(e: Expr, tol: float = DEFAULT_TOLERANCE, slots: Mapping[Var, int] | None = None) -> Fn:
    """Compile an expression into a function of the bindings: a mapping Var -> value, or,
    with ``slots`` (Var -> index), a list indexed by slot (the matcher's fast path)."""
    if isinstance(e, Var):
        if slots is not None:
            i = slots[e]

            def slot(env, _i=i, _v=e):
                x = env[_i]
                if x is UNBOUND:
                    raise EvalError(f"variable {_v} is unbound")
                return x
            return slot

        def var(b, _v=e):
            try:
                return b[_v]
            except KeyError:
                raise EvalError(f"variable {_v} is unbound") from None
        return var
    if not isinstance(e, Call):
        return lambda b, _c=e: _c
    args = tuple(compile_expr(a, tol, slots) for a in e.args)
    fn = e.fn
    if fn == "and":
        def f_and(b):
            r = True
            for a in args:
                r = a(b)
                if not _truthy(r):
                    return None
            return r
        return f_and
    if fn == "or":
        def f_or(b):
            for a in args:
                r = a(b)
                if _truthy(r):
                    return r
            return None
        return f_or
    if len(args) == 2 and fn in _FAST2:
        return _fast2(fn, _operand(e.args[0], args[0], fn, slots),
                      _operand(e.args[1], args[1], fn, slots), tol)
    if len(args) == 2 and fn in ("eq", "equal"):
        a0, a1 = args
        return lambda b: True if _eqv(tol, a0(b), a1(b)) else None
    op = _OPS[fn]
    if len(args) == 2:
        a0, a1 = args
        return lambda b: op(tol, (a0(b), a1(b)))
    if len(args) == 3:
        a0, a1, a2 = args
        return lambda b: op(tol, (a0(b), a1(b), a2(b)))
    return lambda b: op(tol, tuple(a(b) for a in args))


_FAST2 = {"+", "-", "*", "<", ">", "<=", ">=", "="}


def _operand(e: Expr, compiled: Fn, fn: str, slots) -> Fn:
    """The numeric value of the argument ``e`` of ``fn`` (``compiled``: its function): a
    slot read and checked in one function (as ``compiled`` then :func:`_num` would)."""
    if isinstance(e, Var) and slots is not None:
        i = slots[e]

        def slot_num(env):
            x = env[i]
            if x.__class__ is float or x.__class__ is int:
                return x
            if x is UNBOUND:
                raise EvalError(f"variable {e} is unbound")
            return _num(x, fn)

        return slot_num

    def num(b):
        x = compiled(b)
        if x.__class__ is float or x.__class__ is int:
            return x
        return _num(x, fn)

    return num


def _fast2(fn: str, a0: Fn, a1: Fn, tol: float) -> Fn:
    """Binary arithmetic and comparison without building argument tuples (``a0``, ``a1``:
    the arguments' numeric values, :func:`_operand`)."""
    if fn == "+":
        return lambda b: a0(b) + a1(b)
    if fn == "-":
        return lambda b: a0(b) - a1(b)
    if fn == "*":
        return lambda b: a0(b) * a1(b)
    if fn == "<":
        return lambda b: True if a0(b) < a1(b) - tol else None
    if fn == ">":
        return lambda b: True if a0(b) > a1(b) + tol else None
    if fn == "<=":
        return lambda b: True if a0(b) <= a1(b) + tol else None
    if fn == ">=":
        return lambda b: True if a0(b) >= a1(b) - tol else None
    return lambda b: True if abs(a0(b) - a1(b)) <= tol else None


def _eqv(tol, x, y) -> bool:
    """Numbers within ``tol``; anything else equal as a language value (a test's Python
    True is the symbol t, None is nil); a number never equals a symbol."""
    x, y = lisp_value(x), lisp_value(y)
    if isinstance(x, (int, float)) and isinstance(y, (int, float)):
        return abs(x - y) <= tol
    return x == y


def _chain(test):
    def op(tol, xs):
        xs = [_num(x, "comparison") for x in xs]
        return True if all(test(tol, a, b) for a, b in zip(xs, xs[1:], strict=False)) else None
    return op


def _sub(tol, xs):
    xs = [_num(x, "-") for x in xs]
    return -xs[0] if len(xs) == 1 else xs[0] - sum(xs[1:])


def _div(tol, xs):
    xs = [_num(x, "/") for x in xs]
    try:
        if len(xs) == 1:
            return 1 / xs[0]
        r = xs[0]
        for x in xs[1:]:
            r = r / x
        return r
    except ZeroDivisionError:
        raise EvalError("(/ ...) division by zero") from None


def _mul(tol, xs):
    r = 1
    for x in xs:
        r = r * _num(x, "*")
    return r


_OPS = {
    "+": lambda tol, xs: sum(_num(x, "+") for x in xs),
    "-": _sub,
    "*": _mul,
    "/": _div,
    "1+": lambda tol, xs: _num(xs[0], "1+") + 1,
    "1-": lambda tol, xs: _num(xs[0], "1-") - 1,
    "abs": lambda tol, xs: abs(_num(xs[0], "abs")),
    "min": lambda tol, xs: min(_num(x, "min") for x in xs),
    "max": lambda tol, xs: max(_num(x, "max") for x in xs),
    "=": _chain(lambda tol, a, b: abs(a - b) <= tol),
    "/=": lambda tol, xs: True if abs(_num(xs[0], "/=") - _num(xs[1], "/=")) > tol else None,
    "<": _chain(lambda tol, a, b: a < b - tol),
    ">": _chain(lambda tol, a, b: a > b + tol),
    "<=": _chain(lambda tol, a, b: a <= b + tol),
    ">=": _chain(lambda tol, a, b: a >= b - tol),
    "eq": lambda tol, xs: True if _eqv(tol, xs[0], xs[1]) else None,
    "equal": lambda tol, xs: True if _eqv(tol, xs[0], xs[1]) else None,
    "neq": lambda tol, xs: None if _eqv(tol, xs[0], xs[1]) else True,
    "null": lambda tol, xs: None if _truthy(xs[0]) else True,
    "not": lambda tol, xs: None if _truthy(xs[0]) else True,
}

assert set(_OPS) | {"and", "or"} == set(FUNCTIONS)
