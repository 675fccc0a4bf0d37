"""A run owns its folder: safe names, a lock while it writes, ownership by config hash, the
removal of what an earlier run left, and the check that a complete recording is intact.

- ``run_id``, layout names and sweep names match :data:`NAME` (no ``/``, no ``..``), and a
  run folder resolves (symlinks followed) to a place under ``output_root``.
- :func:`claim` takes ``<folder>/.lock`` (``fcntl.flock``, released by the OS when the process
  dies): a second run into the folder fails at once. Under the lock it refuses a folder that
  holds a run of another config (unless ``force``) and removes the project's files of the old
  run (:data:`RUN_FILES`), nothing else.
- :func:`intact` compares a summary's recorded file sizes and ``run.mcap`` sha256 with the
  files on disk: a run is skipped as complete only if they match.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from icarus.errors import IcarusError

SUMMARY = "summary.json"
MCAP = "run.mcap"
RRD = "run.rrd"
LEARNED = "learned_skills.lisp"
LOCK = ".lock"
# Every file a run writes into its folder (summary.json first: it is removed before the rest,
# so no summary ever describes files being replaced).
RUN_FILES = (SUMMARY, MCAP, RRD, LEARNED, "summary.json.tmp")
NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]*")
MAX_NAME = 128  # characters of a run_id, layout name or sweep name


class RunDirError(IcarusError):
    """A run folder that this run may not write (unsafe name, locked, another run's)."""


class RunIOError(IcarusError):
    """Writing a run's file failed (disk full, file too large, permission...)."""

    def __init__(self, path: str | Path, exc: OSError, doing: str = "cannot write") -> None:
        reason = exc.strerror or str(exc) or type(exc).__name__
        code = errno.errorcode.get(exc.errno or 0, "")
        super().__init__(f"{doing} {path}: {reason}" + (f" ({code})" if code else ""))
        self.path, self.reason = str(path), reason


def check_name(what: str, value: Any, max_len: int = MAX_NAME) -> str:
    """``value`` if it is a safe single folder name, else a :class:`RunDirError`."""
    text = str(value)
    if not NAME.fullmatch(text) or ".." in text or len(text) > max_len:
        raise RunDirError(
            f"{what} {text[:200]!r}: not a safe folder name; expected 1-{max_len} letters, "
            "digits, '.', '_' or '-', starting with a letter or digit, without '..'")
    return text


def under(root: str | Path, path: str | Path, what: str) -> Path:
    """``path`` if it resolves (symlinks followed) strictly inside ``root``."""
    real_root = os.path.realpath(root)
    real = os.path.realpath(path)
    if real == real_root or os.path.commonpath([real_root, real]) != real_root:
        raise RunDirError(f"{what}: folder {path} resolves to {real}, which is not inside "
                          f"output_root {real_root}")
    return Path(path)


def run_folder(root: str | Path, run_id: str) -> Path:
    """``<root>/<run_id>`` after checking the name (a derived id may be longer than a given
    one: layout name + solver + sim + seed + hash) and where it resolves."""
    check_name("run_id", run_id, max_len=220)
    return under(root, Path(root) / run_id, f"run_id {run_id!r}")


def read_summary(out: Path) -> dict | None:
    try:
        s = json.loads((out / SUMMARY).read_text())
    except (OSError, ValueError):
        return None
    return s if isinstance(s, dict) else None


def is_locked(out: Path) -> bool:
    """Whether a run holds ``out``'s lock now."""
    try:
        fd = os.open(out / LOCK, os.O_RDONLY | os.O_CLOEXEC)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        return False
    except OSError:
        return True
    finally:
        os.close(fd)


@contextmanager
def claim(out: Path, config_hash: str, force: bool) -> Iterator[None]:
    """Hold ``out`` for one run: lock it, check whose it is, remove the old run's files."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd = os.open(out / LOCK, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    except OSError as exc:
        raise RunIOError(out if exc.filename is None else exc.filename, exc) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise RunDirError(
                f"run folder {out}: another run is writing it (it holds {out / LOCK}); wait "
                "for it to end, or give another run_id or output_root") from None
        check_owner(out, config_hash, force)
        remove_old(out)
        yield
    finally:
        os.close(fd)  # releases the lock


def check_owner(out: Path, config_hash: str, force: bool) -> None:
    """Refuse (unless ``force``) a folder whose run files belong to another config, or to no
    known config (run files without a readable summary.json)."""
    if force:
        return
    s = read_summary(out)
    if s is None:
        if (out / SUMMARY).exists():
            raise RunDirError(f"run folder {out}: {out / SUMMARY} is unreadable, so which run "
                              "wrote this folder is unknown; force=true replaces its run files")
        left = [n for n in RUN_FILES if (out / n).exists()]
        if left:
            raise RunDirError(f"run folder {out}: holds {', '.join(left)} but no "
                              "summary.json; force=true replaces them")
        return
    old = s.get("config_hash")
    if isinstance(old, str) and old and old != config_hash:
        raise RunDirError(
            f"run folder {out}: holds a run of another config (config hash {old[:12]}; this "
            f"run's is {config_hash[:12]}); force=true replaces it, or give another run_id")


def remove_old(out: Path) -> None:
    """Remove the files an earlier run wrote here (only :data:`RUN_FILES`)."""
    for name in RUN_FILES:
        p = out / name
        try:
            p.unlink(missing_ok=True)
        except OSError as exc:
            raise RunIOError(p, exc, "cannot remove the old run's file") from None


def file_record(out: Path, names: list[str]) -> dict[str, Any]:
    """``file_sizes`` of ``names`` and the ``mcap_sha256`` of run.mcap (None without one)."""
    sizes = {n: (out / n).stat().st_size for n in names}
    digest = sha256_file(out / MCAP) if MCAP in names else None
    return {"file_sizes": sizes, "mcap_sha256": digest}


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def intact(out: Path, summary: dict[str, Any]) -> bool:
    """Whether the files a summary lists are on disk with its recorded sizes and run.mcap has
    its recorded sha256 (a summary without those records cannot be trusted: False)."""
    sizes, names = summary.get("file_sizes"), summary.get("files")
    if not isinstance(sizes, dict) or not isinstance(names, list) or set(sizes) != set(names):
        return False
    try:
        if any((out / str(n)).stat().st_size != sizes[n] for n in names):
            return False
        if MCAP in names:
            return sha256_file(out / MCAP) == summary.get("mcap_sha256")
    except OSError:
        return False
    return True


@contextmanager
def writing(path: str | Path) -> Iterator[None]:
    """An ``OSError`` inside becomes a :class:`RunIOError` naming ``path``."""
    try:
        yield
    except OSError as exc:
        raise RunIOError(path, exc) from None
