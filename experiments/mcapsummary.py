"""The MCAP summary section checked against the data section (part of ``mcapcheck``).

Chunk indexes must describe the chunks (offsets, lengths, times, sizes, compression, message
index offsets), metadata and attachment indexes the records they point at, statistics the
counts and times of what is in the file, and summary offsets the groups of summary records.
"""

from __future__ import annotations

from typing import Any

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .mcapfields import (
    ATTACHMENT_INDEX,
    CHUNK_INDEX,
    METADATA_INDEX,
    NAMES,
    STATISTICS,
    SUMMARY_OFFSET,
    Bad,
    Fields,
)


def parse(op: int, f: Fields) -> Any:
    """The fields of a summary index record, as the data section would produce them."""
    if op == CHUNK_INDEX:
        out = {"message_start_time": f.int(8, "message_start_time"),
               "message_end_time": f.int(8, "message_end_time"),
               "chunk_start_offset": f.int(8, "chunk_start_offset"),
               "chunk_length": f.int(8, "chunk_length"),
               "message_index_offsets": dict(f.pairs("message_index_offsets", 2, 8)),
               "message_index_length": f.int(8, "message_index_length"),
               "compression": f.str("compression"),
               "compressed_size": f.int(8, "compressed_size"),
               "uncompressed_size": f.int(8, "uncompressed_size")}
    elif op == METADATA_INDEX:
        out = (f.int(8, "offset"), f.int(8, "length"), f.str("name"))
    elif op == ATTACHMENT_INDEX:
        out = (f.int(8, "offset"), f.int(8, "length"), f.int(8, "log_time"),
               f.int(8, "create_time"), f.int(8, "data_size"), f.str("name"),
               f.str("media_type"))
    elif op == STATISTICS:
        out = {"message_count": f.int(8, "message_count"),
               "schema_count": f.int(2, "schema_count"),
               "channel_count": f.int(4, "channel_count"),
               "attachment_count": f.int(4, "attachment_count"),
               "metadata_count": f.int(4, "metadata_count"),
               "chunk_count": f.int(4, "chunk_count"),
               "message_start_time": f.int(8, "message_start_time"),
               "message_end_time": f.int(8, "message_end_time"),
               "channel_message_counts": dict(f.pairs("channel_message_counts", 2, 8))}
    else:  # SUMMARY_OFFSET
        out = (f.int(1, "group_opcode"), f.int(8, "group_start"), f.int(8, "group_length"))
    f.done()
    return out


FIELDS = {METADATA_INDEX: ("offset", "length", "name"),
          ATTACHMENT_INDEX: ("offset", "length", "log_time", "create_time", "data_size", "name",
                             "media_type")}


def _first_difference(op: int, got: Any, want: Any) -> str:
    if isinstance(got, dict):
        for k in got:
            if got[k] != want[k]:
                return f"field {k} is {got[k]}, expected {want[k]}"
    for k, g, w in zip(FIELDS[op], got, want, strict=False):
        if g != w:
            return f"field {k} is {g!r}, expected {w!r}"
    return "differs"


def _compare(w: Any, op: int, wanted: list, what: str) -> None:
    got = w.index[op]
    for (start, _, value), want in zip(got, wanted, strict=False):
        if value != want:
            raise Bad(f"{NAMES[op]} at byte {start} ({what}): {_first_difference(op, value, want)}",
                       start)
    if len(got) != len(wanted):
        at = got[len(wanted)][0] if len(got) > len(wanted) else w.data_end
        raise Bad(f"{len(got)} {NAMES[op]} records for {len(wanted)} {what}s", at)


def _statistics(w: Any) -> dict[str, Any]:
    first, last = w.span or (0, 0)
    return {"message_count": sum(w.counts.values()), "schema_count": len(w.schemas),
            "channel_count": len(w.channels), "attachment_count": len(w.attachments),
            "metadata_count": len(w.metadata), "chunk_count": len(w.chunks),
            "message_start_time": first, "message_end_time": last,
            "channel_message_counts": dict(w.counts)}


def _groups(w: Any) -> list[tuple[int, int, int]]:
    """(opcode, start, length) of each run of same-opcode summary records."""
    out: list[list[int]] = []
    for op, start, end in w.summary:
        if op == SUMMARY_OFFSET:
            break
        if out and out[-1][0] == op:
            out[-1][2] = end - out[-1][1]
        else:
            out.append([op, start, end - start])
    return [tuple(g) for g in out]


def check_summary(w: Any, footer: int) -> None:
    """Raise :class:`Bad` (located at the summary record) where the summary contradicts the
    data section. ``w``: the finished ``mcapcheck._Walk``; ``footer``: the footer's offset."""
    _compare(w, CHUNK_INDEX, w.chunks, "chunk")
    _compare(w, METADATA_INDEX, w.metadata, "metadata record")
    _compare(w, ATTACHMENT_INDEX, w.attachments, "attachment")
    stats = w.index[STATISTICS]
    if len(stats) > 1:
        raise Bad(f"{len(stats)} statistics records", stats[1][0])
    if stats:
        _compare(w, STATISTICS, [_statistics(w)], "file")
    groups = _groups(w)
    listed = [(s, v) for s, _, v in w.index[SUMMARY_OFFSET]]
    starts = {s for _, s, _ in w.summary} | {footer}
    for start, (op, at, length) in listed:
        if length == 0 and at in starts and op not in {g[0] for g in groups}:
            continue  # an empty group (the writer lists those too)
        if (op, at, length) not in groups:
            raise Bad(f"summary offset at byte {start}: group 0x{op:02x} at byte {at}, "
                       f"{length} bytes, is not a group of summary records", start)
    for g in groups:
        if g not in [v for _, v in listed] and listed:
            raise Bad(f"no summary offset for the {NAMES.get(g[0], '?')} records at byte "
                       f"{g[1]}", listed[0][0])
