"""Whole-file check of an MCAP recording: every byte of it accounted for.

:func:`check` walks the file record by record and returns the first
:class:`~experiments.mcapfields.Damage` (what is wrong, where: byte offset and record) or
``None``. Checked: the opening and closing magic; the framing of every record to the last
byte (each record's fields fill its declared length exactly, no unknown or misplaced
opcodes); chunks (decompressed size, ``uncompressed_crc``, inner records, message times);
message indexes against the chunk they follow; ``data_section_crc`` when the writer stored
one; the summary section (repeated schemas and channels, statistics, chunk / metadata /
attachment indexes, summary offsets) against the data section; the footer's
``summary_start``, ``summary_offset_start`` and ``summary_crc``; nothing after the closing
magic.

A file that ends early is *cut* (``Damage.cut``: "truncated at byte N"); a full-length file
whose bytes were altered never is: a length that runs past the end of a file that ends with
the closing magic is a damaged length field. Metadata records and the header carry no
CRC in MCAP: damage there is found by ``replay.py --verify``, which compares the file with
its re-execution byte for byte.
"""

from __future__ import annotations

import zlib
from typing import Any

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .mcapfields import (
    ATTACHMENT,
    ATTACHMENT_INDEX,
    CHANNEL,
    CHUNK,
    CHUNK_INDEX,
    DATA_END,
    DATA_OPS,
    FOOTER,
    HEADER,
    MAGIC,
    MAX_CHUNK,
    MESSAGE,
    MESSAGE_INDEX,
    METADATA,
    METADATA_INDEX,
    NAMES,
    SCHEMA,
    STATISTICS,
    SUMMARY_OFFSET,
    SUMMARY_OPS,
    Bad,
    Damage,
    Fields,
    frames,
    kind,
    record_at,
)
from .mcapsummary import check_summary, parse


class _Found(Exception):
    def __init__(self, damage: Damage):
        super().__init__(str(damage))
        self.damage = damage


def check(data: bytes) -> Damage | None:
    """The first damage found in the MCAP file ``data``, or ``None`` if every byte checks."""
    if not data.startswith(MAGIC):
        return Damage(f"opening magic damaged (bytes 0..8 are {data[:8]!r}, expected "
                      f"{MAGIC!r})", 0, 0)
    try:
        _Walk(data).walk()
    except _Found as f:
        return f.damage
    return None


def _decompress(compression: str, body: bytes, size: int) -> bytes:
    if size > MAX_CHUNK:
        raise Bad(f"uncompressed_size {size} is implausible (over {MAX_CHUNK} bytes)", 0)
    try:
        if compression == "zstd":
            # deferred: an optional codec, only for a chunk compressed with it
            import zstandard

            return zstandard.ZstdDecompressor().decompressobj().decompress(body)[:size + 1]
        if compression == "lz4":
            # deferred: an optional codec, only for a chunk compressed with it
            import lz4.frame

            return lz4.frame.LZ4FrameDecompressor().decompress(body, max_length=size + 1)
    except Exception as exc:  # noqa: BLE001 - any decoder error is damage
        raise Bad(f"{compression} data does not decompress ({type(exc).__name__}: {exc})",
                   0) from None
    if compression == "":
        return body
    raise Bad(f"unknown compression {compression!r}", 0)


