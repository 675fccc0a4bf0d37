"""A symbolic delivery world: trucks drive packages along roads between locations.

Percepts (in name order within each type: locations, roads, trucks, packages):

- ``(location NAME)``; ``(road NAME from A to B)``, one per direction of a two-way road
  (``r-A-B`` and ``r-B-A``);
- ``(truck NAME at LOCATION)``; ``(package NAME at PLACE)``, PLACE a location or the truck
  carrying it.

Actions: ``(*load P T)`` a package onto a truck at its location, ``(*unload P T)`` a
package off a truck at the truck's location, ``(*drive T A B)`` a truck at A along the road
from A to B. A truck carries at most ``capacity`` packages. An action whose conditions do
not hold fails with a reason; an unknown action name raises
:class:`icarus.errors.ActionError`. Every action takes one cycle.

A world is given as text (the Hydra config's form) or as mappings:
``roads="loc1-loc2 loc2-loc3"``, ``trucks="truck1@loc1"``, ``packages="pkg1@loc1 pkg2@loc2"``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

from icarus.env import Percept

from ..symbolic import CYCLE_TIME, SymbolicWorld

MAX_OBJECTS = 64  # of each kind (locations, roads, trucks, packages)
_NAME = re.compile(r"[a-z][a-z0-9_-]{0,31}")
_LOCATION = re.compile(r"[a-z][a-z0-9_]{0,31}")  # no '-': it joins a road's ends


def _name(x, what: str, pattern: re.Pattern = _NAME) -> str:
    if not isinstance(x, str) or not pattern.fullmatch(x):
        dash = ", -" if pattern is _NAME else ""
        raise ValueError(f"{what}: {x!r:.40} is not a lower-case name (a-z, 0-9, _{dash}; "
                         "starting with a letter; at most 32)")
    return x


def _items(value, what: str) -> list[str]:
    if isinstance(value, str):
        items = value.replace(",", " ").replace(";", " ").split()
    elif isinstance(value, Sequence):
        items = list(value)
    else:
        raise ValueError(f"{what}: expected a string like 'a-b b-c' or a list, got "
                         f"{type(value).__name__}")
    if len(items) > MAX_OBJECTS:
        raise ValueError(f"{what}: at most {MAX_OBJECTS}, got {len(items)}")
    return items


def parse_roads(value) -> list[tuple[str, str]]:
    """Two-way roads ``"a-b b-c"`` (or ``[["a", "b"], ...]``): (a, b) pairs, each once.
    Location names hold no ``-`` (it joins the two ends of a road)."""
    out: list[tuple[str, str]] = []
    for item in _items(value, "roads"):
        ends = item.split("-") if isinstance(item, str) else item
        if isinstance(ends, str) or not isinstance(ends, Sequence) or len(ends) != 2:
            raise ValueError(f"roads: {item!r:.60} is not a road A-B between two locations")
        a, b = (_name(x, "roads", _LOCATION) for x in ends)
        if a == b:
            raise ValueError(f"roads: {item!r:.60} joins {a} to itself")
        if (a, b) in out or (b, a) in out:
            raise ValueError(f"roads: {a}-{b} appears twice")
        out.append((a, b))
    if not out:
        raise ValueError("roads: expected at least one road A-B")
    return out


def parse_places(value, what: str) -> dict[str, str]:
    """``"truck1@loc1 truck2@loc3"`` (or a mapping name -> place): name -> place."""
    if isinstance(value, Mapping):
        pairs = list(value.items())
    else:
        pairs = []
        for item in _items(value, what):
            if not isinstance(item, str) or item.count("@") != 1:
                raise ValueError(f"{what}: {item!r:.60} is not NAME@PLACE")
            pairs.append(tuple(item.split("@")))
    out: dict[str, str] = {}
    for name, place in pairs:
        name, place = _name(name, what), _name(place, what)
        if name in out:
            raise ValueError(f"{what}: {name} appears twice")
        out[name] = place
    if len(out) > MAX_OBJECTS:
        raise ValueError(f"{what}: at most {MAX_OBJECTS}, got {len(out)}")
    return out


class DeliveryWorld(SymbolicWorld):
    """Implements :class:`icarus.env.Environment`."""

    ARITY = {"*load": 2, "*unload": 2, "*drive": 3}

    def __init__(self, roads="loc1-loc2 loc2-loc3 loc2-loc4", trucks="truck1@loc1",
                 packages="pkg1@loc1 pkg2@loc4", capacity: int = 4,
                 cycle_time: float = CYCLE_TIME):
        self.roads = parse_roads(roads)
        self.locations = sorted({x for r in self.roads for x in r})
        self.truck_at = parse_places(trucks, "trucks")
        self.package_at = parse_places(packages, "packages")
        if not self.truck_at:
            raise ValueError("trucks: expected at least one truck NAME@LOCATION")
        if isinstance(capacity, bool) or not isinstance(capacity, int) or not 1 <= capacity <= 64:
            raise ValueError(f"capacity: expected a whole number 1-64, got {capacity!r:.40}")
        self.capacity = capacity
        names = self.locations + list(self.truck_at) + list(self.package_at)
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"the name {dup[0]!r} is given to two objects")
        for t, loc in self.truck_at.items():
            if loc not in self.locations:
                raise ValueError(f"trucks: {t}@{loc}: no road reaches {loc!r}")
        for p, place in self.package_at.items():
            if place not in self.locations and place not in self.truck_at:
                raise ValueError(f"packages: {p}@{place}: {place!r} is no location or truck")
        for t in self.truck_at:
            if self._load_of(t) > capacity:
                raise ValueError(f"packages: truck {t} carries more than {capacity}")
        super().__init__(cycle_time)
        self._actions = {"*load": self._load, "*unload": self._unload, "*drive": self._drive}

    # -- Environment ----------------------------------------------------------------------

    def percepts(self) -> tuple[Percept, ...]:
        out = [Percept("location", x) for x in self.locations]
        ways = sorted([*self.roads, *((b, a) for a, b in self.roads)])
        out += [Percept("road", f"r-{a}-{b}", (("from", a), ("to", b))) for a, b in ways]
        out += [Percept("truck", t, (("at", self.truck_at[t]),)) for t in sorted(self.truck_at)]
        out += [Percept("package", p, (("at", self.package_at[p]),))
                for p in sorted(self.package_at)]
        return tuple(out)

    def _do(self, name: str, args: tuple) -> str:
        return self._actions[name](*args)

    def report(self) -> dict:
        """Where everything ended, and the actions done (JSON-native)."""
        return {"packages": dict(sorted(self.package_at.items())),
                "trucks": dict(sorted(self.truck_at.items())), "actions": self.moves,
                "actions_done": list(self.actions_done)}

    # -- actions --------------------------------------------------------------------------

    def _load_of(self, truck: str) -> int:
        return sum(1 for place in self.package_at.values() if place == truck)

    def _why_not(self, package, truck) -> str:
        if package not in self.package_at:
            return f"no package named {package!r:.40}"
        if truck not in self.truck_at:
            return f"no truck named {truck!r:.40}"
        return ""

    def _load(self, package, truck) -> str:
        why = self._why_not(package, truck)
        if why:
            return why
        if self.package_at[package] != self.truck_at[truck]:
            return f"package {package} is not where truck {truck} is ({self.truck_at[truck]})"
        if self._load_of(truck) >= self.capacity:
            return f"truck {truck} is full ({self.capacity} packages)"
        self.package_at[package] = truck
        return ""

    def _unload(self, package, truck) -> str:
        why = self._why_not(package, truck)
        if why:
            return why
        if self.package_at[package] != truck:
            return f"package {package} is not in truck {truck}"
        self.package_at[package] = self.truck_at[truck]
        return ""

    def _drive(self, truck, a, b) -> str:
        if truck not in self.truck_at:
            return f"no truck named {truck!r:.40}"
        if self.truck_at[truck] != a:
            return f"truck {truck} is not at {a!r:.40} (it is at {self.truck_at[truck]})"
        if (a, b) not in self.roads and (b, a) not in self.roads:
            return f"no road from {a!r:.40} to {b!r:.40}"
        self.truck_at[truck] = b
        return ""
