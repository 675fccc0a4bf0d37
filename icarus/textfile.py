"""Reading a user's text file with bounded work: one function for every loader.

The path must name a regular file (not a directory, FIFO, device or socket: those are
refused before anything is read, so ``/dev/zero`` cannot fill memory and a FIFO cannot
block), no larger than a byte limit (checked on the open file's size, then again while
reading, since a file may grow), and UTF-8 text. Every refusal is one located error
naming the path and what it is.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .errors import LocatedError, Pos

DEFAULT_MAX_BYTES = 2 * 1024 * 1024  # knowledge files are ~10 kB; 2 MiB reads in ~1-1.5 s CPU

_KINDS = (
    (stat.S_ISDIR, "a directory"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def file_kind(mode: int) -> str:
    """What a stat mode names, in words ("a directory", "a FIFO (named pipe)", ...)."""
    for test, name in _KINDS:
        if test(mode):
            return name
    return "a regular file" if stat.S_ISREG(mode) else "not a regular file"


def read_text_file(
    path: str | Path,
    what: str = "file",
    max_bytes: int = DEFAULT_MAX_BYTES,
    error: type[LocatedError] = LocatedError,
) -> str:
    """The UTF-8 text of the regular file ``path``, at most ``max_bytes`` bytes long.

    Raises ``error`` (a :class:`LocatedError`, at ``path:1:1``) when the path is missing,
    unreadable, not a regular file, over the limit, or not UTF-8; ``what`` names the file
    in the message ("knowledge file", "layout file")."""
    where = Pos(str(path), 1, 1)
    if max_bytes < 0:
        raise ValueError(f"max_bytes must be >= 0, got {max_bytes}")
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0)
    try:
        fd = os.open(path, flags)  # non-blocking: opening a FIFO must not wait for a writer
    except OSError as exc:
        raise error(f"cannot read {what}: {exc.strerror}", where) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{what} is {file_kind(st.st_mode)}, not a regular file", where)
        if st.st_size > max_bytes:
            raise error(
                f"{what} is {st.st_size} bytes, over the limit of {max_bytes} bytes", where
            )
        data = _read_at_most(fd, max_bytes + 1)
    except OSError as exc:
        raise error(f"cannot read {what}: {exc.strerror}", where) from None
    finally:
        os.close(fd)
    if len(data) > max_bytes:
        raise error(f"{what} grew past the limit of {max_bytes} bytes while read", where)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(
            f"not UTF-8 text: {exc.reason} at byte {exc.start} (is this a binary file?)", where
        ) from None


def _read_at_most(fd: int, n: int) -> bytes:
    chunks, left = [], n
    while left > 0:
        chunk = os.read(fd, min(left, 1 << 20))
        if not chunk:
            break
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)
