"""Reading ``run.mcap`` in file order, tolerant of a file cut short by a crash.

The stream reader yields records up to the last complete one; a truncated tail (a partial
chunk, a missing summary and footer) ends the stream instead of raising.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.records import Attachment, Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from icarus.errors import IcarusError

from .spec import SCHEMA_VERSION


class RecordingError(IcarusError):
    """A recording that cannot be read or is of an unsupported schema version."""


@dataclass(frozen=True, slots=True)
class Msg:
    topic: str
    log_time: int  # [ns] simulation time
    data: bytes
    encoding: str = "json"  # the channel's message encoding
    schema: str = ""  # the channel's schema name

    def json(self) -> Any:
        return json.loads(self.data)

    def decoded(self) -> Any:
        """The payload as plain data: JSON parsed, Foxglove Protobuf messages as dicts."""
        if self.encoding == "protobuf":
            from .foxglove import MESSAGES, decode

            if self.schema not in MESSAGES:
                raise RecordingError(f"{self.topic}: no decoder for Protobuf schema {self.schema!r}")
            return decode(self.schema, self.data)
        return self.json()


@dataclass
class Recording:
    """Everything in a run.mcap, in file order."""

    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    messages: list[Msg] = field(default_factory=list)
    truncated: bool = False  # cut short or damaged: ``error`` says where
    error: str = ""
    cut_offset: int | None = None  # [byte] where the readable part ends

    def last_cycle(self) -> int | None:
        """The last cognitive cycle recorded (readable), or ``None``."""
        last = None
        for m in self.topic("/icarus/cycle"):
            try:
                c = m.json().get("cycle")
            except (ValueError, AttributeError):
                continue
            last = c if isinstance(c, int) else last
        return last

    def cut_note(self) -> str:
        """``truncated at byte N ...; readable: M messages, cycles up to K`` or ``""``."""
        if not self.truncated:
            return ""
        k = self.last_cycle()
        cycles = f"after cycle {k}" if k is not None else "before the first cycle"
        return f"{self.error}; readable: {len(self.messages)} messages, {cycles}"

    def config(self) -> dict[str, Any]:
        try:
            return json.loads(self.metadata["icarus.config"]["json"])
        except KeyError:
            raise RecordingError("recording has no icarus.config metadata") from None

    def schema_version(self) -> int:
        try:
            return int(self.metadata["icarus.run"]["schema_version"])
        except (KeyError, ValueError):
            raise RecordingError("recording has no icarus.run schema_version") from None

    def topic(self, name: str) -> list[Msg]:
        return [m for m in self.messages if m.topic == name]

    def check_version(self) -> None:
        v = self.schema_version()
        if v != SCHEMA_VERSION:
            raise RecordingError(
                f"recording schema version {v}; this code reads version {SCHEMA_VERSION} "
                f"(check out a commit whose experiments/spec.py has SCHEMA_VERSION = {v})"
            )


MAGIC = b"\x89MCAP0\r\n"
_CHUNK = 0x06


def _check_magic(path: Path, data: bytes) -> None:
    if not data:
        raise RecordingError(f"{path}: empty file (0 bytes), not an MCAP recording")
    if not data.startswith(MAGIC):
        raise RecordingError(
            f"{path}: not an MCAP file (starts with {data[:8]!r}; an MCAP file starts with "
            f"{MAGIC!r})"
        )


def _outer_record_at(data: bytes, offset: int) -> tuple[int, int, int] | None:
    """(start, opcode, end) of the top-level record that holds byte ``offset``."""
    p = len(MAGIC)
    while p + 9 <= len(data):
        op = data[p]
        end = p + 9 + int.from_bytes(data[p + 1 : p + 9], "little")
        if offset < end or end > len(data):
            return p, op, end
        p = end
    return None


def _salvage_chunk(content: bytes) -> list[Any]:
    """The complete records at the start of a chunk cut short: decompress what is there
    (zstd and lz4 frames decode incrementally) and parse records up to the cut."""
    import io
    import struct

    try:
        head = 8 + 8 + 8 + 4
        n = struct.unpack_from("<I", content, head)[0]
        compression = content[head + 4 : head + 4 + n].decode()
        body = content[head + 4 + n + 8 :]
        if compression == "zstd":
            import zstandard

            raw = zstandard.ZstdDecompressor().decompressobj().decompress(body)
        elif compression == "lz4":
            import lz4.frame

            raw = lz4.frame.LZ4FrameDecompressor().decompress(body)
        elif compression == "":
            raw = body
        else:
            return []
    except Exception:  # noqa: BLE001 - a header cut short: nothing to salvage
        return []
    out = []
    try:
        for r in StreamReader(io.BytesIO(raw), skip_magic=True).records:
            out.append(r)
    except Exception:  # noqa: BLE001 - the cut: keep the records before it
        pass
    return out


def iter_records(path: str | Path) -> Iterator[Any]:
    """Raw MCAP records in file order (CRCs checked). At a truncation or damage: the
    complete records of a chunk cut short, then a :class:`_Cut` saying where and why, and
    the stream ends. An empty or non-MCAP file raises :class:`RecordingError`."""
    import io

    path = Path(path)
    data = path.read_bytes()
    _check_magic(path, data)
    reader = StreamReader(io.BytesIO(data), record_size_limit=1 << 31, validate_crcs=True)
    try:
        yield from reader.records
        return
    except Exception as exc:  # noqa: BLE001 - any decode error ends the stream
        why = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
        at = reader._stream.count  # bytes consumed when it failed
    rec = _outer_record_at(data, max(at - 1, len(MAGIC)))
    if rec is None or rec[2] > len(data):
        salvaged = []
        if rec is not None and rec[1] == _CHUNK:
            salvaged = _salvage_chunk(data[rec[0] + 9 :])
        yield from salvaged
        where = f" inside a record starting at byte {rec[0]}" if rec else ""
        extra = f" ({len(salvaged)} records of the cut chunk salvaged)" if salvaged else ""
        yield _Cut(f"truncated at byte {len(data)}{where}{extra}", len(data))
        return
    yield _Cut(f"corrupted record (opcode 0x{rec[1]:02x}) at bytes {rec[0]}..{rec[2]}: {why}",
               rec[0])


@dataclass(frozen=True, slots=True)
class _Cut:
    reason: str
    offset: int = 0  # [byte] where the readable part ends


def read(path: str | Path) -> Recording:
    """Metadata and messages of a recording (complete, truncated or damaged: everything
    before the cut). An empty or non-MCAP file raises :class:`RecordingError`."""
    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"{path}: no such file")
    rec = Recording()
    channels: dict[int, Channel] = {}
    schemas: dict[int, str] = {}
    footer = False
    for r in iter_records(path):
        if isinstance(r, _Cut):
            rec.truncated, rec.error, rec.cut_offset = True, r.reason, r.offset
            break
        if isinstance(r, Schema):
            schemas[r.id] = r.name
        elif isinstance(r, Channel):
            channels[r.id] = r
        elif isinstance(r, Message):
            ch = channels.get(r.channel_id)
            if ch is None:
                rec.messages.append(Msg(f"#{r.channel_id}", r.log_time, r.data))
            else:
                rec.messages.append(Msg(ch.topic, r.log_time, r.data, ch.message_encoding,
                                        schemas.get(ch.schema_id, "")))
        elif isinstance(r, Metadata):
            rec.metadata[r.name] = dict(r.metadata)
        elif isinstance(r, Footer):
            footer = True
    if not footer and not rec.truncated:
        rec.truncated, rec.error = True, "no footer"
        rec.cut_offset = path.stat().st_size
    return rec


def recover(src: str | Path, dst: str | Path) -> tuple[int, str]:
    """Rewrite what is readable of ``src`` as a valid MCAP at ``dst``.

    Returns (messages kept, why the source ended early or ``""``)."""
    from mcap.writer import Writer

    from .recorder import LIBRARY

    schemas: dict[int, int] = {}
    channels: dict[int, int] = {}
    count = 0
    cut = ""
    with open(dst, "wb") as out:
        w = Writer(out, chunk_size=1 << 20)
        header_done = False
        for r in iter_records(src):
            if isinstance(r, _Cut):
                cut = r.reason
                break
            name = type(r).__name__
            if name == "Header":
                w.start(profile=r.profile, library=r.library or LIBRARY)
                header_done = True
                continue
            if not header_done:
                w.start(profile="", library=LIBRARY)
                header_done = True
            if isinstance(r, Schema):
                schemas[r.id] = w.register_schema(r.name, r.encoding, r.data)
            elif isinstance(r, Channel):
                channels[r.id] = w.register_channel(
                    r.topic, r.message_encoding, schemas.get(r.schema_id, 0), dict(r.metadata)
                )
            elif isinstance(r, Message) and r.channel_id in channels:
                ch = channels[r.channel_id]
                w.add_message(ch, r.log_time, r.data, r.publish_time, r.sequence)
                count += 1
            elif isinstance(r, Metadata):
                w.add_metadata(r.name, dict(r.metadata))
            elif isinstance(r, Attachment):
                w.add_attachment(r.create_time, r.log_time, r.name, r.media_type, r.data)
            elif isinstance(r, Footer):
                break
        if not header_done:
            raise RecordingError(f"{src}: not an MCAP file (no header)")
        if cut:
            w.add_metadata("icarus.recovered", {"cut": cut, "messages": str(count)})
        w.finish()
    return count, cut
