"""Structured-config schemas: a wrong type or an unknown key fails when Hydra composes the
config, with Hydra's message, before any world is built.

The ``sim`` schema is derived from :class:`robot.config.MujocoConfig` (field names, types and
optionality) when ``robot`` is importable, so a new MuJoCo field needs no change here; every
derived field defaults to ``None`` = "the MujocoConfig default". ``robot.config`` is plain
dataclasses: deriving the schema imports neither mujoco nor pinocchio.
"""

from __future__ import annotations

import dataclasses
import enum
import importlib
import types
import typing
from dataclasses import dataclass, field
from typing import Any, Optional  # noqa: UP035 - OmegaConf needs typing.Optional/List/Dict

from hydra import compose as hydra_compose
from hydra import initialize_config_dir
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING

from domains.blocks import T_GOAL
from experiments.paths import PACKAGE_ROOT

SCHEMA_NAME = "icarus_schema"


class Variant(enum.Enum):
    original = "original"
    extended = "extended"
    optimal = "optimal"


class Grounding(enum.Enum):
    none = "none"
    name = "name"
    random = "random"


class SimKind(enum.Enum):
    kinematic = "kinematic"
    mujoco = "mujoco"


class Compression(enum.Enum):
    zstd = "zstd"
    lz4 = "lz4"
    none = "none"


@dataclass
class BlockSchema:
    x: float = MISSING  # [m]
    y: float = MISSING  # [m]
    name: Optional[str] = None  # noqa: UP045


@dataclass
class ReachSchema:
    xmin: float = -0.6  # [m]
    xmax: float = 0.6
    ymin: float = -0.3
    ymax: float = 0.3


@dataclass
class TableSchema(ReachSchema):
    """The table top's extent (as the reach's) and its height."""

    height: float = 0.75  # [m]


@dataclass
class LayoutSchema:
    """Either ``blocks`` (explicit centres) or ``generator`` (``kind`` plus its arguments)."""

    name: str = MISSING
    block_width: float = 0.05  # [m]
    blocks: Optional[list[BlockSchema]] = None  # noqa: UP045
    generator: Optional[dict[str, Any]] = None  # noqa: UP045
    table: Optional[TableSchema] = None  # noqa: UP045
    reach: Optional[ReachSchema] = None  # noqa: UP045
    grippers: Optional[list[str]] = None  # noqa: UP045


@dataclass
class SolverSchema:
    variant: Variant = Variant.extended
    grounding: Grounding = Grounding.none
    depth_limit: int = 12


@dataclass
class KnowledgeSchema:
    files: list[str] = field(default_factory=lambda: ["blocks.lisp", "letters.lisp"])


@dataclass
class RecordingSchema:
    mcap: bool = True
    rrd: bool = True
    chunk_size: int = 65536  # [bytes]
    compression: Compression = Compression.zstd


class FaultKind(enum.Enum):
    none = "none"
    push = "push"
    slip = "slip"
    noise = "noise"


@dataclass
class FaultsSchema:
    """Faults injected during the run (domains/blocks/faults.py:FaultConfig); seed null = the run's."""

    kind: FaultKind = FaultKind.none
    seed: Optional[int] = None  # noqa: UP045
    move: int = 1
    at_cycle: int = 0
    block: str = ""
    offset_min: float = 0.03  # [m]
    offset_max: float = 0.06  # [m]
    times: int = 1
    noise_std: float = 0.001  # [m]
    noise_z: bool = False


_OMEGACONF_SCALARS = (int, float, str, bool)


def _omegaconf_type(tp: Any) -> Any:
    """The closest type OmegaConf can check, or ``Any``."""
    origin = typing.get_origin(tp)
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if tp in _OMEGACONF_SCALARS or (isinstance(tp, type) and issubclass(tp, enum.Enum)):
        return tp
    if origin in (typing.Union, types.UnionType) and len(args) == 1:
        return _omegaconf_type(args[0])
    if origin in (tuple, list) and args and all(a in _OMEGACONF_SCALARS for a in args[:1]):
        if origin is list or (len(args) == 2 and args[1] is Ellipsis) or len(set(args)) == 1:
            return list[args[0]]
    return Any


def mujoco_config_class() -> type | None:
    """``robot.config.MujocoConfig`` if the robot package is importable, else ``None``."""
    try:
        return importlib.import_module("robot.config").MujocoConfig
    except ImportError:
        return None


def derive_schema(cls: type, name: str) -> type:
    """A config schema with one field per dataclass field of ``cls``: scalars become
    ``Optional[...] = None`` (``None`` = the dataclass default), nested dataclasses a nested
    schema, anything else ``Any``."""
    hints = typing.get_type_hints(cls)
    fields: list[tuple[str, Any, Any]] = []
    for f in dataclasses.fields(cls):
        tp = hints.get(f.name, Any)
        if dataclasses.is_dataclass(tp):
            sub = derive_schema(tp, f"{name}_{f.name}")
            fields.append((f.name, sub, field(default_factory=sub)))
        else:
            fields.append((f.name, Optional[_omegaconf_type(tp)], field(default=None)))  # noqa: UP045
    return dataclasses.make_dataclass(name, fields)


