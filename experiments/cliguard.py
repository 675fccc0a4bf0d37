"""What run.py's command line may say, read with Hydra's own override parser.

A whitelist: the project's own keys (checked against the schema at any depth, ``+``/``++``
included), group options (shipped, a layout file, or a file of a user search-path folder,
all read as data by :mod:`experiments.userfiles`), and a few Hydra settings
(:data:`HYDRA_ALLOWED`). Nothing else under ``hydra`` and no Hydra flag that loads configs or
pickles (``--config-dir``, ``--experimental-rerun``...). ``hydra.searchpath`` is consumed
here: Hydra never sees a user folder, so no user file can carry ``# @package``, ``hydra``
callbacks, a launcher or a ``_target_`` into the composition.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import (
    ChoiceSweep,
    Glob,
    IntervalSweep,
    Override,
    OverrideType,
    RangeSweep,
)
from hydra.errors import HydraException

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from . import userfiles
from .schema import SchemaError
from .schemacheck import type_at, value_errors

CONF = Path(__file__).resolve().parents[1] / "conf"
GROUPS = ("layout", "solver", "sim", "knowledge", "recording", "faults", "domain")
FLAGS = ("-m", "--multirun", "-h", "--help", "--hydra-help", "--version", "--resolve")
CFG_FLAGS = ("-c", "--cfg")  # followed by job | hydra | all
LAUNCHERS = ("basic", "joblib", "submitit_local", "submitit_slurm", "ray", "ray_cluster")
LAUNCHER_KEYS = (  # scalar settings of the launchers above (no paths, no shell lines)
    "n_jobs", "backend", "prefer", "verbose", "timeout", "batch_size",  # joblib
    "timeout_min", "cpus_per_task", "gpus_per_node", "tasks_per_node", "mem_gb", "nodes",
    "name", "partition", "qos", "comment", "constraint", "exclude", "gres", "cpus_per_gpu",
    "gpus_per_task", "mem_per_gpu", "mem_per_cpu", "account", "signal_delay_s",
    "max_num_timeout", "array_parallelism", "stderr_to_stdout",  # submitit
    "ray.init.num_cpus", "ray.init.num_gpus", "ray.remote.num_cpus", "ray.remote.num_gpus",
    "ray.init.include_dashboard", "ray.init.object_store_memory",  # Ray (docs/cluster.md)
)
HYDRA_ALLOWED = ("hydra.searchpath=[file://DIR,...]", f"hydra/launcher={'|'.join(LAUNCHERS)}",
                 "hydra.launcher.KEY=VALUE (KEY: " + ", ".join(LAUNCHER_KEYS) + ")",
                 "hydra.launcher.ray.init.address=auto|local|HOST:PORT|ray://HOST:PORT",
                 "+hydra.launcher.ray.init._temp_dir=/ABS/DIR",
                 "hydra.verbose=true|false|LOGGER")
_OPTION = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,127}")
_SAFE_STR = re.compile(r"[A-Za-z0-9_.:,@%+\-\[\]|&]{0,200}")
# Ray settings that take an address or a folder (docs/cluster.md); Ray's launcher config has
# no such keys until set, so these may be added with "+"
RAY_PATH_KEYS = {
    "ray.init.address": re.compile(r"(auto|local|(ray://)?[A-Za-z0-9.\-]{1,253}:[0-9]{1,5})"),
    "ray.init._temp_dir": re.compile(r"/[A-Za-z0-9_.\-/]{0,200}"),
}


class ArgvError(ValueError):
    """Refused command line arguments: one message per refusal."""

    def __init__(self, problems: list[str]):
        super().__init__("\n".join(problems))
        self.problems = problems


def check_flags(argv: list[str]) -> tuple[list[str], list[str], list[str]]:
    """(flags kept, overrides, problems): only :data:`FLAGS` and ``--cfg job|hydra|all``."""
    flags, overrides, problems = [], [], []
    it = iter(argv)
    for arg in it:
        if not arg.startswith("-"):
            overrides.append(arg)
        elif arg in FLAGS:
            flags.append(arg)
        elif arg in CFG_FLAGS or arg.startswith("--cfg="):
            value = arg.partition("=")[2] if "=" in arg else next(it, "")
            if value not in ("job", "hydra", "all"):
                problems.append(f"{arg}: expected job, hydra or all, got {value!r}")
            flags += ["--cfg", value]
        else:
            problems.append(f"flag {arg!r} is not allowed (it could load other configs or "
                            f"run code); allowed: {', '.join(FLAGS)}, --cfg job|hydra|all")
    return flags, overrides, problems


def _parse(arg: str) -> Override:
    try:
        return OverridesParser.create().parse_overrides([arg])[0]
    except HydraException as exc:
        raise ArgvError([f"override {arg!r}: {str(exc).splitlines()[0]}"]) from None


def _values(o: Override) -> list[Any]:
    """Every value an override can set (each choice of a sweep, a range's ends)."""
    v = o.value()
    if isinstance(v, ChoiceSweep):
        return [Override._convert_value(x) for x in v.list]
    if isinstance(v, RangeSweep):
        return [x for x in (v.start, v.stop) if x is not None]
    if isinstance(v, IntervalSweep):
        return [x for x in (v.start, v.end) if x is not None]
    return [v]


def _hydra_problem(o: Override) -> str | None:
    """None if ``o`` is one of the allowed Hydra settings, else the refusal."""
    key, values = o.key_or_group, _values(o)
    refuse = (f"override {o.input_line!r}: not allowed; under hydra only these may be set: "
              + "; ".join(HYDRA_ALLOWED))
    ray_key = key.startswith("hydra.launcher.ray.")
    if o.is_sweep_override() or not (o.type == OverrideType.CHANGE
                                     or (ray_key and o.type == OverrideType.ADD)):
        return refuse
    sub = key[len("hydra.launcher."):]
    if sub in RAY_PATH_KEYS:
        v = values[0]
        if isinstance(v, str) and RAY_PATH_KEYS[sub].fullmatch(v) and ".." not in v:
            return None
        return (f"override {o.input_line!r}: expected "
                + ("auto, local, HOST:PORT or ray://HOST:PORT" if sub.endswith("address")
                   else "an absolute folder path") + f", got {v!r:.80}")
    if key == "hydra/launcher":
        return None if values[0] in LAUNCHERS else refuse
    if key == "hydra.verbose":
        ok = values[0] if isinstance(values[0], list) else [values[0]]
        good = all(isinstance(x, bool) or (isinstance(x, str) and _OPTION.fullmatch(x))
                   for x in ok)
        return None if good else refuse
    if key.startswith("hydra.launcher.") and key[len("hydra.launcher."):] in LAUNCHER_KEYS:
        v = values[0]
        if isinstance(v, (bool, int, float)) or (isinstance(v, str) and _SAFE_STR.fullmatch(v)):
            return None
        return (f"override {o.input_line!r}: expected a number, a boolean or a word "
                f"(letters, digits and _.:,@%+-[]|&; no spaces or $), got {v!r:.80}")
    return refuse


def search_dirs(o: Override) -> list[str]:
    """The folders of ``hydra.searchpath=[...]``: ``file://`` or plain paths of directories."""
    v = o.value()
    if o.type != OverrideType.CHANGE or not isinstance(v, list) \
            or not all(isinstance(x, str) for x in v):
        raise ArgvError([f"override {o.input_line!r}: expected hydra.searchpath=[file://DIR,...]"])
    out = []
    for entry in v:
        path = entry[len("file://"):] if entry.startswith("file://") else entry
        if "://" in path or not path:
            raise ArgvError([f"hydra.searchpath: {entry!r}: only folders (file://DIR) are "
                             "allowed (a pkg:// entry imports Python code)"])
        if not os.path.isdir(path):
            what = "not a directory" if os.path.lexists(path) else "not found"
            raise ArgvError([f"hydra.searchpath: {entry!r}: {what}"])
        out.append(str(Path(path).resolve()))
    return out


def _is_path(value: str) -> bool:
    return value.lower().endswith((".yaml", ".yml")) or "/" in value or value.startswith("~")


class _Options:
    """Group options a command line selects that are not shipped: read, checked, registered."""

    def __init__(self, dirs: list[str]):
        self.dirs = dirs
        self.by_origin: dict[str, str] = {}  # file -> registered option name
        self.taken = {p.stem for g in GROUPS for p in (CONF / g).glob("*.yaml")}

    def resolve(self, group: str, value: Any) -> Any:
        if not isinstance(value, str):
            return value
        if group == "layout" and _is_path(value):
            return self._register(group, Path(value).expanduser(), by_path=True)
        if not _OPTION.fullmatch(value) or (CONF / group / f"{value}.yaml").is_file():
            return value  # shipped, or Hydra's "could not find" (which lists the options)
        for d in self.dirs:
            f = Path(d) / group / f"{value}.yaml"
            if os.path.lexists(f):
                return self._register(group, f, by_path=False)
        return value

    def _register(self, group: str, f: Path, by_path: bool) -> str:
        key = f"{group}:{os.path.abspath(f)}"
        if key in self.by_origin:
            return self.by_origin[key]
        try:
            data = userfiles.group_file(f, group)
        except userfiles.UserFileError as exc:
            raise ArgvError([str(exc)]) from None
        if by_path:
            stem = f.name.rsplit(".", 1)[0]
            name = userfiles.option_name(stem, str(os.path.abspath(f)).encode(), self.taken)
        else:
            name = f.stem
        self.taken.add(name)
        self.by_origin[key] = name
        userfiles.register(group, name, data, os.path.abspath(f))
        return name


def _group_override(o: Override, options: _Options) -> str:
    """The override with every option resolved (files registered), as a Hydra string."""
    if o.type != OverrideType.CHANGE or o.package is not None:
        raise ArgvError([f"override {o.input_line!r}: select a {o.key_or_group} option with "
                         f"{o.key_or_group}=OPTION (no +, ++, ~ or @package)"])
    v = o.value()
    if isinstance(v, Glob):
        return o.input_line or ""
    if isinstance(v, (RangeSweep, IntervalSweep)):
        raise ArgvError([f"override {o.input_line!r}: expected option names"])
    names = [options.resolve(o.key_or_group, x) for x in _values(o)]
    if any(not isinstance(n, str) for n in names):
        return o.input_line or ""  # Hydra's own type error
    text = ",".join(_quote(n) for n in names)
    if isinstance(v, ChoiceSweep) and not v.simple_form:
        text = f"choice({text})"
    return f"{o.key_or_group}={text}"


def _quote(name: str) -> str:
    """A registered option name as an override value: quoted unless a plain word."""
    if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_-]*", name) and name.lower() not in (
            "true", "false", "null", "nan", "inf", "infinity"):
        return name
    return "'" + name.replace("\\", "\\\\").replace("'", "\\'") + "'"


