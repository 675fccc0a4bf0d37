"""From a composed Hydra config to a :class:`RunSpec`: plain JSON-native data, resolved
knowledge paths, the config hash and the run id. Nothing here builds a world or an agent.

The spec is what a run records (``run.mcap`` metadata) and what ``replay.py`` re-executes,
so it holds no machine-specific values (no output folder, no wall clock).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import MissingMandatoryValue

from icarus.errors import IcarusError, LocatedError
from icarus.textfile import read_text_file

from . import domain_registry
from .mcapfields import SCHEMA_VERSION  # noqa: F401 - re-exported: the recording's version
from .rundir import check_name

ROOT = Path(__file__).resolve().parents[1]
CONF_DIR = ROOT / "conf"

# Keys that say where a run goes or what it prints, not what it does: kept out of the hash
# and the record.
_PLACEMENT_KEYS = ("output_root", "run_id", "sweep_name", "force", "quiet", "json", "viewer")


class ConfigError(IcarusError):
    """A config value that composition could not check (a missing knowledge file...)."""


@dataclass(frozen=True, slots=True)
class KnowledgeFile:
    name: str  # as configured
    path: str  # where it was read from (absolute)
    sha256: str
    text: str


@dataclass(frozen=True, slots=True)
class RunSpec:
    config: dict[str, Any]  # resolved, JSON-native, without placement keys
    knowledge: tuple[KnowledgeFile, ...]
    config_hash: str  # sha256 hex of config + knowledge contents + schema version
    run_id: str
    layout_file: str = ""  # where the layout was read from; for messages only (not hashed)

    @property
    def solver_label(self) -> str:
        s = self.config["solver"]
        return s["variant"] if s["grounding"] == "none" else f"{s['variant']}-{s['grounding']}"

    @property
    def layout_label(self) -> str:
        """The layout's name; for a run of another domain than blocks, the domain's."""
        if "domain" in self.config:
            return str(self.config["domain"]["name"])
        return str(self.config["layout"].get("name") or "layout")


def to_plain(cfg: Any) -> dict[str, Any]:
    """A composed DictConfig (or a dict) as resolved JSON-native data, enums as strings."""
    if isinstance(cfg, DictConfig):
        try:
            data = OmegaConf.to_container(
                cfg, resolve=True, enum_to_str=True, throw_on_missing=True
            )
        except MissingMandatoryValue as exc:
            key = str(getattr(exc, "full_key", "") or "?")
            err = ConfigError(f"config key {key}: missing value (it has no default)")
            err.key = key  # type: ignore[attr-defined]
            raise err from None
    else:
        data = json.loads(json.dumps(cfg))
    data.pop("hydra", None)
    return data


def knowledge_dirs(search_dirs: tuple[str, ...] = ()) -> tuple[Path, ...]:
    """``conf/knowledge`` and ``<dir>/knowledge`` of every extra Hydra search-path dir."""
    dirs = [CONF_DIR / "knowledge"]
    for d in search_dirs:
        p = d[len("file://") :] if d.startswith("file://") else d
        if "://" not in p:
            dirs.append(Path(p) / "knowledge")
    return tuple(dirs)


def resolve_knowledge(
    files: list[str], search_dirs: tuple[str, ...] = (), first: tuple[Path, ...] = ()
) -> tuple[KnowledgeFile, ...]:
    """Read each knowledge file: absolute as is, else the first search dir that has it
    (the folders ``first`` before the knowledge dirs)."""
    out = []
    dirs = tuple(first) + knowledge_dirs(search_dirs)
    for name in files:
        candidates = [Path(name)] if os.path.isabs(name) else [d / name for d in dirs]
        # anything there (a directory, FIFO, device, symlink loop) is read and refused by kind
        path = next((c for c in candidates if c.exists() or c.is_symlink()), None)
        if path is None:
            raise ConfigError(
                f"knowledge file {name!r} not found (looked in: "
                f"{', '.join(str(c) for c in candidates)})"
            )
        try:
            text = read_text_file(path, "knowledge file")  # bounded, regular files only
        except LocatedError as exc:
            raise ConfigError(str(exc)) from None
        out.append(
            KnowledgeFile(
                name, str(path.resolve()), hashlib.sha256(text.encode()).hexdigest(), text
            )
        )
    return tuple(out)


def config_hash(config: dict[str, Any], knowledge: tuple[KnowledgeFile, ...]) -> str:
    payload = {
        "schema_version": SCHEMA_VERSION,
        "config": config,
        "knowledge": [[k.name, k.sha256] for k in knowledge],
    }
    return hashlib.sha256(canonical_json(payload).encode()).hexdigest()


def canonical_json(data: Any) -> str:
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True)


def build_dataclass(cls: type, given: dict, where: str):
    """``cls(**given)`` without the ``None`` values (= defaults), nested dataclasses too;
    an unknown key is an error naming the valid ones."""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(given) - set(fields))
    if unknown:
        raise ConfigError(
            f"{where}: unknown field(s) {', '.join(unknown)}; valid: {', '.join(sorted(fields))}"
        )
    kwargs = {}
    for k, v in given.items():
        if v is None:
            continue
        tp = hints.get(k)
        if isinstance(v, dict) and dataclasses.is_dataclass(tp):
            kwargs[k] = build_dataclass(tp, v, f"{where}.{k}")
        else:
            kwargs[k] = tuple(v) if isinstance(v, list) else v
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: {exc}") from None


def mujoco_config(sim: dict[str, Any]):
    """The :class:`robot.world.MujocoConfig` a ``sim`` config section means (unset = default)."""
    try:
        # deferred: robot/ (mujoco, heavy), only for sim=mujoco
        from robot.world import MujocoConfig
    except ImportError as exc:
        raise ConfigError(f"sim=mujoco needs robot.world (not importable: {exc})") from None
    from .schemacheck import value_errors  # deferred: the schema, only for sim=mujoco

    # a recorded config is checked as a composed one is: kinds, finiteness and RANGES (a
    # negative time constant would switch MuJoCo's contacts to direct stiffness, silently)
    errors = value_errors("sim", {**sim, "kind": "mujoco"})
    if errors:
        raise ConfigError("; ".join(errors[:5]))
    given = {k: v for k, v in sim.items() if k != "kind"}
    return build_dataclass(MujocoConfig, given, "sim")


def effective_sim(sim: dict[str, Any]) -> dict[str, Any]:
    """The ``sim`` section as it takes effect: for MuJoCo every MujocoConfig field with its
    value (defaults filled in, via ``dataclasses.asdict``), so the hash and the record change
    when a default does; for the kinematic world only ``kind`` (nothing else applies)."""
    kind = str(sim.get("kind"))
    if kind != "mujoco":
        return {"kind": kind}
    resolved = dataclasses.asdict(mujoco_config(sim))
    return {"kind": kind, **json.loads(json.dumps(resolved))}


def make_spec(
    cfg: Any,
    search_dirs: tuple[str, ...] = (),
    knowledge: tuple[KnowledgeFile, ...] | None = None,
    layout_file: str = "",
) -> RunSpec:
    """Build the spec; ``knowledge`` given (replay) skips reading files."""
    try:
        data = to_plain(cfg)
    except ConfigError as exc:
        key = getattr(exc, "key", "")
        if key.startswith("layout.") and layout_file:
            raise ConfigError(
                f"layout file {layout_file}: {key[len('layout.'):]}: missing value "
                "(every block needs x and y [m])"
            ) from None
        raise
    run_id = data.get("run_id")
    config = {k: v for k, v in data.items() if k not in _PLACEMENT_KEYS}
    section = config.pop("domain", None)  # blocks: not part of the spec (as before domains)
    if domain_registry.name_of(section) != domain_registry.BLOCKS:
        return _domain_spec(dict(config, domain=section), run_id, search_dirs, knowledge)
    config["sim"] = effective_sim(dict(config.get("sim") or {}))
    if knowledge is None:
        knowledge = resolve_knowledge(list(config["knowledge"]["files"]), search_dirs)
    digest = config_hash(config, knowledge)
    spec = RunSpec(config, knowledge, digest, "", layout_file)
    where = f" (layout file {layout_file})" if layout_file else ""
    check_name(f"layout name{where}", spec.layout_label)
    if run_id:  # also a folder name: checked here, so a bad one fails before any work
        check_name("run_id", run_id)
    else:
        run_id = (
            f"{spec.layout_label}-{spec.solver_label}-{config['sim']['kind']}"
            f"-s{config['seed']}-{digest[:8]}"
        )
    return RunSpec(config, knowledge, digest, str(run_id), layout_file)


def _domain_spec(config: dict[str, Any], run_id: Any, search_dirs: tuple[str, ...],
                 knowledge: tuple[KnowledgeFile, ...] | None) -> RunSpec:
    """The spec of a run of another domain than blocks (:mod:`experiments.domain_registry`):
    its knowledge read from the domain's folder first; run id ``<domain>-<solver>-s<seed>-``."""
    config = domain_registry.spec_config(config)
    d = domain_registry.lookup(config["domain"])
    if knowledge is None:
        knowledge = resolve_knowledge(config["domain"]["knowledge"], search_dirs, (d.folder,))
    digest = config_hash(config, knowledge)
    spec = RunSpec(config, knowledge, digest, "")
    if run_id:
        check_name("run_id", run_id)
    else:
        run_id = f"{d.name}-{spec.solver_label}-s{config['seed']}-{digest[:8]}"
    return RunSpec(config, knowledge, digest, str(run_id))
