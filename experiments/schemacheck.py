"""Checks of config keys and values against :mod:`experiments.schema`, on plain data: what
argv sets, what a user's config file holds, what Hydra composed. Nothing here reads files.

Every message starts with the dotted key and says what was expected.
"""

from __future__ import annotations

import dataclasses
import difflib
import enum
import functools
import math
import re
import types
import typing
from typing import Any

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback
from icarus.sexpr import Atom, SList, read

from .schema import MAX_SETTLE_TICKS, RANGES, Config, SchemaError, mujoco_config_class

_FREE_NUMBERS = ("layout.blocks.",)  # block coordinates: the layout's own checks name the block
_KEY = re.compile(r"[A-Za-z][A-Za-z0-9_]*|[0-9]+")


def _unwrap(tp: Any) -> tuple[Any, bool]:
    """``Optional[T]`` -> ``(T, True)``; anything else -> ``(tp, False)``."""
    args = typing.get_args(tp)
    if typing.get_origin(tp) in (typing.Union, types.UnionType) and type(None) in args:
        rest = [a for a in args if a is not type(None)]
        return (rest[0] if len(rest) == 1 else Any), True
    return tp, False


@functools.lru_cache(maxsize=256)
def _hints(cls: type) -> dict[str, Any]:
    """A schema class's field types (computed once per class: a sweep checks every job's
    config; the dict is only read)."""
    try:
        return typing.get_type_hints(cls)
    except (NameError, TypeError):
        return {f.name: f.type for f in dataclasses.fields(cls)}


def type_at(path: list[str], root: type = Config) -> Any:
    """The schema type of a dotted key (``Any`` below a free mapping), or raise SchemaError
    naming the first unknown part and the valid keys there."""
    tp: Any = root
    for i, part in enumerate(path):
        tp, _ = _unwrap(tp)
        where = ".".join(path[: i + 1])
        if not _KEY.fullmatch(part):
            why = ("keys such as _target_ make Hydra import and call code"
                   if part.startswith("_") else "keys are letters, digits and _")
            raise SchemaError(f"{where}: key {part!r} is not allowed ({why})")
        if dataclasses.is_dataclass(tp):
            hints = _hints(tp)
            if part not in hints:
                near = difflib.get_close_matches(part, hints, n=1)
                hint = f" (did you mean {'.'.join([*path[:i], near[0]])}?)" if near else ""
                raise SchemaError(f"{where}: unknown key{hint}; valid keys"
                                  f"{' of ' + '.'.join(path[:i]) if i else ''}: "
                                  f"{', '.join(sorted(hints))}")
            tp = hints[part]
        elif typing.get_origin(tp) is list:
            if not part.isdigit():
                raise SchemaError(f"{where}: expected a list index, got {part!r}")
            tp = typing.get_args(tp)[0]
        elif tp is Any or typing.get_origin(tp) is dict:
            tp = Any
        else:
            raise SchemaError(f"{'.'.join(path[:i])}: is a single value, it has no key {part!r}")
    return tp


def value_errors(path: str, value: Any, tp: Any = None) -> list[str]:
    """Problems of ``value`` at dotted key ``path`` (``tp``: its schema type, looked up if
    not given): unknown keys at any depth, keys that are not plain names, ``${...}``
    interpolation in any string, numbers of the wrong kind, not finite or out of range."""
    if tp is None:
        try:
            tp = type_at(path.split(".") if path else [])
        except SchemaError as exc:
            return [str(exc)]
    tp, optional = _unwrap(tp)
    if value is None:
        return [] if optional or tp is Any else [f"{path}: a value is required, got null"]
    if dataclasses.is_dataclass(tp) or tp is Any or typing.get_origin(tp) is dict:
        if isinstance(value, dict):
            out = []
            for k, v in value.items():
                sub = f"{path}.{k}" if path else str(k)
                try:
                    sub_tp = type_at([str(k)], tp) if isinstance(k, str) else None
                except SchemaError as exc:
                    out.append(f"{path + '.' if path else ''}{exc}")
                    continue
                if sub_tp is None:
                    out.append(f"{sub}: keys must be names, got {k!r}")
                    continue
                out += value_errors(sub, v, sub_tp)
            return out
        if dataclasses.is_dataclass(tp):
            return [f"{path}: expected a mapping of {', '.join(sorted(_hints(tp)))}, "
                    f"got {value!r:.80}"]
    if isinstance(value, dict):
        return [f"{path}: expected a single value, got a mapping {value!r:.80}"]
    if isinstance(value, list):
        if tp is not Any and typing.get_origin(tp) is not list:
            return [f"{path}: expected a single value, got a list"]
        item = typing.get_args(tp)[0] if typing.get_origin(tp) is list else Any
        return [e for i, v in enumerate(value) for e in value_errors(f"{path}.{i}", v, item)]
    if typing.get_origin(tp) is list:
        return [f"{path}: expected a list, got {value!r:.80}"]
    return _scalar_errors(path, value, tp)