def make_sim_schema(mujoco_cls: type | None) -> type:
    """``kind`` plus the fields of MujocoConfig (all optional: unset = its default)."""
    fields: list[tuple[str, Any, Any]] = [("kind", SimKind, field(default=SimKind.mujoco))]
    if mujoco_cls is not None:
        derived = derive_schema(mujoco_cls, "MujocoSchema")
        for f in dataclasses.fields(derived):
            if f.name != "kind":
                fields.append((f.name, f.type, f))
    return dataclasses.make_dataclass("SimSchema", fields)


SimSchema = make_sim_schema(mujoco_config_class())


@dataclass
class Config:
    layout: LayoutSchema = MISSING
    solver: SolverSchema = field(default_factory=SolverSchema)
    sim: SimSchema = field(default_factory=SimSchema)  # type: ignore[valid-type]
    knowledge: KnowledgeSchema = field(default_factory=KnowledgeSchema)
    recording: RecordingSchema = field(default_factory=RecordingSchema)
    faults: FaultsSchema = field(default_factory=FaultsSchema)
    # conf/domain/<name>.yaml: name, knowledge files, the world's arguments (any keys:
    # experiments.domain_registry checks them against the domain's world)
    domain: dict[str, Any] = field(default_factory=lambda: {"name": "blocks"})
    seed: int = 0
    goal: str = T_GOAL
    max_cycles: int = 600
    tolerance: float = 0.005  # [m]
    learning: bool = True
    output_root: str = "recordings"
    force: bool = False  # run again even if a complete recording of this config exists
    run_id: Optional[str] = None  # noqa: UP045
    sweep_name: str = "default"
    quiet: bool = False  # a single run: no live lines on stderr
    json: bool = False  # a single run: the summary as JSON on stdout
    viewer: str = "none"  # a single run streamed live to Rerun: none, spawn, serve-web


def register() -> None:
    """Put the primary schema in Hydra's ConfigStore (idempotent)."""
    ConfigStore.instance().store(name=SCHEMA_NAME, node=Config)


CONF = PACKAGE_ROOT / "conf"


def compose(overrides: list[str]):
    """The shipped ``config`` composed with ``overrides`` (the schema registered first), as
    ``experiments/run.py`` would compose it; Hydra's errors as Hydra raises them."""
    register()
    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        return hydra_compose("config", overrides=overrides)


# -- values: ranges, forms, keys (checked before Hydra composes, and again on the result) ------
class SchemaError(ValueError):
    """A config value or key the schema refuses; the message names the key."""


# dotted key -> (low, high, low excluded): "positive, finite, sane". Keys that do not exist in
# the schema (a MujocoConfig field renamed) are simply never looked up.
RANGES: dict[str, tuple[float | None, float, bool]] = {
    "seed": (0, 2**63 - 1, False),
    "max_cycles": (None, 1_000_000, False),  # lower bound and tolerance: pipeline.build_agent
    "solver.depth_limit": (1, 1000, False),
    "recording.chunk_size": (1024, 64 * 2**20, False),
    "layout.block_width": (0, 0.2, True),
    "layout.table.height": (0, 2.0, True),
    "layout.generator.count": (0, 1000, False),
    "layout.generator.spacing": (0.001, 2.0, False),
    "layout.generator.resolution": (0.001, 0.1, False),
    "layout.generator.seed": (0, 2**63 - 1, False),
    "sim.timestep": (1e-5, 0.01, False),  # [s]
    "sim.control_decimation": (1, 1000, False),
    "sim.ticks_per_cycle": (1, 10_000, False),
    "sim.max_action_time": (0, 3600.0, True),  # [s]
    "sim.settle_time": (0, 60.0, False),  # [s]
    "sim.scene.timestep": (1e-5, 0.01, False),
    "sim.scene.kp_base": (0, 1e7, True),
    "sim.scene.kp_arm": (0, 1e6, True),
    "sim.scene.kp_gripper": (0, 1e5, True),
    "sim.scene.dampratio": (0, 100.0, True),
    "sim.scene.armature": (0, 100.0, False),
    "sim.scene.impratio": (0, 1000.0, True),  # frictional / normal contact impedance
    "sim.scene.grip_torque": (0, 1.0, True),  # [N m] up to the URDF's effort limit
    "sim.scene.pad_timeconst": (0, 1.0, True),  # [s] MuJoCo holds it to 2 timesteps or more
    "sim.scene.start_x": (-3.0, 3.0, False),
    "sim.scene.start_y": (-3.0, 3.0, False),
    "sim.scene.start_yaw": (-7.0, 7.0, False),
    "sim.ik.position_cost": (0, 1e6, False),
    "sim.ik.orientation_cost": (0, 1e6, False),
    "sim.ik.posture_cost": (0, 1e6, False),
    "sim.ik.frame_gain": (0, 1.0, True),
    "sim.ik.lm_damping": (0, 1e3, False),
    "sim.ik.damping": (0, 1e3, False),
    "sim.ik.velocity_limit": (0, 100.0, True),  # [rad/s]
    "sim.ik.every": (1, 50, False),  # control ticks per IK solve
    "faults.move": (None, 10_000, False),  # lower bounds: domains.blocks.faults.FaultConfig
    "faults.at_cycle": (None, 1_000_000, False),
    "faults.times": (None, 1000, False),
    "faults.offset_min": (None, 1.0, False),
    "faults.offset_max": (None, 1.0, False),
    "faults.noise_std": (None, 0.1, False),
}
MAX_SETTLE_TICKS = 10_000  # sim.settle_time / control period: the world's build must end
