"""``mcap.writer.Writer`` with a lean ``add_message``: the same records, the same bytes.

mcap 1.6.0's ``add_message`` builds a ``Message`` record object, writes it field by field
through ``RecordBuilder`` (one ``struct.pack`` and one ``BytesIO.write`` per field, a seek
back for the length) and its chunk's message index writes two ``struct.pack`` calls per
entry. Here one ``struct.pack`` writes the whole message header, and a chunk's message index
is packed in one call. Everything else (chunking at ``chunk_size``, compression, statistics,
the summary section) is the library's own code, run on the same state: the private fields
this reaches are those of the pinned mcap version (``tests/test_recording_speed.py`` writes
the same messages through both writers and compares the files).
"""

from __future__ import annotations

import struct
import zlib
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import Chunk, ChunkIndex, MessageIndex
from mcap.writer import CompressionType, IndexType, Writer, lz4, zstandard

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

_MESSAGE_HEAD = struct.Struct("<BQHIQQ")  # opcode, record length, channel, sequence, times
_MESSAGE_FIXED = 2 + 4 + 8 + 8  # channel id, sequence, log time, publish time


class _PackedIndex(MessageIndex):
    """A chunk's message index, written in one ``struct.pack``."""

    def write(self, stream: RecordBuilder) -> None:
        flat = [v for entry in self.records for v in entry]
        n = len(self.records)
        stream.write(struct.pack(f"<BQHI{2 * n}Q", Opcode.MESSAGE_INDEX, 2 + 4 + 16 * n,
                                 self.channel_id, 16 * n, *flat))


@dataclass
class _Sealed:
    """A chunk closed to new messages: its records, times and message indexes, and the
    compression job (``(compression, compressed bytes, CRC of the records)``)."""

    job: Future | None
    done: tuple[str, bytes, int] | None
    start: int
    end: int
    size: int
    indexes: list[MessageIndex]

    def result(self) -> tuple[str, bytes, int]:
        return self.done if self.job is None else self.job.result()