def _scalar_errors(path: str, value: Any, tp: Any) -> list[str]:
    if tp is bool:  # a switch (sim.scene.collisions, sim.scene.sleep): 2 or "no" is not one
        return [] if isinstance(value, bool) else [
            f"{path}: expected true or false, got {value!r:.80}"]
    if isinstance(value, str):
        if "${" in value:
            return [f"{path}: interpolation ('${{...}}') is not allowed in values, got "
                    f"{value!r:.80}"]
        if isinstance(tp, type) and issubclass(tp, enum.Enum) and value not in tp.__members__:
            return [f"{path}: expected one of {', '.join(tp.__members__)}, got {value!r:.80}"]
        if tp in (int, float):
            return [f"{path}: expected {'an integer' if tp is int else 'a number'}, "
                    f"got {value!r:.80}"]
        return goal_errors(value) if path == "goal" else []
    if tp in (int, float) or (tp is Any and isinstance(value, (int, float))):
        if isinstance(value, bool) or (tp is int and not isinstance(value, int)):
            if tp is Any:
                return []
            return [f"{path}: expected {'an integer' if tp is int else 'a number'}, "
                    f"got {value!r}"]
        if path.startswith(_FREE_NUMBERS):
            return []
        if not math.isfinite(value):
            return [f"{path}: expected a finite number, got {value}"]
        return _range_errors(path, value)
    return []


def _range_errors(path: str, value: float) -> list[str]:
    rng = RANGES.get(path)
    if rng is None:
        return []
    lo, hi, lo_open = rng
    if (lo is not None and (value < lo or (lo_open and value == lo))) or value > hi:
        low = "" if lo is None else f"{'>' if lo_open else '>='} {_num(lo)} and "
        return [f"{path}: expected a number {low}<= {_num(hi)}, got {_num(value)}"]
    return []


def _num(x: float) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def goal_errors(text: str) -> list[str]:
    """A goal is ``(concept arg ...)`` whose arguments are symbols or ``?variables``; a
    goal that does not parse is left to the run's parser (its message has line:column)."""
    try:
        forms = read(text, "<config goal>")
    except Exception:  # noqa: BLE001 - the run's own goal parser reports it with its place
        return []
    if len(forms) != 1 or not isinstance(forms[0], SList):
        return []
    items = forms[0].items
    if (items and isinstance(items[0], SList)) or _is_not(forms[0]):
        # a conjunction ((on a b) (not (on ?x c))), or one negated literal: each literal
        for g in (items if isinstance(items[0], SList) else [forms[0]]):
            lit = g.items[1] if _is_not(g) else g
            errors = goal_errors(_form_text(lit)) if isinstance(lit, SList) else []
            if errors:
                return errors
        return []
    for i, a in enumerate(forms[0].items[1:], 1):
        if not isinstance(a, Atom) or not a.is_symbol:
            kind = "a list" if isinstance(a, SList) else "a number"
            return [f"goal {text!r}: argument {i} must be a symbol or a ?variable, got "
                    f"{kind} ({_form_text(a)})"]
    return []


def _is_not(form: Any) -> bool:
    """``(not (...))``."""
    return (isinstance(form, SList) and len(form.items) == 2 and isinstance(form.items[0], Atom)
            and form.items[0].value == "not" and isinstance(form.items[1], SList))


def _form_text(a: Any) -> str:
    if isinstance(a, SList):
        return "(" + " ".join(_form_text(x) for x in a.items) + ")"
    return str(a.value)


def config_errors(data: dict[str, Any]) -> list[str]:
    """Every problem of a composed config (plain data, no ``hydra`` key): keys, values and
    the cross-field limits that need effective values (the settle time in control ticks)."""
    out = value_errors("", {k: v for k, v in data.items() if k != "hydra"})
    out += solver_errors(data.get("solver"))
    sim = data.get("sim") or {}
    cls = mujoco_config_class()
    if not out and str(sim.get("kind")) == "mujoco" and cls is not None:
        d = cls()
        dt = (sim.get("timestep") or getattr(d, "timestep", 0.002)) * (
            sim.get("control_decimation") or getattr(d, "control_decimation", 1))
        settle = sim.get("settle_time")
        settle = getattr(d, "settle_time", 0.0) if settle is None else settle
        if dt > 0 and settle / dt > MAX_SETTLE_TICKS:
            out.append(f"sim.settle_time: {settle:g} s is {settle / dt:.0f} control ticks of "
                       f"{dt:g} s; at most {MAX_SETTLE_TICKS} (lower it or raise the timestep)")
    return out


GROUNDED_VARIANTS = ("original",)  # the variants that take goal bindings chosen up front


def solver_errors(solver: Any) -> list[str]:
    """Solver settings that are valid alone but meaningless together: grounding the goal up
    front (``name``, ``random``) is a baseline for the ``original`` solver, which cannot bind
    goal variables; ``extended`` and ``optimal`` exist to choose those bindings, and given a
    grounded goal they have nothing to choose and fail on it."""
    if not isinstance(solver, dict):
        return []
    variant, grounding = str(solver.get("variant")), str(solver.get("grounding", "none"))
    if grounding in ("none", "None") or variant in GROUNDED_VARIANTS:
        return []
    return [f"solver.grounding: {grounding!r} is only for solver.variant original (the "
            f"{variant} solver chooses the goal's bindings itself; grounded up front it has "
            f"nothing to choose and fails); use solver=original_grounded or "
            f"solver=original_random, or solver.grounding=none"]
