"""Building a run's world from its spec: the layout, the kinematic or MuJoCo world, the
injected faults (nothing runs here; :mod:`experiments.pipeline` runs the episode)."""

from __future__ import annotations

from domains.blocks.faults import FaultConfig, FaultyWorld
from domains.blocks.layout import Layout, from_mapping
from domains.blocks.world import KinematicWorld
from icarus.errors import IcarusError
from icarus.execute import check_actions

from . import domain_registry
from . import spec as spec_mod
from .spec import RunSpec


class RunError(IcarusError):
    """A run could not be set up (bad layout, knowledge or goal); the message names where."""


def build_layout(spec: RunSpec) -> Layout:
    data = {k: v for k, v in spec.config["layout"].items() if v is not None}
    if "blocks" in data:
        data["blocks"] = [{k: v for k, v in b.items() if v is not None} for b in data["blocks"]]
    has_blocks, has_gen = bool(data.get("blocks")), bool(data.get("generator"))
    source = layout_source(spec)
    if has_blocks == has_gen:
        raise RunError(f"{source}: give exactly one of 'blocks' or 'generator'")
    return from_mapping(data, source=source)


def layout_source(spec: RunSpec) -> str:
    """How errors name the layout: its label and, if known, its file."""
    return f"layout {spec.layout_label!r}" + (
        f" (file {spec.layout_file})" if spec.layout_file else ""
    )


def mujoco_config(spec: RunSpec):
    return spec_mod.mujoco_config(spec.config["sim"])


def build_world(spec: RunSpec, layout: Layout | None):
    if "domain" in spec.config:  # its registered world (no layout, no faults)
        return domain_registry.build_world(spec.config["domain"])
    faults = fault_config(spec)
    names = [b.name for b in layout.blocks]
    if faults.kind == "push" and faults.block and faults.block not in names:
        raise RunError(f"faults.block: no block named {faults.block!r} in layout "
                       f"{spec.layout_label!r}; expected one of {', '.join(names)}")
    world = build_plain_world(spec, layout)
    if faults.kind == "none":
        return world
    return FaultyWorld(world, faults)


def fault_config(spec: RunSpec):
    """The ``faults`` group as an :class:`icarus.faults.FaultConfig` (seed: the run's if unset)."""
    f = dict(spec.config.get("faults") or {"kind": "none"})
    if f.get("seed") is None:
        f["seed"] = int(spec.config["seed"])
    if f.get("block"):
        f["block"] = str(f["block"]).lower()  # block names fold case, as in layouts
    try:
        return FaultConfig(**{k: v for k, v in f.items() if v is not None})
    except (TypeError, ValueError) as exc:
        raise RunError(f"faults: {exc}") from None


def check_world_actions(spec: RunSpec, knowledge) -> None:
    """Every action the knowledge can issue is one the world registers (before it is built;
    a world that cannot be imported or an unknown kind is left to build_plain_world)."""
    kind = spec.config["sim"]["kind"]
    try:
        if kind == "kinematic":
            world = KinematicWorld
        elif kind == "mujoco":  # deferred: mujoco, pinocchio and pink are heavy
            # deferred: robot/ (mujoco, heavy), only for sim=mujoco
            from robot.world import MujocoWorld as world
        elif "domain" in spec.config:
            world = domain_registry.lookup(spec.config["domain"]).world
            if not hasattr(world, "action_names"):  # optional (icarus.env.Environment)
                return
        else:
            return
    except ImportError:
        return
    label = f"domain={spec.config['domain']['name']}" if "domain" in spec.config else f"sim={kind}"
    check_actions(knowledge, world.action_names(), label)


def build_plain_world(spec: RunSpec, layout: Layout):
    kind = spec.config["sim"]["kind"]
    if kind == "kinematic":
        return KinematicWorld(layout)
    if kind == "mujoco":
        try:  # deferred: mujoco, pinocchio and pink are heavy (and optional here)
            # deferred: robot/ (mujoco, heavy), only for sim=mujoco
            from robot.world import MujocoWorld
        except ImportError as exc:
            raise RunError(f"sim=mujoco needs robot.world (not importable: {exc})") from None
        return MujocoWorld(layout, mujoco_config(spec))
    raise RunError(f"sim: unknown kind {kind!r}; known: kinematic, mujoco")