class BatchWriter(Writer):
    """A chunked ``Writer`` (the only kind run.mcap uses) whose messages cost less.

    ``background``: a closed chunk is compressed (and its CRC computed: both release the
    GIL) on a worker thread while the next one fills; it is written when the next chunk
    closes, or at :meth:`flush` / :meth:`finish` (which wait for it), so the stream gets the
    same records in the same order. Everything written to the stream is written by the
    caller's thread."""

    def __init__(self, *args: Any, background: bool = False, **kwargs: Any):
        # what ``zstandard.compress(data)`` makes per call, made once: the same frames
        self._zstd = zstandard.ZstdCompressor(level=3) if zstandard is not None else None
        self._pool = ThreadPoolExecutor(1, "mcap-chunks") if background else None
        self._pending: _Sealed | None = None
        super().__init__(*args, **kwargs)

    def flush(self) -> None:
        self._Writer__finalize_chunk()
        self._write_pending()
        super().flush()

    def finish(self) -> None:
        self._Writer__finalize_chunk()
        self._write_pending()
        try:
            super().finish()
        finally:
            if self._pool is not None:
                self._pool.shutdown()

    def _Writer__flush(self) -> None:  # noqa: N802 - overrides the library's own
        """Whatever the library writes goes after the chunk still pending."""
        self._write_pending()
        Writer._Writer__flush(self)

    def _Writer__finalize_chunk(self) -> None:  # noqa: N802 - overrides the library's own
        """mcap 1.6.0's ``__finalize_chunk``: the same records, with one zstd compressor for
        all chunks instead of a new one per chunk (``zstandard.compress``), the compression
        in the background if asked."""
        builder = self._Writer__chunk_builder
        if not builder or builder.num_messages == 0:
            return
        self._Writer__statistics.chunk_count += 1
        data = builder.end()
        indexes = list(builder.message_indices.values())
        if self._pool is None:
            sealed = _Sealed(None, self._pack(data), builder.message_start_time,
                             builder.message_end_time, len(data), indexes)
        else:
            sealed = _Sealed(self._pool.submit(self._pack, data), None,
                             builder.message_start_time, builder.message_end_time, len(data),
                             indexes)
        builder.reset()
        self._write_pending()
        self._pending = sealed
        if self._pool is None:
            self._write_pending()

    def _pack(self, data: bytes) -> tuple[str, bytes, int]:
        crc = zlib.crc32(data) if self._Writer__enable_crcs else 0
        if self._Writer__compression == CompressionType.LZ4:
            return "lz4", lz4.frame.compress(data), crc
        if self._Writer__compression == CompressionType.ZSTD:
            return "zstd", self._zstd.compress(data), crc
        return "", data, crc

    def _write_pending(self) -> None:
        """The pending chunk's record, its index entry and message indexes, as the library
        writes them (the record builder is empty between records: each is flushed)."""
        sealed, self._pending = self._pending, None
        if sealed is None:
            return
        compression, compressed, crc = sealed.result()
        chunk = Chunk(compression=compression, data=compressed, message_start_time=sealed.start,
                      message_end_time=sealed.end, uncompressed_crc=crc,
                      uncompressed_size=sealed.size)
        records, stream = self._Writer__record_builder, self._Writer__stream
        Writer._Writer__flush(self)
        chunk_start_offset = stream.tell()
        chunk.write(records)
        index = ChunkIndex(message_start_time=sealed.start, message_end_time=sealed.end,
                           chunk_start_offset=chunk_start_offset, chunk_length=records.count,
                           message_index_offsets={}, message_index_length=0,
                           compression=compression, compressed_size=len(compressed),
                           uncompressed_size=sealed.size)
        Writer._Writer__flush(self)
        message_index_start_offset = stream.tell()
        if self._Writer__index_types & IndexType.MESSAGE:
            for message_index in sealed.indexes:
                index.message_index_offsets[message_index.channel_id] = \
                    message_index_start_offset + records.count
                message_index.write(records)
        index.message_index_length = records.count
        Writer._Writer__flush(self)
        self._Writer__chunk_indices.append(index)

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int,
                    sequence: int = 0) -> None:
        self._count(log_time, (channel_id,))
        self._append(channel_id, log_time, data, publish_time, sequence)

    def add_messages(self, log_time: int, messages: list[tuple[int, bytes]]) -> None:
        """``add_message(channel, log_time, data, log_time)`` for each (channel, data), in
        order: the statistics counted once, the records written in one loop."""
        if not messages:
            return
        self._count(log_time, [c for c, _ in messages])
        for channel_id, data in messages:
            self._append(channel_id, log_time, data, log_time, 0)

    def _count(self, log_time: int, channels: Any) -> None:
        """The file's statistics, as ``add_message`` keeps them, for messages at one time."""
        stats = self._Writer__statistics
        if stats.message_count == 0:
            stats.message_start_time = log_time
        else:
            stats.message_start_time = min(log_time, stats.message_start_time)
        stats.message_end_time = max(log_time, stats.message_end_time)
        counts = stats.channel_message_counts
        for channel_id in channels:
            counts[channel_id] += 1
        stats.message_count += len(channels)

    def _append(self, channel_id: int, log_time: int, data: bytes, publish_time: int,
                sequence: int) -> None:
        """The message into the open chunk (its index, its times), then the chunk closed if
        it is over ``chunk_size``: ``ChunkBuilder.add_message`` and ``__maybe_finalize_chunk``."""
        chunk = self._Writer__chunk_builder
        buf = chunk.record_writer._buffer
        offset = buf.tell()
        if chunk.num_messages == 0:
            chunk.message_start_time = log_time
        else:
            chunk.message_start_time = min(chunk.message_start_time, log_time)
        chunk.message_end_time = max(chunk.message_end_time, log_time)
        index = chunk.message_indices.get(channel_id)
        if index is None:
            index = chunk.message_indices[channel_id] = _PackedIndex(channel_id, [])
        index.records.append((log_time, offset))
        chunk.num_messages += 1
        buf.write(_MESSAGE_HEAD.pack(Opcode.MESSAGE, _MESSAGE_FIXED + len(data), channel_id,
                                     sequence, log_time, publish_time))
        buf.write(data)
        if buf.tell() > self._Writer__chunk_size:
            self._Writer__finalize_chunk()