class _Walk:
    """One pass over the file, remembering what the summary section must agree with."""

    def __init__(self, data: bytes):
        self.data, self.n = data, len(data)
        self.section = "data"
        self.schemas: dict[int, tuple] = {}
        self.channels: dict[int, tuple] = {}
        self.counts: dict[int, int] = {}  # messages per channel
        self.span: list[int] = []  # [first, last] message log_time
        self.chunks: list[dict[str, Any]] = []  # what each chunk's index must say
        self.pending: dict[str, Any] | None = None  # the last chunk, awaiting its indexes
        self.metadata: list[tuple] = []
        self.attachments: list[tuple] = []
        self.data_end = 0  # [byte] where the summary section starts
        self.summary: list[tuple[int, int, int]] = []  # (opcode, start, end)
        self.index: dict[int, list[tuple[int, int, Any]]] = {
            CHUNK_INDEX: [], METADATA_INDEX: [], ATTACHMENT_INDEX: [], STATISTICS: [],
            SUMMARY_OFFSET: []}

    # -- framing ----------------------------------------------------------------------------
    def walk(self) -> None:
        first = True
        for op, start, body, end in frames(self.data, len(MAGIC), self.n):
            if op is None or end > self.n:
                self._past_end(op, start, end)
            allowed = {HEADER} if first else DATA_OPS if self.section == "data" else SUMMARY_OPS
            if op not in allowed:
                place = "the first record" if first else f"in the {self.section} section"
                what = (f"unknown opcode 0x{op:02x}" if op not in NAMES else
                        f"a {NAMES[op]} record cannot be {place}")
                raise _Found(Damage(f"{what} at byte {start} in the {self.section} section (a "
                                    "damaged byte here, or a damaged length in the record "
                                    "before)", start, start, end))
            first = False
            try:
                self._record(op, start, Fields(self.data, body, end))
            except Bad as b:
                raise _Found(self._located(b, op, start, end)) from None
            if op == FOOTER:
                return self._closing(end)
        raise _Found(Damage(f"truncated at byte {self.n} (file is {self.n} bytes; the footer is "
                            "missing); it ends after a complete record", self.n, self.n,
                            cut=True))

    def _located(self, b: Bad, op: int, start: int, end: int) -> Damage:
        """The damage, attributed to the record that holds its offset (a summary check run
        at the footer names the index record it found wrong)."""
        at = b.offset or start
        if not start <= at < end:
            start, end, op = record_at(self.data, at) or (start, end, op)
        return Damage(b.what, at, start, end, op)

    def _past_end(self, op: int | None, start: int, end: int) -> None:
        if op is not None and self.data.endswith(MAGIC):
            raise _Found(Damage(f"its length field says {end - start - 9} bytes, past the end "
                                f"of the file ({self.n} bytes), which ends with the closing "
                                "magic: a damaged length", start, start, end, op))
        rec = f"a {kind(op)}" if op is not None else "a record's opcode and length"
        raise _Found(Damage(f"truncated at byte {self.n} (file is {self.n} bytes; the footer is "
                            f"missing): cut inside a record starting at byte {start} ({rec}, "
                            f"declared to end at byte {end})", self.n, start, end, op, cut=True))

    def _closing(self, p: int) -> None:
        tail = self.data[p:p + len(MAGIC)]
        if len(tail) < len(MAGIC) and MAGIC.startswith(tail):
            raise _Found(Damage(f"truncated at byte {self.n} (file is {self.n} bytes; the "
                                "footer is there, the closing magic cut short)", self.n, p,
                                cut=True))
        if tail != MAGIC:
            raise _Found(Damage(f"closing magic damaged at bytes {p}..{p + len(MAGIC)}: "
                                f"{tail!r}, expected {MAGIC!r}", p, p))
        p += len(MAGIC)
        if p < self.n:
            extra = self.data[p:p + 16]
            hint = "; a second MCAP file appended?" if extra.startswith(MAGIC) else ""
            raise _Found(Damage(f"{self.n - p} bytes of trailing data after the closing magic "
                                f"(bytes {p}..{self.n}, beginning {extra!r}{hint})", p, p))

    def _record(self, op: int, start: int, f: Fields) -> None:
        if self.pending is not None and op != MESSAGE_INDEX:
            self._close_chunk(start)
        if self.section == "summary":
            if op != FOOTER:
                if self.index[SUMMARY_OFFSET] and op != SUMMARY_OFFSET:
                    raise Bad("a record after the summary offsets (they come last)", start)
                self.summary.append((op, start, f.end))
        handler = {HEADER: self._header, SCHEMA: self._schema, CHANNEL: self._channel,
                   MESSAGE: self._message, CHUNK: self._chunk, MESSAGE_INDEX: self._msg_index,
                   ATTACHMENT: self._attachment, METADATA: self._metadata,
                   DATA_END: self._data_end, FOOTER: self._footer}.get(op, self._summary_record)
        handler(op, start, f)

    # -- data section -----------------------------------------------------------------------
    def _header(self, op: int, start: int, f: Fields) -> None:
        f.str("profile")
        f.str("library")
        f.done()

    def _schema(self, op: int, start: int, f: Fields) -> None:
        sid = f.int(2, "id")
        rec = (f.str("name"), f.str("encoding"), f.bytes(4, "data"))
        f.done()
        self._define(self.schemas, "schema", sid, rec, start)

    def _channel(self, op: int, start: int, f: Fields) -> None:
        cid, sid = f.int(2, "id"), f.int(2, "schema_id")
        rec = (sid, f.str("topic"), f.str("message_encoding"), f.map("metadata"))
        f.done()
        if sid and sid not in self.schemas:
            raise Bad(f"channel {cid} names schema {sid}, which is not defined before it", start)
        self._define(self.channels, "channel", cid, rec, start)

    def _define(self, table: dict, what: str, key: int, rec: tuple, start: int) -> None:
        if what == "schema" and key == 0:
            raise Bad("schema id 0 is reserved", start)
        if self.section == "summary":
            if table.get(key) != rec:
                raise Bad(f"{what} {key} repeated in the summary differs from the data "
                           "section's", start)
        elif table.setdefault(key, rec) != rec:
            raise Bad(f"{what} {key} defined twice, differently", start)

    def _message(self, op: int, start: int, f: Fields) -> int:
        cid = f.int(2, "channel_id")
        f.int(4, "sequence")
        t = f.int(8, "log_time")
        f.int(8, "publish_time")
        f.take(f.end - f.p, "data")
        if cid not in self.channels:
            raise Bad(f"message on channel {cid}, which is not defined before it", start)
        self.counts[cid] = self.counts.get(cid, 0) + 1
        self.span = [min(self.span[0], t), max(self.span[1], t)] if self.span else [t, t]
        return t

    def _chunk(self, op: int, start: int, f: Fields) -> None:
        t0, t1 = f.int(8, "message_start_time"), f.int(8, "message_end_time")
        size, ucrc = f.int(8, "uncompressed_size"), f.int(4, "uncompressed_crc")
        compression = f.str("compression")
        at = f.p + 8
        body = f.bytes(8, "records")
        f.done()
        try:
            raw = _decompress(compression, body, size)
        except Bad as b:
            raise Bad(b.what, at) from None
        if len(raw) != size:
            raise Bad(f"uncompressed_size says {size} bytes, the records decompress to "
                       f"{len(raw)}{'+' if len(raw) > size else ''}", at)
        if ucrc and zlib.crc32(raw) != ucrc:
            raise Bad(f"uncompressed_crc 0x{ucrc:08x} does not match the chunk's records "
                       f"(0x{zlib.crc32(raw):08x})", at)
        entries: dict[int, list[tuple[int, int]]] = {}
        for iop, s, b, e in frames(raw, 0, len(raw)):
            where = f"(uncompressed byte {s} of the chunk)"
            if iop is None or e > len(raw):
                raise Bad(f"a record inside the chunk runs past its end {where}", at)
            if iop not in (SCHEMA, CHANNEL, MESSAGE):
                raise Bad(f"a {kind(iop)} cannot be inside a chunk {where}", at)
            try:
                t = [self._schema, self._channel, self._message][iop - SCHEMA](iop, s, Fields(raw, b, e))
            except Bad as x:
                raise Bad(f"{x.what} {where}", at) from None
            if iop == MESSAGE:
                entries.setdefault(int.from_bytes(raw[b:b + 2], "little"), []).append((t, s))
        times = [t for v in entries.values() for t, _ in v]
        span = (min(times), max(times)) if times else (0, 0)
        if (t0, t1) != span:
            raise Bad(f"message times {t0}..{t1}, its messages span {span[0]}..{span[1]}",
                       start + 9)
        index = dict(message_start_time=t0, message_end_time=t1, chunk_start_offset=start,
                     chunk_length=f.end - start, message_index_offsets={},
                     message_index_length=0, compression=compression,
                     compressed_size=len(body), uncompressed_size=size)
        self.chunks.append(index)
        self.pending = {"entries": entries, "index": index, "end": f.end}

    def _msg_index(self, op: int, start: int, f: Fields) -> None:
        cid = f.int(2, "channel_id")
        recs = f.pairs("records", 8, 8)
        f.done()
        p = self.pending
        if p is None:
            raise Bad("a message index that does not follow a chunk", start)
        if cid in p["index"]["message_index_offsets"]:
            raise Bad(f"a second message index for channel {cid}", start)
        if p["entries"].get(cid) != recs:
            raise Bad(f"its entries for channel {cid} differ from that channel's messages in "
                       f"the chunk at byte {p['index']['chunk_start_offset']}", start)
        p["index"]["message_index_offsets"][cid] = start
        p["index"]["message_index_length"] = f.end - p["end"]

    def _close_chunk(self, start: int) -> None:
        p, self.pending = self.pending, None
        seen = set(p["index"]["message_index_offsets"])
        if seen and seen != set(p["entries"]):
            missing = sorted(set(p["entries"]) - seen)
            c = p["index"]["chunk_start_offset"]
            raise _Found(Damage(f"the chunk at byte {c} has no message index for channels "
                                f"{missing}: the record after its indexes, at byte {start}, "
                                "should be one (damaged opcode?)", start, start))

    def _attachment(self, op: int, start: int, f: Fields) -> None:
        log, create = f.int(8, "log_time"), f.int(8, "create_time")
        name, media = f.str("name"), f.str("media_type")
        size = len(f.bytes(8, "data"))
        stored = f.int(4, "crc")
        f.done()
        actual = zlib.crc32(self.data[start + 9:f.end - 4])
        if stored and stored != actual:
            raise Bad(f"crc 0x{stored:08x} does not match the attachment (0x{actual:08x})",
                       f.end - 4)
        self.attachments.append((start, f.end - start, log, create, size, name, media))

    def _metadata(self, op: int, start: int, f: Fields) -> None:
        name = f.str("name")
        f.map("metadata")
        f.done()
        self.metadata.append((start, f.end - start, name))

    def _data_end(self, op: int, start: int, f: Fields) -> None:
        stored = f.int(4, "data_section_crc")
        f.done()
        actual = zlib.crc32(self.data[:start])
        if stored and stored != actual:
            raise Bad(f"data_section_crc 0x{stored:08x} does not match the data section "
                       f"(0x{actual:08x})", start + 9)
        self.section, self.data_end = "summary", f.end

    # -- summary section --------------------------------------------------------------------
    def _summary_record(self, op: int, start: int, f: Fields) -> None:
        self.index[op].append((start, f.end, parse(op, f)))

    def _footer(self, op: int, start: int, f: Fields) -> None:
        summary_start, offsets_start = f.int(8, "summary_start"), f.int(8, "summary_offset_start")
        stored = f.int(4, "summary_crc")
        f.done()
        check_summary(self, start)
        want = self.data_end if self.summary else 0
        if summary_start != want:
            raise Bad(f"summary_start {summary_start}, the summary section starts at byte "
                       f"{want}", start + 9)
        firsts = [s for o, s, _ in self.summary if o == SUMMARY_OFFSET]
        if offsets_start != (firsts[0] if firsts else 0):
            raise Bad(f"summary_offset_start {offsets_start}, the summary offsets start at "
                       f"byte {firsts[0] if firsts else 0}", start + 17)
        actual = zlib.crc32(self.data[summary_start or start:start + 25])
        if stored and stored != actual:
            raise Bad(f"summary_crc 0x{stored:08x} does not match the summary section "
                       f"(0x{actual:08x})", start + 25)
