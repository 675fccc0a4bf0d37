"""Per-tick payloads of run.mcap at a fraction of the cost, byte for byte the same.

Every control tick writes the same messages with other numbers in them. Two encoders keep
the constant parts and fill in only what changed:

- :class:`VectorJson`: ``{"<key>":[floats],"tick":N,"time":T}`` exactly as ``json.dumps``
  (sorted keys, no spaces) writes it, each float's text (``float.__repr__``, what ``json``
  uses) kept per position and recomputed only where the value's bits changed since the last
  tick (most of the state vector is at rest); a vector with a NaN or infinity goes through
  ``json.dumps`` itself.
- :class:`ProtoTemplate`: a Protobuf message of fixed shape whose varying ``double`` fields
  (the slots) and ``timestamp`` fields change per tick. The shape is the reference message,
  built by the ordinary Protobuf classes from sentinel values (slot ``i`` a NaN carrying
  ``i`` in its payload), so the template cannot drift from the reference builder. For each
  pattern of present slots (proto3 leaves out a double whose bits are zero; ``-0.0`` is
  written) and each length of the encoded timestamp, the message is laid out once as a byte
  array with holes; a tick copies the array and writes the doubles and the timestamp into
  their holes. The result equals ``SerializeToString(deterministic=True)`` (field-number
  order, the wire format of ``double``, ``string``, ``bool``, varint and message fields;
  anything else is refused when the template is made), which the tests check on random and
  edge values.
"""

from __future__ import annotations

import json
import struct
from typing import Any

import numpy as np
from google.protobuf.descriptor import FieldDescriptor
from google.protobuf.message import Message

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

_SENTINEL = 0x7FFAB00000000000  # a quiet NaN; the low 32 bits carry the slot index
_SENTINEL_MASK = 0xFFFFFFFF00000000
MAX_LAYOUTS = 256  # presence patterns kept per template (then the cache starts over)


class VectorJson:
    """The JSON text of ``{key: vector, "tick": n, "time": t}``; call :meth:`encode` with
    the ticks of one stream in order (any order is correct, in order is fast)."""

    def __init__(self, key: str):
        if key >= "tick":
            raise ValueError(f"key {key!r} must sort before 'tick'")
        self._head = b"{" + json.dumps(key).encode() + b":["
        self._key = key
        self._bits: np.ndarray | None = None
        self._texts: list[str] = []

    def encode(self, tick: int, time: float, values: Any) -> bytes:
        v = np.asarray(values, dtype=np.float64)
        if not (np.isfinite(v).all() and np.isfinite(time)):
            self._bits = None
            return json.dumps({self._key: v.tolist(), "tick": tick, "time": float(time)},
                              sort_keys=True, separators=(",", ":")).encode()
        bits = v.view(np.uint64)
        floats = v.tolist()
        if self._bits is None or len(self._bits) != len(bits):
            self._texts = [repr(x) for x in floats]
        else:
            texts = self._texts
            for i in np.flatnonzero(bits != self._bits).tolist():
                texts[i] = repr(floats[i])
        self._bits = bits.copy()
        return b"".join((self._head, ",".join(self._texts).encode(), b'],"tick":',
                         str(int(tick)).encode(), b',"time":', repr(float(time)).encode(), b"}"))


def sentinels(n: int) -> list[float]:
    """``n`` distinct NaNs, slot ``i`` carrying ``i``: the inputs a shape is built from."""
    return list(np.array([_SENTINEL | i for i in range(n)], dtype=np.uint64).view(np.float64))


def _slot(value: float) -> int | None:
    bits = struct.unpack("<Q", struct.pack("<d", value))[0]
    return bits & 0xFFFFFFFF if bits & _SENTINEL_MASK == _SENTINEL else None


def varint(n: int) -> bytes:
    if n < 0:
        n += 1 << 64
    out = bytearray()
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def timestamp_bytes(time_ns: int) -> bytes:
    """A ``google.protobuf.Timestamp`` of ``time_ns`` (>= 0) as a field's length and content."""
    s, ns = divmod(int(time_ns), 1_000_000_000)
    body = (b"\x08" + varint(s) if s else b"") + (b"\x10" + varint(ns) if ns else b"")
    return varint(len(body)) + body


_TS = "google.protobuf.Timestamp"
_VARINT = {FieldDescriptor.TYPE_INT64, FieldDescriptor.TYPE_INT32, FieldDescriptor.TYPE_UINT32,
           FieldDescriptor.TYPE_UINT64, FieldDescriptor.TYPE_ENUM, FieldDescriptor.TYPE_BOOL}


