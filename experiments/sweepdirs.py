"""Where a sweep and its jobs write: one folder per sweep, one folder per distinct job config.

``conf/config.yaml`` names them through two resolvers registered here (:func:`register`):

- ``${icarus_sweep_name:${sweep_name},${hydra.overrides.task}}``: ``sweep_name`` if given (a
  safe folder name), else ``sweep-<hash8>`` of the sweep's sorted arguments (placement keys
  left out). Two sweeps with other arguments get other folders; the same command again resumes
  into the same one. The value is cached (``use_cache``; the key is the arguments' text), and
  Hydra copies the sweep's resolver cache into every job's config, so a job (whose own
  ``overrides.task`` is expanded) resolves the sweep's name, not one of its own.
- ``${icarus_job_subdir:${hydra:job.override_dirname}}``: Hydra's ``override_dirname`` with
  ``%`` and ``/`` escaped (a value cannot make a job folder nest or leave the sweep folder),
  plus ``+<hash8>`` of the job's overrides of keys ``override_dirname`` excludes that change
  the config (``knowledge.files``: its paths make poor folder names); names over 200 bytes end
  in a hash.
"""

from __future__ import annotations

import functools
import hashlib
from typing import Any

from hydra._internal.config_loader_impl import get_overrides_dirname
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .rundir import check_name

# Keys that say where a run goes, not what it does (as in spec._PLACEMENT_KEYS).
PLACEMENT = ("output_root", "run_id", "sweep_name", "force", "quiet", "json")
MAX_NAME = 200  # [bytes]: under the usual 255-byte limit of a file name
# Placement keys that name the one folder of the whole sweep: a sweep over them would put every
# job under the first value (sweep_name, output_root) or give one run id to many runs.
ONE_PER_SWEEP = ("sweep_name", "output_root", "run_id")


class SweepError(ValueError):
    """A sweep that cannot be laid out in folders as asked (said before any job runs)."""


def _hash8(lines: list[str]) -> str:
    return hashlib.sha256("\n".join(lines).encode()).hexdigest()[:8]


@functools.cache
def _parser() -> Any:
    return OverridesParser.create()


def _parsed(overrides: list[str]) -> list[Any]:
    return _parser().parse_overrides([str(o) for o in overrides])


def sweep_name(given: Any, overrides: list[str]) -> str:
    """``given`` (checked) or ``sweep-<hash8 of the sorted non-placement overrides>``."""
    if given not in (None, ""):
        return check_name("sweep_name", given)
    args = sorted(o.input_line for o in _parsed(overrides) if o.key_or_group not in PLACEMENT)
    return f"sweep-{_hash8(args)}"


def job_subdir(dirname: str, overrides: list[str], exclude: list[str]) -> str:
    """The folder of a job (see the module docstring)."""
    hidden = sorted(o.input_line for o in _parsed(overrides)
                    if o.key_or_group in exclude and o.key_or_group not in PLACEMENT)
    name = str(dirname).replace("%", "%25").replace("/", "%2F")
    if hidden:
        name = f"{name}+{_hash8(hidden)}" if name else _hash8(hidden)
    if len(name.encode()) > MAX_NAME:
        head = name.encode()[: MAX_NAME - 20].decode(errors="ignore")
        name = f"{head}+{_hash8([str(dirname), *hidden])}"
    return name


def _sweep_name_resolver(given: Any, overrides: Any) -> str:
    return sweep_name(given, list(overrides))


def _job_subdir_resolver(dirname: Any, *, _root_: Any) -> str:
    hc = _root_.hydra
    return job_subdir(str(dirname), list(hc.overrides.task),
                      list(hc.job.config.override_dirname.exclude_keys))


def register() -> None:
    """Register the two resolvers (idempotent)."""
    if not OmegaConf.has_resolver("icarus_sweep_name"):
        OmegaConf.register_new_resolver("icarus_sweep_name", _sweep_name_resolver,
                                        use_cache=True)
    if not OmegaConf.has_resolver("icarus_job_subdir"):
        OmegaConf.register_new_resolver("icarus_job_subdir", _job_subdir_resolver)


def check_overrides(overrides: list[str]) -> None:
    """Refuse a sweep over a key in :data:`ONE_PER_SWEEP`."""
    for o in _parsed(overrides):
        if o.key_or_group in ONE_PER_SWEEP and o.is_sweep_override():
            raise SweepError(f"{o.input_line}: a sweep cannot vary {o.key_or_group} (one value "
                             f"names the folder of the whole sweep); run one sweep per value")


def check_distinct(jobs: list[str]) -> None:
    """Refuse two jobs that would share one folder (a value listed twice, or jobs that differ
    only in keys the folder name leaves out, such as ``viewer``)."""
    seen: set[str] = set()
    for job in jobs:
        if job in seen:
            n = jobs.count(job)
            raise SweepError(f"{n} jobs of this sweep would share the folder {job!r}: a repeated "
                             "value, or values of a key that does not change the run (the same "
                             "config gives the same run); list each value once")
        seen.add(job)


def sweep_jobs(config: Any) -> list[str]:
    """The folder (relative to the sweep's) of every job the basic sweeper will launch."""
    hc = config.hydra
    od = hc.job.config.override_dirname
    exclude = list(od.exclude_keys)
    jobs = []
    for batch in BasicSweeper.split_arguments(_parsed(list(hc.overrides.task)), None):
        for job in batch:
            dirname = get_overrides_dirname(_parsed(job), exclude, str(od.item_sep),
                                            str(od.kv_sep))
            jobs.append(job_subdir(dirname, job, exclude))
    return jobs


register()  # at import: the task function's and the callback's module import this one
