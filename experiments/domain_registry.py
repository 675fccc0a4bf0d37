"""The domains a Hydra run may select (``domain=NAME``): a fixed registry, never a class
or module named by the config.

``domain=blocks`` (the default) is the letter task of the paper: layout, sim, faults and
knowledge groups as before, recorded byte for byte as before (the ``domain`` section is
not part of its spec). Any other domain runs its own symbolic world, built from the
registry's class with the world arguments of ``conf/domain/<name>.yaml`` (overridable,
``domain.top=1000``); its knowledge files (``domain.knowledge``) are read from the
domain's folder unless absolute; the ``layout``, ``sim``, ``faults`` and ``knowledge``
groups do not apply and are left out of its spec. Its summary carries the world's own
``report()`` (``world``: the subtraction's answer, where the packages ended...).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from domains.delivery import DeliveryWorld
from domains.hanoi.world import HanoiWorld
from domains.stacking import StackingWorld
from domains.subtraction import SubtractionWorld
from icarus import domain as interface
from icarus.errors import IcarusError

BLOCKS = "blocks"
ROOT = Path(__file__).resolve().parents[1]
# keys of a domain section that are not world arguments
RESERVED = ("name", "knowledge")
SYMBOLIC = {"kind": "symbolic"}  # the spec's ``sim`` of a domain run: no physics
# config groups and keys of the blocks domain alone (``tolerance``: its metres)
BLOCKS_ONLY = ("layout", "faults", "knowledge", "tolerance")


@dataclass(frozen=True)
class Domain:
    """A registered domain: its world class, the world arguments it accepts (name ->
    accepted Python types), the folder its knowledge files are read from and what it
    declares to the solver (moves, tolerance: :class:`icarus.domain.Domain`)."""

    name: str
    world: Callable[..., Any]
    args: dict[str, tuple[type, ...]]
    folder: Path
    declares: interface.Domain = interface.NEUTRAL


DOMAINS: dict[str, Domain] = {
    d.name: d for d in (
        # every action that succeeds is a move (a digit written, a package loaded, a road
        # driven, a block lifted or set down, a disk moved); numbers compare exactly
        Domain("subtraction", SubtractionWorld, {"top": (int, str), "bottom": (int, str)},
               ROOT / "domains" / "subtraction", interface.Domain("subtraction")),
        Domain("delivery", DeliveryWorld, {"roads": (str,), "trucks": (str,),
                                           "packages": (str,), "capacity": (int,)},
               ROOT / "domains" / "delivery", interface.Domain("delivery")),
        Domain("stacking", StackingWorld, {"stacks": (str,)}, ROOT / "domains" / "stacking",
               interface.Domain("stacking")),
        Domain("hanoi", HanoiWorld, {"disks": (int,), "pegs": (int,)}, ROOT / "domains" / "hanoi",
               interface.Domain("hanoi", moves=frozenset({"*move"}))),
    )
}


class DomainError(IcarusError):
    """A ``domain`` section that names no known domain or gives it bad arguments."""


def name_of(section: Any) -> str:
    """The domain a config's ``domain`` section selects (``blocks`` when absent)."""
    if section is None:
        return BLOCKS
    if not isinstance(section, dict):
        raise DomainError(f"domain: expected a mapping with a name, got {section!r:.80}")
    name = section.get("name", BLOCKS)
    if name != BLOCKS and name not in DOMAINS:
        raise DomainError(f"domain.name: unknown domain {name!r:.60}; known: "
                          f"{', '.join([BLOCKS, *sorted(DOMAINS)])}")
    return str(name)


def lookup(section: dict) -> Domain:
    return DOMAINS[name_of(section)]


def knowledge_names(section: dict) -> list[str]:
    """``domain.knowledge``: a non-empty list of file names."""
    files = section.get("knowledge")
    if isinstance(files, str):
        files = [files]
    if not isinstance(files, list) or not files or not all(isinstance(f, str) and f
                                                           for f in files):
        raise DomainError(f"domain.knowledge: expected a list of knowledge file names, "
                          f"got {files!r:.80}")
    return files


def world_args(section: dict) -> dict[str, Any]:
    """The world arguments of a domain section, checked against the registry (names and
    types; the world checks the values)."""
    d = lookup(section)
    out = {}
    for key, value in section.items():
        if key in RESERVED:
            continue
        if key not in d.args:
            raise DomainError(f"domain.{key}: not an argument of domain {d.name}; its "
                              f"arguments: {', '.join(d.args) or 'none'}")
        types = d.args[key]
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, types):
            want = " or ".join({int: "a whole number", str: "a string"}[t] for t in types)
            raise DomainError(f"domain.{key}: expected {want}, got {value!r:.80}")
        out[key] = value
    return out


def build_world(section: dict):
    """The domain's world, built from the registry's class: ``CLASS(**world_args)``."""
    d = lookup(section)
    args = world_args(section)
    try:
        return d.world(**args)
    except ValueError as exc:
        raise DomainError(f"domain {d.name}: {exc}") from None


def spec_config(config: dict) -> dict:
    """A domain run's spec config: the composed config without the groups and keys that
    apply to the blocks domain only, ``sim`` recorded as symbolic."""
    out = {k: v for k, v in config.items() if k not in BLOCKS_ONLY}
    out["sim"] = dict(SYMBOLIC)
    section = dict(out["domain"])
    section["knowledge"] = knowledge_names(section)
    world_args(section)  # names and types, before anything is read
    out["domain"] = section
    return out
