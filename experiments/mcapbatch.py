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


class BatchWriter(Writer):
    """A chunked ``Writer`` (the only kind run.mcap uses) whose messages cost less."""

    def __init__(self, *args: Any, **kwargs: Any):
        super().__init__(*args, **kwargs)
        # what ``zstandard.compress(data)`` makes per call, made once: the same frames
        self._zstd = zstandard.ZstdCompressor(level=3) if zstandard is not None else None

    def _Writer__finalize_chunk(self) -> None:  # noqa: N802 - overrides the library's own
        """mcap 1.6.0's ``__finalize_chunk`` line for line, with one zstd compressor for all
        chunks instead of a new one per chunk (``zstandard.compress``)."""
        builder = self._Writer__chunk_builder
        if not builder or builder.num_messages == 0:
            return
        self._Writer__statistics.chunk_count += 1
        chunk_data = builder.end()
        if self._Writer__compression == CompressionType.LZ4:
            compression, compressed = "lz4", lz4.frame.compress(chunk_data)
        elif self._Writer__compression == CompressionType.ZSTD:
            compression, compressed = "zstd", self._zstd.compress(chunk_data)
        else:
            compression, compressed = "", chunk_data
        chunk = Chunk(compression=compression, data=compressed,
                      message_start_time=builder.message_start_time,
                      message_end_time=builder.message_end_time,
                      uncompressed_crc=zlib.crc32(chunk_data) if self._Writer__enable_crcs else 0,
                      uncompressed_size=len(chunk_data))
        records, stream = self._Writer__record_builder, self._Writer__stream
        self._Writer__flush()
        chunk_start_offset = stream.tell()
        chunk.write(records)
        index = ChunkIndex(message_start_time=chunk.message_start_time,
                           message_end_time=chunk.message_end_time,
                           chunk_start_offset=chunk_start_offset, chunk_length=records.count,
                           message_index_offsets={}, message_index_length=0,
                           compression=chunk.compression, compressed_size=len(compressed),
                           uncompressed_size=chunk.uncompressed_size)
        self._Writer__flush()
        message_index_start_offset = stream.tell()
        if self._Writer__index_types & IndexType.MESSAGE:
            for channel_id, message_index in builder.message_indices.items():
                index.message_index_offsets[channel_id] = message_index_start_offset + \
                    records.count
                message_index.write(records)
        index.message_index_length = records.count
        self._Writer__flush()
        self._Writer__chunk_indices.append(index)
        builder.reset()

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
