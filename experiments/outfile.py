"""Safe outputs for the recording tools: never over an input, never a half-written file.

:func:`refuse_input` compares files by device and inode (so a hard link, a symlink or another
spelling of an input's path is caught, not only the same path); :func:`replacing` writes to a
temporary file in the destination's folder and renames it into place only when the writing
succeeded, so a failure (disk full, an exception, a kill) leaves the old file, if any, intact.
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from icarus.errors import IcarusError


class OutputError(IcarusError):
    """An output path that cannot or must not be written."""


def input_file(path: str | Path) -> os.stat_result:
    """``stat`` of an input that must be a regular file; a clear error for anything else
    (missing, a directory, a FIFO, a device), without opening it."""
    path = Path(path)
    try:
        st = path.stat()
    except FileNotFoundError:
        raise OutputError(f"{path}: no such file") from None
    except OSError as exc:
        raise OutputError(f"{path}: cannot be read ({exc.strerror})") from None
    if not stat.S_ISREG(st.st_mode):
        raise OutputError(f"{path}: {describe(st)}, not a regular file")
    return st


def describe(st: os.stat_result) -> str:
    m = st.st_mode
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO (named pipe)"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
                       (stat.S_ISSOCK, "a socket")):
        if test(m):
            return name
    return "a regular file" if stat.S_ISREG(m) else "not a regular file"


def refuse_input(out: str | Path, *inputs: str | Path) -> None:
    """Raise :class:`OutputError` if ``out`` is (by device and inode, after symlinks) one of
    ``inputs``, or exists and is not a regular file, or its folder is missing."""
    out = Path(out)
    try:
        st = out.stat()
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputError(f"{out}: cannot be written ({exc.strerror})") from None
    if st is not None:
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(f"{out}: is {describe(st)}; give a file path to write")
        for p in inputs:
            try:
                same = os.path.samefile(out, p)
            except OSError:
                same = False
            if same:
                raise OutputError(f"{out}: is the input {p} (same file); write the output to "
                                  "a new path")
    if out.is_symlink() and st is None:
        raise OutputError(f"{out}: is a dangling symlink; give a file path to write")
    folder = out.parent
    if not folder.is_dir():
        raise OutputError(f"{out}: folder {folder} does not exist")


@contextlib.contextmanager
def replacing_path(out: str | Path, *inputs: str | Path) -> Iterator[Path]:
    """A temporary path beside ``out`` (same suffix) that becomes ``out`` when the block ends
    without an error (checked with :func:`refuse_input` first); removed otherwise. OSErrors
    are raised as :class:`OutputError` naming ``out``."""
    out = Path(out)
    refuse_input(out, *inputs)
    target = out.resolve() if out.is_symlink() else out  # write through a symlink, keep it
    try:
        fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=f".tmp{target.suffix}",
                                    dir=target.parent)
        os.close(fd)
    except OSError as exc:
        raise OutputError(f"{out}: cannot be written ({exc.strerror})") from None
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except OSError as exc:
        raise OutputError(f"{out}: cannot be written ({exc.strerror or exc})") from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


@contextlib.contextmanager
def replacing(out: str | Path, *inputs: str | Path) -> Iterator[IO[bytes]]:
    """A binary stream whose content becomes ``out`` when the block ends without an error
    (see :func:`replacing_path`); flushed to disk before the rename."""
    with replacing_path(out, *inputs) as tmp:
        try:
            stream = open(tmp, "wb")  # noqa: SIM115 - closed below, before the rename
        except OSError as exc:
            raise OutputError(f"{out}: cannot be written ({exc.strerror})") from None
        with stream:
            yield stream
            stream.flush()
            os.fsync(stream.fileno())


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_bytes(out: str | Path, data: bytes, *inputs: str | Path) -> Path:
    """``out`` replaced by ``data`` as one step (see :func:`replacing`)."""
    with replacing(out, *inputs) as stream:
        stream.write(data)
    return Path(out)
