"""The JSON form of the typed records (frozen dataclasses), and its JSON Schema, from one set
of rules read off the type hints, so a record and its schema cannot drift apart:

- ``str``, ``int``, ``float``, ``bool``, ``None`` as themselves; an enum as its value;
  ``typing.Literal[...]`` as one of its values;
- ``tuple[X, ...]`` as an array of X; ``tuple[A, B]`` as an array of exactly A then B;
- :data:`Pairs` ``[V]`` (``((key, value), ...)``) as an object of V by key;
- a union as any of its members;
- a dataclass as an object of its fields: a field whose default is ``None`` is optional
  (left out while ``None``), every other field is required; a class attribute ``KIND`` (an
  enum) adds a constant ``kind`` property; ``metadata={"json": name}`` renames a field;
- a class registered with :func:`leaf` as its own ``to_json()`` and the schema given.

Used at the edge only (:meth:`icarus.record.CycleRecord.to_json`, the recorder's channel
schemas); performs no I/O.
"""

from __future__ import annotations

import dataclasses
import enum
import types
import typing
from functools import cache
from typing import Annotated, Any

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

OBJECT = "json-object"  # the Annotated marker of Pairs
Scalar = str | int | float | bool | None


class _PairsAlias:
    def __getitem__(self, value: Any) -> Any:
        return Annotated[tuple[tuple[str, value], ...], OBJECT]


Pairs = _PairsAlias()  # Pairs[V]: key -> V, kept as ``((key, value), ...)``
_LEAVES: dict[type, dict] = {}


def leaf(cls: type, schema: dict) -> None:
    """``cls`` has its own ``to_json()``; ``schema`` is the JSON Schema of what it returns."""
    _LEAVES[cls] = schema


@cache
def fields_of(cls: type) -> tuple[tuple[str, str, Any, bool], ...]:
    """(attribute, JSON name, type hint, optional) of each field of a dataclass."""
    hints = typing.get_type_hints(cls, include_extras=True)
    return tuple((f.name, f.metadata.get("json", f.name), hints[f.name], f.default is None)
                 for f in dataclasses.fields(cls))


def to_json(value: Any, hint: Any) -> Any:
    """``value`` (of type ``hint``) in JSON-native form."""
    return converter(hint)(value)


def record_json(obj: Any) -> dict:
    """A dataclass instance as a JSON object (see the module docstring)."""
    return _record_converter(type(obj))(obj)


_PLAIN = frozenset({str, bool, int, float, type(None)})  # classes that are their JSON form


def _plain_ok(hint: Any) -> bool:
    """Whether a value of a :data:`_PLAIN` class is its own JSON form as a ``hint``
    (not so for a ``Pairs`` hint, which wants key-value pairs)."""
    return typing.get_origin(hint) is not Annotated


@cache
def converter(hint: Any):
    """The function giving the JSON form of a value of type ``hint`` (built once per hint:
    what the rules decide from the hint alone is decided here, what depends on the value,
    in the rules' order, when it is converted)."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is Annotated:
        if OBJECT in args[1:]:
            (vtype,) = typing.get_args(typing.get_args(args[0])[0])[1:]
            conv, plain = converter(vtype), _plain_ok(vtype)
            return lambda value: {k: v if plain and v.__class__ in _PLAIN else conv(v)
                                  for k, v in value}
        return converter(args[0])
    rest = _by_hint(hint, origin, args)

    def conv(value):
        if isinstance(value, enum.Enum):
            return value.value
        if value is None or isinstance(value, (str, bool, int, float)):
            return value
        if type(value) in _LEAVES:
            return value.to_json()
        if dataclasses.is_dataclass(value):
            return record_json(value)
        return rest(value)

    return conv


def _by_hint(hint: Any, origin: Any, args: tuple):
    """What :func:`converter`'s function does with a value that is no enum, scalar, leaf
    or dataclass: by ``hint``, a union's one other member, or a tuple's items."""
    if origin in (typing.Union, types.UnionType):
        rest = [a for a in args if a is not type(None)]
        if len(rest) != 1:
            def ambiguous(value):
                raise TypeError(f"{type(value).__name__} of {hint}: which member is ambiguous")
            return ambiguous
        return lambda value: converter(rest[0])(value)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            item, plain = converter(args[0]), _plain_ok(args[0])
            return lambda value: [v if plain and v.__class__ in _PLAIN else item(v)
                                  for v in value]
        items = tuple(converter(a) for a in args)
        return lambda value: [c(v) for v, c in zip(value, items, strict=True)]

    def unknown(value):
        raise TypeError(f"no JSON form for {hint!r}")
    return unknown


@cache
def _record_converter(cls: type):
    """:func:`record_json` of instances of ``cls``."""
    fields = tuple((attr, name, converter(hint), optional, _plain_ok(hint))
                   for attr, name, hint, optional in fields_of(cls))
    kind = hasattr(cls, "KIND")

    def conv(obj) -> dict:
        out = {"kind": cls.KIND.value} if kind else {}
        for attr, name, c, optional, plain in fields:
            v = getattr(obj, attr)
            if v is None and optional:
                continue
            out[name] = v if plain and v.__class__ in _PLAIN else c(v)
        return out

    return conv


_SIMPLE = {str: "string", bool: "boolean", int: "integer", float: "number",
           type(None): "null"}


def schema_of(hint: Any) -> dict:
    """The JSON Schema of the JSON form of ``hint``."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is Annotated:
        if OBJECT in args[1:]:
            (vtype,) = typing.get_args(typing.get_args(args[0])[0])[1:]
            return {"type": "object", "additionalProperties": schema_of(vtype)}
        return schema_of(args[0])
    if hint in _SIMPLE:
        return {"type": _SIMPLE[hint]}
    if hint in _LEAVES:
        return _LEAVES[hint]
    if isinstance(hint, type) and issubclass(hint, enum.Enum):
        return {"enum": [m.value for m in hint]}
    if origin is typing.Literal:
        return {"enum": list(args)}
    if origin in (typing.Union, types.UnionType):
        if all(a in _SIMPLE for a in args):
            return {"type": [_SIMPLE[a] for a in args]}
        return {"anyOf": [schema_of(a) for a in args]}
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return {"type": "array", "items": schema_of(args[0])}
        return {"type": "array", "prefixItems": [schema_of(a) for a in args],
                "minItems": len(args), "maxItems": len(args)}
    if dataclasses.is_dataclass(hint):
        return record_schema(hint)
    raise TypeError(f"no JSON Schema for {hint!r}")


def record_schema(cls: type, title: str | None = None) -> dict:
    """The JSON Schema of a dataclass's JSON form (an object; no other properties)."""
    props: dict[str, Any] = {}
    required = []
    if hasattr(cls, "KIND"):
        props["kind"] = {"const": cls.KIND.value}
        required.append("kind")
    for _, name, hint, optional in fields_of(cls):
        props[name] = schema_of(hint)
        if not optional:
            required.append(name)
    out = {"title": title} if title else {}
    return {**out, "type": "object", "properties": props, "required": required,
            "additionalProperties": False}


def object_schema(title: str, fields: dict[str, Any]) -> dict:
    """The JSON Schema of an object with these fields (name -> type hint), all required."""
    return {"title": title, "type": "object",
            "properties": {k: schema_of(t) for k, t in fields.items()},
            "required": list(fields), "additionalProperties": False}