def check_argv(argv: list[str]) -> list[str]:
    """The command line Hydra may see (user files registered as data, ``hydra.searchpath``
    taken out), or ArgvError listing each refused argument."""
    flags, args, problems = check_flags(argv)
    if problems:  # a refused flag's own value would read as an override: report the flag only
        raise ArgvError(problems)
    parsed = []
    for a in args:
        try:
            parsed.append(_parse(a))
        except ArgvError as exc:
            problems += exc.problems
    dirs: list[str] = []
    for o in parsed:
        if o.key_or_group == "hydra.searchpath" and o.package is None:
            try:
                dirs += search_dirs(o)
            except ArgvError as exc:
                problems += exc.problems
    if problems:
        raise ArgvError(problems)
    userfiles.set_search_dirs(dirs)
    options, out = _Options(dirs), list(flags)
    for o in parsed:
        try:
            text = _checked(o, options)
        except ArgvError as exc:
            problems += exc.problems
            continue
        if text is not None:
            out.append(text)
    if problems:
        raise ArgvError(problems)
    return out


def _checked(o: Override, options: _Options) -> str | None:
    key = o.key_or_group
    if key == "hydra.searchpath" and o.package is None:
        return None
    if o.package is not None:
        raise ArgvError([f"override {o.input_line!r}: '@package' is not allowed"])
    if key == "hydra" or key.startswith(("hydra.", "hydra/")):
        problem = _hydra_problem(o)
        if problem:
            raise ArgvError([problem])
        return o.input_line
    if key in GROUPS:
        return _group_override(o, options)
    try:
        type_at(key.split("."))
    except SchemaError as exc:
        raise ArgvError([f"override {o.input_line!r}: {exc}"]) from None
    if isinstance(o.value(), Glob):
        raise ArgvError([f"override {o.input_line!r}: glob() selects group options only"])
    if o.type == OverrideType.DEL:  # every project key has a default or is required
        raise ArgvError([f"override {o.input_line!r}: deleting a setting is not supported "
                         f"(set {key}=VALUE instead)"])
    problems = [p for v in _values(o) for p in value_errors(key, v)]
    if problems:
        raise ArgvError([f"override {o.input_line!r}: {problems[0]}"])
    return o.input_line
