"""Hydra's composition, once per sweep shape: the jobs of a sweep differ in plain values.

Hydra composes every job of a multirun from scratch, twice (the sweeper checks the batch,
then the launcher composes each job again): about 90 ms of CPU a job, more than a kinematic
episode. Jobs that differ from a composed one only in plain value overrides (``seed=3``
where another job had ``seed=2``; not a config group, not ``+``/``~``, not a dict or list)
have the same defaults list, so their config is that job's, with the values set again.

:func:`install` wraps ``ConfigLoaderImpl._load_configuration_impl`` (hydra-core 1.3):

- a *template* per shape, the key being the config name, the run mode, every override
  except the plain values, the keys of the plain values in order, and the size and mtime of
  every file of the file config sources (an edited config file is a new shape) and a digest
  of every ConfigStore entry (a user option registered again with other data is one too);
- a job of a known shape is a deep copy of the template with Hydra's own
  ``_apply_overrides_to_config`` for its values, and the fields Hydra derives from the
  overrides set as Hydra sets them (``hydra.overrides.task``, ``hydra.job.override_dirname``,
  ``hydra.runtime.cwd``, ``hydra.job.env_set``): ``tests/test_hydracompose.py`` checks the
  result equals a full composition;
- the config a sweeper composed to check a job is handed once to the launcher that composes
  the same job in the same process (``n_jobs=1``), instead of a second copy; what a batch
  left unclaimed is dropped when the next batch is checked.

Both caches are bounded in entries and in the size of their configs' YAML text (a large
user layout does not make every job's config stay in memory), and locked (a threading
launcher composes jobs concurrently).

Anything else (another Hydra version, a failing composition) goes through Hydra unchanged.
"""

from __future__ import annotations

import copy
import hashlib
import os
import threading
import weakref
from collections import OrderedDict
from pathlib import Path

import hydra
from hydra._internal.config_loader_impl import ConfigLoaderImpl, get_overrides_dirname
from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import OverrideType
from hydra.plugins.sweeper import Sweeper
from omegaconf import OmegaConf, open_dict

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

TEMPLATES = 16  # shapes kept (least recently used dropped)
HANDOVERS = 64  # checked job configs kept for the launcher of the same process
# Kept configs' total size (characters of their YAML text) in each cache: a sweep over a large
# user layout holds no more than Hydra's own path by much (a checked config over the budget
# is not kept: the launcher derives it again; the newest template is kept whatever its size).
TEMPLATE_TEXT = 2 * 2**20
HANDOVER_TEXT = 2**20  # about 50 MB of OmegaConf nodes
_templates: OrderedDict = OrderedDict()
_handover: OrderedDict = OrderedDict()
# id(ConfigNode) -> (a weak reference to it: a reused id is seen; its content's digest).
# Weak: a launcher worker gets a new ConfigStore for every job; the old ones must go.
_digests: dict = {}
DIGESTS = 4096
_lock = threading.Lock()
_parser = OverridesParser.create()
_original = ConfigLoaderImpl._load_configuration_impl
stats = {"composed": 0, "derived": 0, "handed_over": 0}


def _plain(loader, o) -> bool:
    """A value assignment to a key that is not a config group."""
    if o.type is not OverrideType.CHANGE or o.is_hydra_override() or o.is_sweep_override():
        return False
    if o.package is not None or loader.repository.group_exists(o.key_or_group):
        return False
    return isinstance(o.value(), str | int | float | bool | type(None))


def _stat(path: str) -> tuple:
    """(size, mtime) of a file; of the link itself if it dangles (an editor's lock file,
    which Hydra never reads); (-1, -1) if it went away meanwhile."""
    for stat in (os.stat, os.lstat):
        try:
            st = stat(path)
            return st.st_size, st.st_mtime_ns
        except OSError:
            pass
    return -1, -1


def _files_signature(loader) -> tuple:
    """(path, size, mtime) of every file under the file config sources."""
    out = []
    for source in loader.repository.get_sources():
        if source.scheme() != "file":
            continue
        root = Path(source.path.removeprefix("file://"))
        for dirpath, _, files in os.walk(root):
            out += [(dirpath, name, *_stat(os.path.join(dirpath, name))) for name in files]
    return tuple(sorted(out))


def _digest(node) -> str:
    """A digest of a ConfigStore entry's content (computed once per entry object)."""
    hit = _digests.get(id(node))
    if hit is None or hit[0]() is not node:
        if len(_digests) > DIGESTS:
            _digests.clear()
        text = f"{node.package!r}\n{node.provider!r}\n{OmegaConf.to_yaml(node.node)}"
        hit = (weakref.ref(node), hashlib.sha256(text.encode()).hexdigest())
        _digests[id(node)] = hit
    return hit[1]


