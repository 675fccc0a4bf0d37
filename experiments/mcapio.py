"""Reading ``run.mcap`` in file order, tolerant of a file cut short by a crash.

The stream reader yields records up to the last complete one; a truncated tail (a partial
chunk, a missing summary and footer) ends the stream instead of raising.
"""

from __future__ import annotations

import io
import json
import struct
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mcap.records import Attachment, Channel, DataEnd, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import Writer

from icarus.errors import IcarusError

from .mcapcheck import check
from .mcapfields import CHUNK, MAGIC, SCHEMA_VERSION, Damage
from .outfile import OutputError, input_file, replacing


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
            # deferred: the Protobuf messages (heavy), only for a Protobuf payload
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
    truncated: bool = False  # cut short or damaged: ``error`` says what and where
    error: str = ""
    cut_offset: int | None = None  # [byte] where the readable part ends
    cut: bool = False  # the file ends early (truncated) rather than being altered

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
        """``truncated at byte N ...; readable: M messages, after cycle K`` or ``""``."""
        if not self.truncated:
            return ""
        k = self.last_cycle()
        cycles = f"after cycle {k}" if k is not None else "before the first cycle"
        return f"{self.error}; readable: {len(self.messages)} messages, {cycles}"

    def config(self) -> dict[str, Any]:
        try:
            config = json.loads(self.metadata["icarus.config"]["json"])
        except KeyError:
            raise RecordingError("recording has no icarus.config metadata") from None
        except ValueError as exc:
            raise RecordingError(f"the icarus.config metadata is damaged (not JSON: {exc})") \
                from None
        if not isinstance(config, dict):
            raise RecordingError("the icarus.config metadata is damaged (not a JSON object)")
        return config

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
                f"(check out a commit whose experiments/mcapfields.py has SCHEMA_VERSION = {v})"
            )


MAX_BYTES = 1 << 32  # [byte] a recording larger than this is refused before reading


def _check_magic(path: Path, data: bytes) -> None:
    if not data:
        raise RecordingError(f"{path}: empty file (0 bytes), not an MCAP recording")
    if not data.startswith(MAGIC) and not MAGIC.startswith(data):
        raise RecordingError(
            f"{path}: not an MCAP file (starts with {data[:8]!r}; an MCAP file starts with "
            f"{MAGIC!r})"
        )
    if len(data) < len(MAGIC):
        raise RecordingError(f"{path}: not an MCAP file ({len(data)} bytes, cut inside the "
                             "opening magic)")


def read_bytes(path: str | Path) -> bytes:
    """The bytes of a recording: a regular file (a directory, FIFO or device is refused by
    what it is, without opening it) of at most :data:`MAX_BYTES`."""
    path = Path(path)
    try:
        size = input_file(path).st_size
    except OutputError as exc:
        raise RecordingError(str(exc)) from None
    if size > MAX_BYTES:
        raise RecordingError(f"{path}: {size} bytes, over the {MAX_BYTES}-byte limit for a "
                             "recording")
    return path.read_bytes()


def _salvage_chunk(content: bytes) -> list[Any]:
    """The complete records at the start of a chunk cut short: decompress what is there
    (zstd and lz4 frames decode incrementally) and parse records up to the cut."""
    try:
        head = 8 + 8 + 8 + 4
        n = struct.unpack_from("<I", content, head)[0]
        compression = content[head + 4 : head + 4 + n].decode()
        body = content[head + 4 + n + 8 :]
        if compression == "zstd":
            # deferred: an optional codec, only for a chunk compressed with it
            import zstandard

            raw = zstandard.ZstdDecompressor().decompressobj().decompress(body)
        elif compression == "lz4":
            # deferred: an optional codec, only for a chunk compressed with it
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