class ProtoTemplate:
    """A message of fixed shape; :meth:`encode` with the slot values (float64, in slot order)
    and the time [ns] of its ``timestamp`` fields."""

    def __init__(self, shape: Message, nslots: int):
        self.nslots = nslots
        self.explicit = np.zeros(nslots, dtype=bool)  # slots written even when their bits are 0
        self._tree = self._walk(shape)  # the shape's fields once; laid out per presence pattern
        self._layouts: dict[tuple[bytes, int], tuple[np.ndarray, np.ndarray]] = {}

    def encode(self, time_ns: int, values: Any, ts: bytes | None = None) -> bytes:
        """The message with these slot values; ``ts``: ``timestamp_bytes(time_ns)`` if the
        caller has it already (one per tick for several templates)."""
        v = np.ascontiguousarray(values, dtype=np.float64).reshape(self.nslots)
        present = (v.view(np.uint64) != 0) | self.explicit
        ts = timestamp_bytes(time_ns) if ts is None else ts
        key = (present.tobytes(), len(ts))
        lay = self._layouts.get(key)
        if lay is None:
            if len(self._layouts) >= MAX_LAYOUTS:
                self._layouts.clear()
            lay = self._layouts[key] = self._layout(present, len(ts))
        const, gather = lay
        src = np.concatenate((const, v.view(np.uint8), np.frombuffer(ts, dtype=np.uint8)))
        return src.take(gather).tobytes()

    # -- laying out ------------------------------------------------------------------------
    def _layout(self, present: np.ndarray, ts_len: int) -> tuple[np.ndarray, np.ndarray]:
        """(constant bytes, gather): the message is ``concat(constants, the slot values'
        bytes, the timestamp's bytes)[gather]``."""
        pieces: list[Any] = []
        self._place(self._tree, present.tolist(), ts_len, pieces)
        const = b"".join(p for p in pieces if isinstance(p, bytes))
        values, stamp = len(const), len(const) + 8 * self.nslots
        gather, at = [], 0
        for p in pieces:
            if isinstance(p, bytes):
                gather.append(range(at, at + len(p)))
                at += len(p)
            elif isinstance(p, int):
                gather.append(range(values + 8 * p, values + 8 * p + 8))
            else:
                gather.append(range(stamp, stamp + ts_len))
        idx = np.fromiter((i for r in gather for i in r), dtype=np.intp)
        return np.frombuffer(const, dtype=np.uint8).copy(), idx

    def _place(self, nodes: list[Any], present: list[bool], ts_len: int,
               out: list[Any]) -> int:
        """Append the pieces of ``nodes`` (bytes, a slot number, ``None`` for the timestamp)
        to ``out``; their size [byte]."""
        size = 0
        for node in nodes:
            kind = node[0]
            if kind == "b":
                out.append(node[1])
                size += len(node[1])
            elif kind == "d":
                if present[node[2]]:
                    out += [node[1], node[2]]
                    size += len(node[1]) + 8
            elif kind == "t":
                out += [node[1], None]
                size += len(node[1]) + ts_len
            else:  # a nested message: its tag, its length (known once laid out), its pieces
                inner: list[Any] = []
                n = self._place(node[2], present, ts_len, inner)
                head = node[1] + varint(n)
                out += [head, *inner]
                size += len(head) + n
        return size

    def _walk(self, msg: Message) -> list[Any]:
        """The shape as nodes: ``("b", bytes)`` constant, ``("d", tag, slot)`` a slot,
        ``("t", tag)`` the timestamp, ``("m", tag, nodes)`` a nested message."""
        out: list[Any] = []
        for f, value in msg.ListFields():  # set fields, by field number
            repeated = f.label == FieldDescriptor.LABEL_REPEATED
            if repeated and f.type not in (FieldDescriptor.TYPE_MESSAGE,
                                           FieldDescriptor.TYPE_STRING, FieldDescriptor.TYPE_BYTES):
                raise ValueError(f"{f.full_name}: packed repeated fields are not templated")
            for x in value if repeated else [value]:
                out.append(self._node(f, x))
        return out

    def _node(self, f: FieldDescriptor, x: Any) -> tuple:
        if f.type == FieldDescriptor.TYPE_MESSAGE:
            tag = varint(f.number << 3 | 2)
            return ("t", tag) if f.message_type.full_name == _TS else ("m", tag, self._walk(x))
        if f.type == FieldDescriptor.TYPE_DOUBLE:
            slot = _slot(x)
            if slot is None:
                return ("b", varint(f.number << 3 | 1) + struct.pack("<d", x))
            self.explicit[slot] = f.has_presence
            return ("d", varint(f.number << 3 | 1), slot)
        if f.type in (FieldDescriptor.TYPE_STRING, FieldDescriptor.TYPE_BYTES):
            data = x.encode() if isinstance(x, str) else bytes(x)
            return ("b", varint(f.number << 3 | 2) + varint(len(data)) + data)
        if f.type in _VARINT:
            return ("b", varint(f.number << 3) + varint(int(x)))
        raise ValueError(f"{f.full_name}: field type {f.type} is not templated")