def store_signature(store=None) -> tuple:
    """(path, digest) of every entry of ``store`` (default: the ConfigStore): an option
    registered again with other data (a user layout file edited between two sweeps of one
    process) is a new shape."""
    out, stack = [], [("", (store or ConfigStore.instance()).repo)]
    while stack:
        prefix, tree = stack.pop()
        for name, entry in tree.items():
            if isinstance(entry, dict):
                stack.append((f"{prefix}{name}/", entry))
            else:
                out.append((prefix + name, _digest(entry)))
    return tuple(sorted(out))


def _shape(loader, config_name, parsed, plain, run_mode, from_shell, validate) -> tuple:
    fixed = tuple(("value", o.key_or_group) if p else o.input_line
                  for o, p in zip(parsed, plain, strict=True))
    return (config_name, str(run_mode), from_shell, validate, fixed, _files_signature(loader),
            store_signature())


def _derive(template, parsed, plain):
    """The template's config with this job's plain values, as Hydra would have composed it."""
    cfg = copy.deepcopy(template)
    ConfigLoaderImpl._apply_overrides_to_config(
        [o for o, p in zip(parsed, plain, strict=True) if p], cfg)
    app = [o for o in parsed if not o.is_hydra_override()]
    task = list(cfg.hydra.overrides.task)
    cfg.hydra.overrides.task = task[:len(task) - len(app)] + [o.input_line for o in app]
    with open_dict(cfg.hydra):
        for key in cfg.hydra.job.env_copy:
            cfg.hydra.job.env_set[key] = os.environ[key]
    cfg.hydra.runtime.cwd = os.getcwd()
    c = cfg.hydra.job.config.override_dirname
    cfg.hydra.job.override_dirname = get_overrides_dirname(
        overrides=app, kv_sep=c.kv_sep, item_sep=c.item_sep, exclude_keys=c.exclude_keys)
    return cfg


_checking = [False]  # inside _check_batch: keep each composed config for the launcher


def _load(self, config_name, overrides, run_mode, from_shell=True,
          validate_sweep_overrides=True):
    parsed = _parser.parse_overrides(overrides=list(overrides))
    plain = [_plain(self, o) for o in parsed]
    shape = _shape(self, config_name, parsed, plain, run_mode, from_shell,
                   validate_sweep_overrides)
    exact = (shape, tuple(overrides))
    with _lock:  # a threading launcher (joblib backend=threading) composes jobs concurrently
        cfg = None if _checking[0] else _handover.pop(exact, None)
        template, weight = _templates.get(shape, (None, 0))
        if cfg is not None:
            stats["handed_over"] += 1
            return cfg[0]
        if template is not None:
            _templates.move_to_end(shape)
    if template is None:
        cfg = _original(self, config_name, list(overrides), run_mode, from_shell,
                        validate_sweep_overrides)
        weight = len(OmegaConf.to_yaml(cfg))
        with _lock:
            stats["composed"] += 1
            _templates[shape] = (copy.deepcopy(cfg), weight)
            _trim(_templates, TEMPLATES, TEMPLATE_TEXT, keep=1)
    else:
        cfg = _derive(template, parsed, plain)
        stats["derived"] += 1
    if _checking[0]:
        with _lock:
            _handover[exact] = (cfg, weight)
            _trim(_handover, HANDOVERS, HANDOVER_TEXT, keep=0)
    return cfg


def _trim(cache: OrderedDict, count: int, text: int, keep: int) -> None:
    """Drop the oldest entries until at most ``count`` are left, of at most ``text``
    characters in all (the newest ``keep`` stay whatever their size)."""
    while len(cache) > keep and (len(cache) > count
                                 or sum(w for _, w in cache.values()) > text):
        cache.popitem(last=False)


def _check_batch(self, batch) -> None:
    """``Sweeper.validate_batch_is_legal`` (every job composed, so a bad one fails the sweep
    before any ran), keeping each config for a launcher in this process."""
    loader = self.hydra_context.config_loader if getattr(self, "hydra_context", None) \
        else self.config_loader
    _handover.clear()  # what an earlier batch checked and never launched is stale (cwd, env)
    _checking[0] = True
    try:
        for job in batch:
            loader.load_sweep_config(master_config=self.config, sweep_overrides=list(job))
    finally:
        _checking[0] = False


OFF_VARIABLE = "ICARUS_FULL_COMPOSE"  # set (to anything): Hydra composes every job itself


def install() -> bool:
    """Wrap Hydra's composition (hydra-core 1.3 only, and not when the environment has
    :data:`OFF_VARIABLE`, the old path the benchmark compares with; True if installed).
    Idempotent."""
    if not hydra.__version__.startswith("1.3.") or OFF_VARIABLE in os.environ:
        return False
    if ConfigLoaderImpl._load_configuration_impl is not _load:
        ConfigLoaderImpl._load_configuration_impl = _load
        Sweeper.validate_batch_is_legal = _check_batch
    return True
