"""MCAP framing for the whole-file check (``mcapcheck``): opcodes, strict field reading,
record frames, and the :class:`Damage` a check reports.

Record layout as in the MCAP specification (version 0): opcode (1 byte), content length (8),
content; integers little-endian, strings and byte arrays length-prefixed.
"""

from __future__ import annotations

from dataclasses import dataclass

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

# Of run.mcap; bump when channels or payloads change meaning.
# 2: icarus.config records the effective MujocoConfig (defaults filled in), kinematic sim = kind.
# 3: /scene and /tf are Protobuf-encoded Foxglove messages (were JSON).
# 4: every JSON channel has a real JSON Schema (generated from icarus.record / icarus.events);
#    /icarus/cycle's problem_solving is the agent's problem-solving cycle (summary.json's
#    count; was: an impasse or a push, decompose or skill-chain event).
# 5: /log (foxglove.Log); MuJoCo runs: /scene and /tf at every control tick (were: per cycle,
#    from the percepts), the robot on /robot/scene, /robot/tf_static, /robot/tf and
#    /robot/joint_states.
# 6: icarus.config's MujocoConfig has grasp (weld|friction) and scene.collisions, and the
#    grasp has pre-grasp and release phases: a v5 recording would not re-execute to its bytes.
# 7: MujocoConfig's scene has sleep (MuJoCo's sleeping, on by default) and its collisions
#    default is on: a v6 recording's config would re-execute differently.
# 8: MujocoConfig's scene has pad_timeconst (the fingertip pads' contact time constant), and
#    the friction grasp holds a block 6 mm below the grasp point: a v7 recording would
#    re-execute differently.
# 9: the friction grasp is the default (sim.grasp), and its grasps, releases and drops are
#    planned differently (robot.actions, round 4 of issue 15): a v8 recording of it would
#    re-execute differently.
SCHEMA_VERSION = 9

MAGIC = b"\x89MCAP0\r\n"
HEADER, FOOTER, SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX = range(1, 8)
CHUNK_INDEX, ATTACHMENT, ATTACHMENT_INDEX, STATISTICS, METADATA = range(8, 13)
METADATA_INDEX, SUMMARY_OFFSET, DATA_END = 0x0D, 0x0E, 0x0F
NAMES = {HEADER: "header", FOOTER: "footer", SCHEMA: "schema", CHANNEL: "channel",
         MESSAGE: "message", CHUNK: "chunk", MESSAGE_INDEX: "message index",
         CHUNK_INDEX: "chunk index", ATTACHMENT: "attachment",
         ATTACHMENT_INDEX: "attachment index", STATISTICS: "statistics", METADATA: "metadata",
         METADATA_INDEX: "metadata index", SUMMARY_OFFSET: "summary offset",
         DATA_END: "data end"}
DATA_OPS = {SCHEMA, CHANNEL, MESSAGE, CHUNK, MESSAGE_INDEX, ATTACHMENT, METADATA, DATA_END}
SUMMARY_OPS = {SCHEMA, CHANNEL, CHUNK_INDEX, ATTACHMENT_INDEX, STATISTICS, METADATA_INDEX,
               SUMMARY_OFFSET, FOOTER}
MAX_CHUNK = 1 << 31  # [byte] an uncompressed chunk larger than this is damage, not data


def kind(op: int | None) -> str:
    return f"{NAMES.get(op, 'unknown')} record, opcode 0x{op:02x}" if op is not None else "file"


@dataclass(frozen=True, slots=True)
class Damage:
    what: str
    offset: int  # [byte] where the problem was found
    start: int  # [byte] start of the record that holds it: the readable part ends here
    end: int | None = None  # [byte] end of that record (as declared)
    opcode: int | None = None
    cut: bool = False  # the file ends early (truncated) rather than being altered

    def __str__(self) -> str:
        if self.cut or self.opcode is None:
            return self.what
        return (f"corrupted record ({kind(self.opcode)}) at bytes {self.start}..{self.end}: "
                f"{self.what}")


class Bad(Exception):
    def __init__(self, what: str, offset: int):
        super().__init__(what)
        self.what, self.offset = what, offset


class Fields:
    """Strict little-endian field reader over ``data[start:end]``: a field that would run past
    ``end`` raises :class:`Bad` with its byte offset."""

    def __init__(self, data: bytes, start: int, end: int):
        self.data, self.p, self.end = data, start, end

    def take(self, n: int, what: str) -> bytes:
        if n < 0 or self.p + n > self.end:
            raise Bad(f"field {what} ({n} bytes at byte {self.p}) runs past the end of the "
                       f"record (byte {self.end})", self.p)
        out = self.data[self.p:self.p + n]
        self.p += n
        return out

    def int(self, size: int, what: str) -> int:
        return int.from_bytes(self.take(size, what), "little")

    def str(self, what: str) -> str:
        at = self.p
        raw = self.take(self.int(4, f"{what} length"), what)
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError:
            raise Bad(f"field {what} is not UTF-8 text", at) from None

    def bytes(self, width: int, what: str) -> bytes:
        return self.take(self.int(width, f"{what} length"), what)

    def map(self, what: str) -> dict[str, str]:
        size = self.int(4, f"{what} length")
        stop, out = self.p + size, {}
        if stop > self.end:
            raise Bad(f"field {what} ({size} bytes) runs past the end of the record", self.p)
        while self.p < stop:
            k = self.str(f"{what} key")
            out[k] = self.str(f"{what} value")
        if self.p != stop:
            raise Bad(f"field {what} overruns its declared length {size}", self.p)
        return out

    def pairs(self, what: str, key: int, value: int) -> list[tuple[int, int]]:
        size, at = self.int(4, f"{what} length"), self.p
        if size % (key + value):
            raise Bad(f"field {what} length {size} is not a multiple of {key + value}", at)
        raw = self.take(size, what)
        return [(int.from_bytes(raw[i:i + key], "little"),
                 int.from_bytes(raw[i + key:i + key + value], "little"))
                for i in range(0, size, key + value)]

    def done(self) -> None:
        if self.p != self.end:
            raise Bad(f"{self.end - self.p} bytes left over after the record's fields "
                       f"(byte {self.p})", self.p)


def frames(data: bytes, start: int, stop: int):
    """(opcode, start, content start, end) of each record in ``data[start:stop]``; a record
    that runs past ``stop`` is yielded as it is declared."""
    p = start
    while p < stop:
        if p + 9 > stop:
            yield None, p, p, stop
            return
        end = p + 9 + int.from_bytes(data[p + 1:p + 9], "little")
        yield data[p], p, p + 9, end
        if end > stop:
            return
        p = end


def record_at(data: bytes, offset: int) -> tuple[int, int, int | None] | None:
    """(start, end, opcode) of the top-level record holding byte ``offset`` (``None`` for the
    magic bytes or past the framing)."""
    for op, start, _, end in frames(data, len(MAGIC), len(data)):
        if start <= offset < end:
            return start, end, op
    return None


def metadata_spans(data: bytes) -> dict[str, tuple[int, int]]:
    """name -> (start, end) of each top-level metadata record (the first of a name)."""
    out: dict[str, tuple[int, int]] = {}
    for op, start, body, end in frames(data, len(MAGIC), len(data)):
        if op == METADATA and end <= len(data):
            try:
                out.setdefault(Fields(data, body, end).str("name"), (start, end))
            except Bad:
                pass
    return out