def iter_records(path: str | Path, data: bytes | None = None) -> Iterator[Any]:
    """Raw MCAP records in file order, up to the first damage :func:`mcapcheck.check` finds
    (the whole file when it checks): then the complete records of a chunk cut short, a
    :class:`_Cut` saying what is wrong and where, and the stream ends. An empty or non-MCAP
    file raises :class:`RecordingError`."""
    data = read_bytes(path) if data is None else data
    _check_magic(Path(path), data)
    damage = check(data)
    end = len(data) if damage is None else damage.start
    reader = StreamReader(io.BytesIO(data[:end]), record_size_limit=1 << 31, validate_crcs=True)
    try:
        yield from reader.records
    except Exception as exc:  # noqa: BLE001 - the end of the readable part (or a check gap)
        if damage is None:
            at = reader._stream.count
            damage = Damage(f"unreadable at byte {at} ({type(exc).__name__}: {exc})", at, at)
    if damage is None:
        return
    salvaged = []
    if damage.cut and damage.opcode == CHUNK:
        salvaged = _salvage_chunk(data[damage.start + 9:])
    yield from salvaged
    extra = f" ({len(salvaged)} records of the cut chunk salvaged)" if salvaged else ""
    yield _Cut(f"{damage}{extra}", len(data) if damage.cut else damage.start, damage.cut)


@dataclass(frozen=True, slots=True)
class _Cut:
    reason: str
    offset: int = 0  # [byte] where the readable part ends
    cut: bool = False  # the file ends early (rather than being altered)


def read(path: str | Path) -> Recording:
    """Metadata and messages of a recording (complete, truncated or damaged: everything
    before the damage). An empty or non-MCAP file raises :class:`RecordingError`."""
    return read_records(iter_records(path))


def read_records(records: Any) -> Recording:
    """A :class:`Recording` of raw records (from :func:`iter_records`)."""
    rec = Recording()
    channels: dict[int, Channel] = {}
    schemas: dict[int, str] = {}
    for r in records:
        if isinstance(r, _Cut):
            rec.truncated, rec.error, rec.cut_offset = True, r.reason, r.offset
            rec.cut = r.cut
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
    return rec


@dataclass(frozen=True, slots=True)
class Recovered:
    messages: int  # messages kept
    last_cycle: int | None  # the last readable cycle record
    cut: str  # why the source ended early, or ""

    def note(self) -> str:
        """``recovered, N messages, ends after cycle K`` (+ why the source ended)."""
        end = f"after cycle {self.last_cycle}" if self.last_cycle is not None else \
            "before the first cycle"
        why = f"; source damaged: {self.cut}" if self.cut else "; the source was complete"
        return f"recovered, {self.messages} messages, ends {end}{why}"


def recover(src: str | Path, dst: str | Path) -> Recovered:
    """Rewrite what is readable of ``src`` as a valid MCAP at ``dst`` (never over ``src``:
    same inode refused; written to a temporary file, renamed into place when complete). The
    copy carries an ``icarus.recovered`` metadata record (messages, last cycle, cut)."""
    data = read_bytes(src)
    records = list(iter_records(src, data))
    cut = next((r.reason for r in records if isinstance(r, _Cut)), "")
    if not records or type(records[0]).__name__ != "Header":
        raise RecordingError(f"{src}: not an MCAP file (no header)")
    rec = read_records(records)
    result = Recovered(len(rec.messages), rec.last_cycle(), cut)
    with replacing(dst, src) as out:
        _rewrite(records, out, result)
    return result


def _rewrite(records: list[Any], out: Any, result: Recovered) -> None:
    w = Writer(out, chunk_size=1 << 20)
    schemas: dict[int, int] = {}
    channels: dict[int, int] = {}
    for r in records:
        if isinstance(r, Header):
            w.start(profile=r.profile, library=r.library)  # the source's, as it was
        elif isinstance(r, Schema):
            schemas[r.id] = w.register_schema(r.name, r.encoding, r.data)
        elif isinstance(r, Channel):
            channels[r.id] = w.register_channel(
                r.topic, r.message_encoding, schemas.get(r.schema_id, 0), dict(r.metadata))
        elif isinstance(r, Message) and r.channel_id in channels:
            w.add_message(channels[r.channel_id], r.log_time, r.data, r.publish_time, r.sequence)
        elif isinstance(r, Metadata) and r.name != "icarus.recovered":
            w.add_metadata(r.name, dict(r.metadata))
        elif isinstance(r, Attachment):
            w.add_attachment(r.create_time, r.log_time, r.name, r.media_type, r.data)
        elif isinstance(r, (DataEnd, Footer, _Cut)):
            break  # the summary section repeats schemas and channels: not copied twice
    last = "" if result.last_cycle is None else str(result.last_cycle)
    w.add_metadata("icarus.recovered", {"cut": result.cut, "messages": str(result.messages),
                                        "last_cycle": last})
    w.finish()
