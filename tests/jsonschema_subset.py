"""A validator for the part of JSON Schema (draft 2020-12) the recorder's schemas use
(``jsonschema`` is not a dependency). A keyword outside that part is an error, so a schema
that starts using one is noticed rather than half checked."""

from __future__ import annotations

from typing import Any

_TYPES = {
    "string": lambda v: isinstance(v, str),
    "integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "number": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
    "boolean": lambda v: isinstance(v, bool),
    "null": lambda v: v is None,
    "array": lambda v: isinstance(v, list),
    "object": lambda v: isinstance(v, dict),
}
_KNOWN = {"$schema", "title", "type", "properties", "required", "additionalProperties", "items",
          "prefixItems", "minItems", "maxItems", "enum", "const", "anyOf"}


def errors(value: Any, schema: dict, at: str = "$") -> list[str]:
    """Where ``value`` breaks ``schema`` (``[]`` when it conforms)."""
    unknown = set(schema) - _KNOWN
    if unknown:
        return [f"{at}: schema keyword(s) not supported: {sorted(unknown)}"]
    if "type" in schema:
        types = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
        if not any(_TYPES[t](value) for t in types):
            return [f"{at}: expected {'|'.join(types)}, got {type(value).__name__}"]
    if "const" in schema and value != schema["const"]:
        return [f"{at}: expected {schema['const']!r}, got {value!r}"]
    if "enum" in schema and value not in schema["enum"]:
        return [f"{at}: {value!r} not one of {schema['enum']}"]
    if "anyOf" in schema:
        found = [errors(value, s, at) for s in schema["anyOf"]]
        if all(found):
            return [f"{at}: matches none of {len(found)} schemas; nearest: "
                    f"{min(found, key=len)[0]}"]
    out: list[str] = []
    if isinstance(value, dict):
        out += _object(value, schema, at)
    if isinstance(value, list):
        out += _array(value, schema, at)
    return out


def _object(value: dict, schema: dict, at: str) -> list[str]:
    props = schema.get("properties", {})
    out = [f"{at}: missing {k!r}" for k in schema.get("required", ()) if k not in value]
    extra = schema.get("additionalProperties", True)
    for k, v in value.items():
        if k in props:
            out += errors(v, props[k], f"{at}.{k}")
        elif extra is False:
            out.append(f"{at}: unexpected property {k!r}")
        elif isinstance(extra, dict):
            out += errors(v, extra, f"{at}.{k}")
    return out


def _array(value: list, schema: dict, at: str) -> list[str]:
    out = []
    if len(value) < schema.get("minItems", 0) or len(value) > schema.get("maxItems", len(value)):
        out.append(f"{at}: {len(value)} items, expected {schema.get('minItems')}.."
                   f"{schema.get('maxItems')}")
    first = schema.get("prefixItems", [])
    for i, v in enumerate(value):
        s = first[i] if i < len(first) else schema.get("items")
        if s is not None:
            out += errors(v, s, f"{at}[{i}]")
    return out
