"""``replay.py --verify``: the whole file checked, then re-executed and compared.

1. :func:`mcapcheck.check`: framing, CRCs, summary section, trailing bytes. A damaged file is
   compared with the re-execution as far as it is readable and never passes.
2. The run's spec is rebuilt from the recording (config and knowledge texts as recorded); a
   config hash that does not match says which metadata contradicts which.
3. Re-execution: every message (field by field), every metadata record, then the two files
   byte for byte, so a change in bytes no check reads (the header, metadata values) is found
   and located too.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from typing import Any

from experiments import mcapio, pipeline
from experiments.mcapfields import kind, metadata_spans, record_at
from experiments.recorded import recorded_spec
from experiments.recorder import DETERMINISTIC_TOPICS
from experiments.spec import RunSpec
from icarus.errors import IcarusError


# -- comparing ---------------------------------------------------------------------------------
def diff(a: Any, b: Any, path: str = "") -> tuple[str, Any, Any] | None:
    """The first differing field path, with both values (``None`` when equal)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return (f"{path}.{k}".lstrip("."), a.get(k, "<missing>"), b.get(k, "<missing>"))
            d = diff(a[k], b[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        for i, (x, y) in enumerate(zip(a, b, strict=False)):
            d = diff(x, y, f"{path}[{i}]")
            if d:
                return d
        if len(a) != len(b):
            return (f"{path}.length".lstrip("."), len(a), len(b))
        return None
    if a != b or type(a) is not type(b):
        return (path.lstrip(".") or "<message>", a, b)
    return None


def _messages(original: mcapio.Recording, again: mcapio.Recording) -> tuple[int, str | None]:
    a = [m for m in original.messages if m.topic in DETERMINISTIC_TOPICS]
    b = [m for m in again.messages if m.topic in DETERMINISTIC_TOPICS]
    cycle = 0
    for i, (x, y) in enumerate(zip(a, b, strict=False)):
        xj = x.decoded()  # JSON channels parsed, Foxglove Protobuf ones decoded to dicts
        if isinstance(xj, dict) and isinstance(xj.get("cycle"), int):
            cycle = xj["cycle"]
        if x.topic != y.topic:
            return i, f"message {i} (cycle {cycle}): channel {x.topic} recorded, {y.topic} replayed"
        d = diff(xj, y.decoded())
        if d is None and x.data != y.data:  # e.g. -0.0 vs 0.0, key order, spacing
            d = ("<protobuf bytes>" if x.encoding == "protobuf" else "<json bytes>",
                 x.data.hex(), y.data.hex())
        if d is None and x.log_time != y.log_time:
            d = ("log_time", x.log_time, y.log_time)
        if d is not None:
            field, va, vb = d
            return i, (f"divergence at message {i}: cycle {cycle}, channel {x.topic}, field "
                       f"{field}: recorded {json.dumps(va)}, replayed {json.dumps(vb)}")
    if len(a) != len(b) or len(original.messages) != len(again.messages):
        return min(len(a), len(b)), (
            f"message count differs: recorded {len(original.messages)}, replayed "
            f"{len(again.messages)} (after cycle {cycle})")
    return len(a), None


def _metadata(original: mcapio.Recording, again: mcapio.Recording, data: bytes) -> str | None:
    spans = metadata_spans(data)
    for name in list(original.metadata) + [n for n in again.metadata if n not in original.metadata]:
        ra, rb = original.metadata.get(name), again.metadata.get(name)
        if ra != rb:
            d = diff(ra, rb) or (name, ra, rb)
            where = f" (bytes {spans[name][0]}..{spans[name][1]})" if name in spans else ""
            return (f"metadata {name}{where} differs from the re-execution: field {d[0]}: "
                    f"recorded {_short(d[1])}, replayed {_short(d[2])}")
    return None


def _short(v: Any, n: int = 120) -> str:
    s = json.dumps(v)
    return s if len(s) <= n else s[:n] + f"... ({len(s)} characters)"


def _bytes(data: bytes, again: bytes) -> str | None:
    """Where the file first differs from its re-execution, when nothing else did."""
    if data == again:
        return None
    step, i = 1 << 16, 0
    while data[i:i + step] == again[i:i + step]:
        i += step
    i += next((j for j, (x, y) in enumerate(zip(data[i:i + step], again[i:i + step],
                                                strict=False)) if x != y),
              min(len(data), len(again)) - i)
    rec = record_at(data, i)
    where = (f"in the {kind(rec[2])} at bytes {rec[0]}..{rec[1]}" if rec
             else "in the magic bytes")
    return (f"the file differs from its re-execution at byte {i} ({where}; recorded "
            f"{data[i:i + 8]!r}, replayed {again[i:i + 8]!r}; file {len(data)} bytes, "
            f"re-execution {len(again)}) though every message and metadata record compares "
            "equal")


# -- verify ----------------------------------------------------------------------------------
def _execute(spec: RunSpec) -> bytes:
    with tempfile.TemporaryDirectory(prefix="icarus-replay-") as tmp:
        pipeline.execute(spec, tmp, rrd=False)
        return (Path(tmp) / pipeline.MCAP).read_bytes()


def verify(path: Path) -> tuple[int, str | None]:
    """(messages compared, first damage or divergence as a line, or ``None``). A damaged
    recording (``error:`` line) is compared as far as it is readable and never passes."""
    data = mcapio.read_bytes(path)
    original = mcapio.read_records(mcapio.iter_records(path, data))
    if original.truncated:
        return _verify_prefix(original, path)
    spec = recorded_spec(original, data)
    again_bytes = _execute(spec)
    again = mcapio.read_records(mcapio.iter_records(path, again_bytes))
    n, line = _messages(original, again)
    return n, line or _metadata(original, again, data) or _bytes(data, again_bytes)


def _verify_prefix(original: mcapio.Recording, path: Path) -> tuple[int, str]:
    """Re-execute and compare the readable messages of a damaged recording: an ``error:``
    line saying what is wrong and where, and how the readable part compares."""
    head = f"error: {path}: {original.cut_note()}"
    try:
        spec = recorded_spec(original)
    except IcarusError as exc:
        return 0, f"{head}; cannot re-execute the readable part: {exc}"
    again = mcapio.read_records(mcapio.iter_records(path, _execute(spec)))
    a = [m for m in original.messages if m.topic in DETERMINISTIC_TOPICS]
    b = [m for m in again.messages if m.topic in DETERMINISTIC_TOPICS]
    for i, (x, y) in enumerate(zip(a, b, strict=False)):
        if x.topic != y.topic or x.data != y.data or x.log_time != y.log_time:
            return i, (f"{head}; the readable part diverges from the re-execution at message "
                       f"{i} (channel {x.topic})")
    if len(a) > len(b):
        return len(b), f"{head}; the re-execution has only {len(b)} of its {len(a)} messages"
    return len(a), (f"{head}; the {len(a)} readable messages match the re-execution (which "
                    f"has {len(b)})")
