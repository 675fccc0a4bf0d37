"""A user's config files are data: read bounded, parsed as plain YAML, checked against the
schema, and handed to Hydra as data (ConfigStore nodes), never as files Hydra would compose.

A layout given by path (``layout=/p/mine.yaml``) or a group option found in a user search-path
folder (``hydra.searchpath=[file://DIR] layout=mine`` -> ``DIR/layout/mine.yaml``) is read here:
a regular file of at most :data:`MAX_BYTES` (env ``ICARUS_MAX_CONFIG_BYTES``), UTF-8 YAML with
at most :data:`MAX_NODES` nodes once aliases are expanded, no ``# @package`` directive, no
``defaults`` or ``hydra`` key, no ``_target_`` or other ``_key_`` anywhere, no ``${...}``, only
the group schema's keys. Nothing is written anywhere.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml
from hydra.core.config_store import ConfigStore

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .schemacheck import value_errors

MAX_BYTES = int(os.environ.get("ICARUS_MAX_CONFIG_BYTES", 4 * 2**20))  # [bytes] per file
MAX_NODES = 200_000  # YAML nodes after alias expansion
MAX_DEPTH = 64  # nesting of YAML collections
# Blocks in a layout file: Hydra's composition copies a config many times over (a 3,000-block
# file took 25 s to compose, 20,000 blocks two minutes, before any check of the layout), so the
# count is refused up front. A bigger world: a layout `generator` (one line of config).
MAX_LAYOUT_BLOCKS = int(os.environ.get("ICARUS_MAX_LAYOUT_BLOCKS", 1000))
ORIGINS_ENV = "ICARUS_CONFIG_ORIGINS"  # {"group/option": file} of the options registered here
SEARCH_ENV = "ICARUS_SEARCH_DIRS"  # the user search-path folders (for knowledge files)
_PACKAGE = re.compile(rb"^\s*#\s*@package", re.MULTILINE)
_LAYOUT_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}")


class UserFileError(ValueError):
    """A user file that cannot be used; the message names the file and what is wrong."""


# -- reading -----------------------------------------------------------------------------------
def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "is a directory"), (stat.S_ISFIFO, "is a FIFO"),
                       (stat.S_ISCHR, "is a character device"),
                       (stat.S_ISBLK, "is a block device"), (stat.S_ISSOCK, "is a socket")):
        if test(mode):
            return name
    return "is not a regular file"


def read_user_file(path: str | Path, what: str, limit: int | None = None) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes, or UserFileError saying what
    the path is (missing, a directory, a FIFO, a device, a symlink loop, too big...).
    Opened non-blocking and checked on the open descriptor, so a FIFO never blocks."""
    limit = MAX_BYTES if limit is None else limit
    label = f"{what} {path}"
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        reason = {errno.ENOENT: "not found", errno.ELOOP: "symlink loop (too many levels "
                  "of symbolic links)", errno.EACCES: "permission denied",
                  errno.ENOTDIR: "not found (a part of the path is not a directory)",
                  errno.ENAMETOOLONG: "file name too long",
                  errno.EISDIR: "is a directory"}.get(exc.errno, exc.strerror)
        try:  # a socket (ENXIO), a device without a driver...: say what the path is
            mode = os.stat(path).st_mode
            if not stat.S_ISREG(mode):
                reason = f"{_kind(mode)} (not a regular file)"
        except OSError:
            pass
        raise UserFileError(f"{label}: {reason}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise UserFileError(f"{label}: {_kind(st.st_mode)} (not a regular file)")
        if st.st_size > limit:
            raise UserFileError(f"{label}: {st.st_size} bytes; config files are limited to "
                                f"{limit} bytes (ICARUS_MAX_CONFIG_BYTES)")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise UserFileError(f"{label}: cannot read: {exc.strerror}") from None
    finally:
        os.close(fd)
    if size > limit:
        raise UserFileError(f"{label}: more than {limit} bytes (ICARUS_MAX_CONFIG_BYTES)")
    return b"".join(chunks)


# libyaml's parser (in PyYAML's wheels) makes the events four times faster than PyYAML's
# pure-Python scanner and parser (20,000 blocks: 0.8 s instead of 3.2 s); the nodes are still
# composed here, in Python, so the bounds below hold with either.
_PARSER = yaml._yaml.CParser if yaml.__with_libyaml__ else None
_EVENTS = (_PARSER,) if _PARSER is not None else (yaml.reader.Reader, yaml.scanner.Scanner,
                                                   yaml.parser.Parser)


class _BoundedLoader(yaml.composer.Composer, *_EVENTS, yaml.constructor.SafeConstructor,
                     yaml.resolver.Resolver):
    """A safe loader that counts every node as often as aliases repeat it and refuses more than
    MAX_NODES (an alias bomb is refused after composing its small text), nesting deeper than
    MAX_DEPTH, recursive aliases and duplicate keys."""

    def __init__(self, stream: str) -> None:
        if _PARSER is not None:
            _PARSER.__init__(self, stream)
        else:
            yaml.reader.Reader.__init__(self, stream)
            yaml.scanner.Scanner.__init__(self)
            yaml.parser.Parser.__init__(self)
        yaml.composer.Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        yaml.resolver.Resolver.__init__(self)
        self._weight: dict[int, int] = {}
        self._depth = 0

    def compose_node(self, parent, index):  # noqa: ANN001, ANN201 - PyYAML's signature
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            target = self.anchors.get(event.anchor)
            if target is not None and id(target) not in self._weight:
                raise yaml.composer.ComposerError(None, None, "recursive alias",
                                                  event.start_mark)
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise yaml.composer.ComposerError(None, None, f"nested deeper than {MAX_DEPTH}",
                                              self.peek_event().start_mark)
        node = super().compose_node(parent, index)
        self._depth -= 1
        if id(node) not in self._weight:
            self._weight[id(node)] = self._weigh(node)
        if self._weight[id(node)] > MAX_NODES:
            raise yaml.composer.ComposerError(
                None, None, f"more than {MAX_NODES} values once aliases are expanded "
                "(an alias bomb?)", node.start_mark)
        return node

    def _weigh(self, node: yaml.Node) -> int:
        w = self._weight
        if isinstance(node, yaml.SequenceNode):
            return 1 + sum(w.get(id(c), 1) for c in node.value)
        if isinstance(node, yaml.MappingNode):
            seen = set()
            for k, _ in node.value:
                if isinstance(k, yaml.ScalarNode) and k.tag != "tag:yaml.org,2002:merge":
                    if k.value in seen:
                        raise yaml.constructor.ConstructorError(
                            None, None, f"key {k.value!r} given twice", k.start_mark)
                    seen.add(k.value)
            return 1 + sum(w.get(id(k), 1) + w.get(id(v), 1) for k, v in node.value)
        return 1


def load_yaml(data: bytes, label: str) -> Any:
    """Plain data from YAML text (safe tags only, bounded), or UserFileError ``label:line:col``."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UserFileError(f"{label}: not UTF-8 text: {exc.reason} at byte {exc.start}") \
            from None
    loader = None
    try:
        loader = _BoundedLoader(text)  # PyYAML's reader checks the characters here already
        return loader.get_single_data()  # libyaml's as it goes
    except yaml.reader.ReaderError as exc:
        pos = exc.position  # libyaml's: a byte offset of the UTF-8 text
        if _PARSER is not None:
            pos = len(data[:pos].decode("utf-8", errors="ignore"))
        line = text.count("\n", 0, pos) + 1
        col = pos - (text.rfind("\n", 0, pos) + 1) + 1
        char = exc.character if isinstance(exc.character, int) else ord(exc.character)
        raise UserFileError(f"{label}:{line}:{col}: invalid YAML: unacceptable character "
                            f"#x{char:04x} (special characters are not allowed)") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{label}:{mark.line + 1}:{mark.column + 1}" if mark else label
        what = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        context = getattr(exc, "context", None)
        if what == "exceeded maximum nesting depth":  # libyaml's own bound (1000), above ours
            what, context = f"nested deeper than {MAX_DEPTH}", None
        raise UserFileError(f"{where}: invalid YAML: {what}"
                            + (f" ({context})" if context else "")) from None
    except RecursionError:
        raise UserFileError(f"{label}: invalid YAML: nested too deeply") from None
    finally:
        if loader is not None:
            loader.dispose()


# -- checking ----------------------------------------------------------------------------------
def group_file(path: str | Path, group: str) -> dict[str, Any]:
    """A user's option file of ``group`` as checked plain data, or UserFileError."""
    label = f"{group} file {path}"
    raw = read_user_file(path, f"{group} file")
    if _PACKAGE.search(raw):
        raise UserFileError(f"{label}: '# @package' directives are not allowed (a user file "
                            f"is the {group} section, nothing else)")
    data = load_yaml(raw, str(path))
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise UserFileError(f"{label}: expected a mapping of {group} settings, got "
                            f"{type(data).__name__}")
    for key in ("defaults", "hydra"):
        if key in data:
            raise UserFileError(f"{label}: key {key!r} is not allowed (a user file holds "
                                f"{group} settings only)")
    problems = (layout_errors(data) if group == "layout" else []) or value_errors(group, data)
    if problems:
        raise UserFileError(f"{label}: {problems[0]}")
    return data


def layout_errors(data: dict[str, Any]) -> list[str]:
    """A name that is a safe file name, and blocks that are mappings with numeric x and y
    (NaN is a number here: the layout's own validation names it)."""
    name = data.get("name")
    if name is None:
        return ["name: missing value (a layout needs a name)"]
    if not isinstance(name, str) or not _LAYOUT_NAME.fullmatch(name) or ".." in name:
        return [f"name: expected letters, digits, '_', '-', '.' (at most 64, no '..'), "
                f"got {name!r:.80}"]
    blocks = data.get("blocks")
    if isinstance(blocks, list) and len(blocks) > MAX_LAYOUT_BLOCKS:
        return [f"blocks: {len(blocks)} blocks; a layout file holds at most "
                f"{MAX_LAYOUT_BLOCKS} (env ICARUS_MAX_LAYOUT_BLOCKS; a bigger world: a "
                f"generator, see conf/layout/random.yaml)"]
    for i, b in enumerate(blocks if isinstance(blocks, list) else ()):
        if not isinstance(b, dict):
            return [f"blocks[{i}]: expected a mapping {{name: ..., x: ..., y: ...}}, got {b!r:.80}"]
        label = f"block {b['name']} (blocks[{i}])" if "name" in b else f"blocks[{i}]"
        for axis in ("x", "y"):
            if axis not in b:
                named = f" for block {b['name']}" if "name" in b else ""
                return [f"blocks[{i}].{axis}: missing value{named} (every block needs x and y [m])"]
            v = b[axis]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                return [f"{label}: {axis} must be a number [m], got {v!r:.80}"]
    return []


# -- handing to Hydra --------------------------------------------------------------------------
def register(group: str, name: str, data: dict[str, Any], origin: str) -> None:
    """Make ``group=name`` select ``data`` (a ConfigStore node, read by nobody else) and
    remember its file for error messages (also in launcher subprocesses: the environment)."""
    ConfigStore.instance().store(group=group, name=name, node=data)
    origins = json.loads(os.environ.get(ORIGINS_ENV, "{}"))
    origins[f"{group}/{name}"] = origin
    os.environ[ORIGINS_ENV] = json.dumps(origins, sort_keys=True)


def origin(group: str, name: str) -> str:
    """The file a registered option came from, or ``""``."""
    try:
        return str(json.loads(os.environ.get(ORIGINS_ENV, "{}")).get(f"{group}/{name}", ""))
    except ValueError:
        return ""


def set_search_dirs(dirs: list[str]) -> None:
    os.environ[SEARCH_ENV] = json.dumps(dirs)


def search_dirs() -> tuple[str, ...]:
    """The user search-path folders run.py took from ``hydra.searchpath`` (Hydra never sees
    them); knowledge files are looked up in their ``knowledge/`` folders."""
    try:
        dirs = json.loads(os.environ.get(SEARCH_ENV, "[]"))
    except ValueError:
        return ()
    return tuple(str(d) for d in dirs) if isinstance(dirs, list) else ()


def option_name(stem: str, content: bytes, taken: set[str]) -> str:
    """A group option name for a file: its stem made safe, with a content hash when the
    stem is taken (a shipped option, or another file of the same stem)."""
    base = re.sub(r"[^A-Za-z0-9_.-]", "_", stem).strip(".") or "layout"
    if base in taken:
        base = f"{base}-{hashlib.sha256(content).hexdigest()[:8]}"
    return base
