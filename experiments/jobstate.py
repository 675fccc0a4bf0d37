"""A joblib sweep's shared state, unpickled once per worker instead of once per job.

Hydra's joblib launcher sends every job the same four objects beside its overrides: the
Hydra context (config loader, callbacks), the sweep's config, the task function and a deep
copy of Hydra's singletons (the ConfigStore with every registered config). A worker unpickles
them again for each job, then ``Singleton.set_state`` discovers Hydra's plugins again, and the
ConfigStore being a new object every job makes every config of it look new
(:mod:`experiments.hydracompose` digests them to know a job's shape): together a large part of
what a kinematic job costs in a worker.

:func:`install` wraps the launcher's ``delayed`` (hydra-joblib-launcher 1.2): the four objects
are pickled once per batch, into one :class:`Shared` (the bytes and their sha256), and each
job is sent its index, its overrides and that. A worker keeps the unpickled objects of the
last few digests (:data:`KEPT`) and calls the launcher's own ``execute_job`` with them, so a
job runs as Hydra runs it, with the state Hydra sent. A job after which the ConfigStore's
content differs from the sent state's (an entry registered, or replaced with other data) makes
its worker drop the kept objects, so the next job starts from the sent state again, as under
Hydra. Anything else than the launcher's
``execute_job`` with its six arguments goes through unchanged.
"""

from __future__ import annotations

import hashlib
import pickle
import threading
from collections import OrderedDict

from hydra.core.config_store import ConfigStore

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from . import hydracompose

KEPT = 2  # digests kept per worker (a sweep is one batch; a few sweeps in one process)
_kept: OrderedDict[str, tuple] = OrderedDict()
_lock = threading.Lock()
stats = {"unpickled": 0, "reused": 0, "dropped": 0}


class Shared:
    """The launcher's shared arguments of a batch, pickled once (``blob``: cloudpickle's
    bytes, the launcher's own pickler) and named by their sha256."""

    __slots__ = ("blob", "digest")

    def __init__(self, blob: bytes):
        self.blob = blob
        self.digest = hashlib.sha256(blob).hexdigest()

    def __getstate__(self):
        return self.blob, self.digest

    def __setstate__(self, state):
        self.blob, self.digest = state


def run_shared(idx: int, overrides, shared: Shared):
    """One job in a worker: the launcher's ``execute_job`` with the batch's shared objects
    (unpickled here once per digest)."""
    # deferred: the launcher plugin, only in a joblib worker
    from hydra_plugins.hydra_joblib_launcher import _core

    with _lock:
        kept = _kept.get(shared.digest)
        if kept is not None:
            _kept.move_to_end(shared.digest)
            stats["reused"] += 1
    if kept is None:
        state = pickle.loads(shared.blob)  # noqa: S301 - the parent's own pickle of Hydra's state
        kept = (state, _signature(_store_of(state)))
        stats["unpickled"] += 1
    state, entries = kept
    hydra_context, config, task_function, singleton_state = state
    try:
        return _core.execute_job(idx, overrides, hydra_context, config, task_function,
                                 singleton_state)
    finally:
        _keep(shared.digest, kept)


def _signature(store) -> tuple | None:
    """The content of a ConfigStore (:func:`hydracompose.store_signature`), None for none.
    Content, not objects: each job's ``Singleton.set_state`` makes Hydra discover its plugins
    again, which registers their configs again (the same data, new objects)."""
    return None if store is None else hydracompose.store_signature(store)


def _store_of(state: tuple):
    """The ConfigStore among the state's singletons, or None."""
    return state[3].get("instances", {}).get(ConfigStore) if isinstance(state[3], dict) else None


def _keep(digest: str, kept: tuple) -> None:
    """Keep the state for the next job, unless this job changed its ConfigStore (then the
    next job unpickles the state as sent)."""
    state, entries = kept
    with _lock:
        if entries is None or _signature(_store_of(state)) != entries:
            _kept.pop(digest, None)
            stats["dropped"] += 1
            return
        _kept[digest] = kept
        while len(_kept) > KEPT:
            _kept.popitem(last=False)


def _wrap(original_delayed, execute_job, dumps):
    last: list = [None, None]  # (the shared objects, their Shared) of the current batch

    def delayed(function):
        if function is not execute_job:
            return original_delayed(function)

        def make(*args, **kwargs):
            if len(args) != 6 or kwargs:
                return original_delayed(function)(*args, **kwargs)
            idx, overrides, *rest = args
            if last[0] is None or any(a is not b for a, b in zip(last[0], rest, strict=True)):
                last[0], last[1] = tuple(rest), Shared(dumps(tuple(rest)))
            return original_delayed(run_shared)(idx, overrides, last[1])

        return make

    return delayed


def install() -> bool:
    """Wrap the joblib launcher's ``delayed`` (True if installed; False without the plugin or
    with another version of it). Idempotent."""
    try:
        # deferred: the launcher plugin is optional
        from hydra_plugins.hydra_joblib_launcher import _core

        # deferred: joblib comes with the launcher plugin (its own pickler)
        from joblib.externals.cloudpickle import dumps
    except ImportError:
        return False
    if getattr(_core.delayed, "__module__", None) == __name__:
        return True
    if not callable(getattr(_core, "execute_job", None)):
        return False
    _core.delayed = _wrap(_core.delayed, _core.execute_job, dumps)
    return True
