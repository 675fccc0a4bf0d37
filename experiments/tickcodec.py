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

Two more share work between the messages of a tick: :class:`TickJson` formats the state
vector once and takes the controls' texts (``mjSTATE_INTEGRATION`` holds ``ctrl``) and the
time's (``state[0]``) from it wherever the bits are the same; :class:`ProtoBundle` lays out
several templates as one gather from one vector of values, so the robot's four per-tick
messages are one ``take`` (``/scene`` and ``/tf`` read the same block poses). Bundles are kept
per process by the content of their shapes (:func:`bundle`).
"""

from __future__ import annotations

import json
import math
import struct
from typing import Any

import numpy as np
from google.protobuf.descriptor import FieldDescriptor
from google.protobuf.message import Message
from numpy.lib.stride_tricks import sliding_window_view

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
        self._head = "{" + json.dumps(key) + ":["
        self._key = key
        self._bits: np.ndarray | None = None  # the bits ``texts`` are the reprs of
        self.texts: list[str] = []

    def encode(self, tick: int, time: float, values: Any, time_text: str | None = None) -> bytes:
        """``time_text``: ``repr(float(time))`` if the caller has it (the same number)."""
        v = np.ascontiguousarray(values, dtype=np.float64)
        if not self.update(v) or not math.isfinite(time):
            return self.plain(tick, time, v)
        return self.text(tick, repr(float(time)) if time_text is None else time_text)

    def plain(self, tick: int, time: float, v: np.ndarray) -> bytes:
        """Through ``json.dumps`` (a NaN or an infinity: ``NaN``, ``Infinity``); no texts kept."""
        self._bits = None
        return json.dumps({self._key: v.tolist(), "tick": tick, "time": float(time)},
                          sort_keys=True, separators=(",", ":")).encode()

    def text(self, tick: int, time_text: str, texts: list[str] | None = None) -> bytes:
        """The message of the current :attr:`texts` (or these ``texts``)."""
        body = ",".join(self.texts if texts is None else texts)
        return f'{self._head}{body}],"tick":{int(tick)},"time":{time_text}}}'.encode()

    def bits(self) -> np.ndarray | None:
        """The bits :attr:`texts` are the reprs of (None: no texts kept)."""
        return self._bits

    def update(self, v: np.ndarray) -> bool:
        """Make :attr:`texts` the reprs of ``v``: only where the bits changed. False (and
        nothing kept) if ``v`` holds a NaN or an infinity."""
        bits, prev = v.view(np.uint64), self._bits
        if prev is None or len(prev) != len(bits):
            if not np.isfinite(v).all():
                return False
            self.texts = list(map(repr, v.tolist()))
            self._bits = bits.copy()
            return True
        changed = np.flatnonzero(bits != prev)
        if len(changed):
            new = v[changed]
            if not np.isfinite(new).all():
                return False
            texts = self.texts
            for i, text in zip(changed.tolist(), map(repr, new.tolist()), strict=True):
                texts[i] = text
            prev[changed] = bits[changed]
        return True


class TickJson:
    """``/mujoco/state`` and ``/mujoco/ctrl`` of one tick in one formatting pass: the state
    vector's float texts (:class:`VectorJson`) serve the time (``state[0]``, the same number)
    and the controls wherever they are the same bits as a run of the state
    (``mjSTATE_INTEGRATION`` holds ``ctrl``); anything else is formatted on its own."""

    def __init__(self, state_key: str = "state", ctrl_key: str = "ctrl"):
        self.state, self.ctrl = VectorJson(state_key), VectorJson(ctrl_key)
        self._at: int | None = None  # where ctrl sits in the state vector (last found)

    def encode(self, tick: int, time: float, state: Any, ctrl: Any) -> tuple[bytes, bytes]:
        s = np.ascontiguousarray(state, dtype=np.float64)
        c = np.ascontiguousarray(ctrl, dtype=np.float64)
        t = float(time)
        if not self.state.update(s) or not math.isfinite(t):
            return self.state.plain(tick, t, s), self.ctrl.encode(tick, t, c)
        bits = self.state.bits()
        shared = len(s) and np.float64(t).view(np.uint64) == bits[0]
        t_text = self.state.texts[0] if shared else repr(t)
        out = self.state.text(tick, t_text)
        at = self._find(bits, c.view(np.uint64))
        if at is None:
            return out, self.ctrl.encode(tick, t, c, t_text)
        return out, self.ctrl.text(tick, t_text, self.state.texts[at:at + len(c)])

    def _find(self, bits: np.ndarray, cbits: np.ndarray) -> int | None:
        """Where ``cbits`` is a run of ``bits``: the last place found if it still is, else
        searched (None: nowhere, or an empty control vector)."""
        n, at = len(cbits), self._at
        if n == 0 or n > len(bits):
            return None
        if at is not None and at + n <= len(bits) and \
                bits[at:at + n].tobytes() == cbits.tobytes():
            return at
        hits = np.flatnonzero((sliding_window_view(bits, n) == cbits).all(axis=1))
        self._at = int(hits[0]) if len(hits) else None
        return self._at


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


def _laid_out(layouts: dict, present: np.ndarray, ts: bytes, make: Any) -> Any:
    """The layout for this presence pattern and timestamp length: kept, or ``make``-d
    (at most :data:`MAX_LAYOUTS` kept, then the cache starts over)."""
    key = (present.tobytes(), len(ts))
    lay = layouts.get(key)
    if lay is None:
        if len(layouts) >= MAX_LAYOUTS:
            layouts.clear()
        lay = layouts[key] = make(present, len(ts))
    return lay


def _gather(const: np.ndarray, v: np.ndarray, ts: bytes, gather: np.ndarray) -> bytes:
    """``concat(const, the values' bytes, the timestamp's bytes)[gather]``."""
    src = np.concatenate((const, v.view(np.uint8), np.frombuffer(ts, dtype=np.uint8)))
    return src.take(gather).tobytes()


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
        const, gather = _laid_out(self._layouts, present, ts, self._layout)
        return _gather(const, v, ts, gather)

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


class ProtoBundle:
    """Several templates encoded together, in one gather: the messages of a tick from one
    vector of values (template ``j`` reads its slot ``s`` from ``values[maps[j][s]]``, so two
    messages that carry the same numbers read them from the same place) and one timestamp.
    Each message equals its template's :meth:`ProtoTemplate.encode`."""

    def __init__(self, templates: list[ProtoTemplate], maps: list[Any]):
        self.templates = list(templates)
        self.maps = [np.asarray(m, dtype=np.intp).reshape(t.nslots)
                     for t, m in zip(self.templates, maps, strict=True)]
        self.nvalues = 1 + max((int(m.max()) for m in self.maps if len(m)), default=-1)
        self._layouts: dict[tuple[bytes, int], tuple[np.ndarray, np.ndarray, list[int]]] = {}

    def encode(self, values: np.ndarray, ts: bytes) -> list[bytes]:
        """The messages (in template order) of these values and this ``timestamp_bytes``."""
        v = np.ascontiguousarray(values, dtype=np.float64).reshape(self.nvalues)
        present = v.view(np.uint64) != 0
        const, gather, cuts = _laid_out(self._layouts, present, ts, self._layout)
        out = _gather(const, v, ts, gather)
        return [out[a:b] for a, b in zip(cuts, cuts[1:], strict=False)]

    def _layout(self, present: np.ndarray, ts_len: int) -> tuple[np.ndarray, np.ndarray,
                                                                  list[int]]:
        """Each template's layout, its indices moved into one source: ``concat(every
        template's constants, the values' bytes, the timestamp's bytes)``."""
        lays = [t._layout(present[m] | t.explicit, ts_len)
                for t, m in zip(self.templates, self.maps, strict=True)]
        nconst = sum(len(c) for c, _ in lays)
        values, stamp = nconst, nconst + 8 * self.nvalues
        parts, cuts, at = [], [0], 0
        for t, m, (c, g) in zip(self.templates, self.maps, lays, strict=True):
            own_values, own_stamp = len(c), len(c) + 8 * t.nslots
            moved = np.empty_like(g)
            is_const, is_stamp = g < own_values, g >= own_stamp
            is_value = ~(is_const | is_stamp)
            moved[is_const] = at + g[is_const]
            rel = g[is_value] - own_values
            moved[is_value] = values + 8 * m[rel // 8] + rel % 8
            moved[is_stamp] = stamp + g[is_stamp] - own_stamp
            parts.append(moved)
            cuts.append(cuts[-1] + len(g))
            at += len(c)
        const = np.concatenate([c for c, _ in lays]) if lays else np.zeros(0, np.uint8)
        gather = np.concatenate(parts) if parts else np.zeros(0, np.intp)
        return const, gather.astype(np.intp), cuts


_BUNDLES: dict[tuple, ProtoBundle] = {}
MAX_BUNDLES = 4  # bundles kept per process (then the cache starts over; each holds up to
# MAX_LAYOUTS layouts of a few 10 KB)


def bundle(shapes: list[tuple[Message, int]], maps: list[Any]) -> ProtoBundle:
    """The :class:`ProtoBundle` of these reference shapes (message, number of slots) and slot
    maps, kept per process by content (the message type and its deterministic serialization,
    which holds the sentinels: equal keys, equal templates), so the runs of one process lay
    out each presence pattern once."""
    key = tuple((m.DESCRIPTOR.full_name, m.SerializeToString(deterministic=True), n)
                for m, n in shapes)
    key += tuple(np.asarray(m, dtype=np.intp).tobytes() for m in maps)
    found = _BUNDLES.get(key)
    if found is None:
        if len(_BUNDLES) >= MAX_BUNDLES:
            _BUNDLES.clear()
        found = _BUNDLES[key] = ProtoBundle([ProtoTemplate(m, n) for m, n in shapes], maps)
    return found
