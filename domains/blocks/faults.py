"""Faults injected into a world during a run: a pushed block, a slipping grasp, noisy
perception. Seeded and deterministic; every injection is logged.

:class:`FaultyWorld` wraps any :class:`icarus.env.Environment` that also offers
``block_positions()``, ``displace_block(name, x, y)`` and ``drop_held(x, y)`` (the kinematic
world and the MuJoCo world do). The agent sees the wrapper like any world: it is never told
that a fault happened, it only perceives the consequences.

- ``push``: after move ``move`` (the ``move``-th successful ``*release``), or before cycle
  ``at_cycle`` when that is > 0, one block that touches another (a part of what is built;
  ``block`` names it, else a seeded choice) is moved ``offset_min``..``offset_max`` metres in
  a seeded direction, to a spot on the table, in reach and clear of the other blocks.
- ``slip``: the ``*release`` of move ``move`` (and the next ``times - 1`` carries, retries
  included) starts with the held block slipping out of the gripper: it drops to the table
  near where it was picked up and the release fails with the reason "slipped".
- ``noise``: Gaussian noise of ``noise_std`` metres on every perceived block x and y (and z if
  ``noise_z``), drawn afresh each cycle; the world itself is not changed.

Random draws come from ``random.Random`` seeded by a string of the seed, the cycle and the
block, so a draw does not depend on how many draws came before.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from icarus.env import Action, ActionStatus, Percept, Status

KINDS = ("none", "push", "slip", "noise")
SLIP_SPREAD = 0.02  # [m] a slipped block lands within this of where it was picked up
CLEARANCE = 0.002  # [m] a moved block keeps this much clear of the others (x or y)
DRAWS = 64  # tries for a free spot before a push is skipped


@dataclass(frozen=True)
class FaultConfig:
    kind: str = "none"  # none | push | slip | noise
    seed: int = 0
    move: int = 1  # push: after this move; slip: during the carry of this move (1-based)
    at_cycle: int = 0  # push: before this cycle instead (> 0)
    block: str = ""  # push: this block (else a seeded choice among blocks touching another)
    offset_min: float = 0.03  # [m] push distance
    offset_max: float = 0.06  # [m]
    times: int = 1  # slip: this many consecutive carries slip
    noise_std: float = 0.001  # [m] noise: standard deviation on block x, y
    noise_z: bool = False  # noise: on z too

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown fault kind {self.kind!r}; known: {', '.join(KINDS)}")
        if self.move < 1 or self.at_cycle < 0 or self.times < 1:
            raise ValueError("move and times must be >= 1 and at_cycle >= 0, got "
                             f"move={self.move} times={self.times} at_cycle={self.at_cycle}")
        if self.at_cycle == 1:
            raise ValueError("at_cycle must be 0 (off) or >= 2: a push happens between cycles")
        if not 0 <= self.offset_min <= self.offset_max:
            raise ValueError(f"need 0 <= offset_min <= offset_max, got {self.offset_min}, "
                             f"{self.offset_max}")
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0):
            raise ValueError(f"noise_std must be >= 0 m, got {self.noise_std}")


class FaultyWorld:
    """An Environment that passes everything to ``world`` and injects ``config``'s fault."""

    def __init__(self, world, config: FaultConfig):
        self.world = world
        self.config = config
        self.injected: list[dict] = []  # every fault, in order: {"kind", "cycle", ...}
        self._unreported = 0  # injected[_unreported:] not yet taken by take_new()
        self._advances = 0  # the agent's next cycle is _advances + 1
        self._moves = 0  # successful *release actions seen
        self._counted: object = None  # the release already counted
        self._override: ActionStatus | None = None  # a slipped release's status
        self._slips = 0
        self._noise_cycle = -1
        self._noise: dict[str, tuple[float, float, float]] = {}

    # -- Environment ----------------------------------------------------------------------
    def percepts(self) -> tuple[Percept, ...]:
        ps = self.world.percepts()
        if self.config.kind != "noise" or self.config.noise_std == 0:
            return ps
        if self._noise_cycle != self._advances:
            self._noise_cycle = self._advances
            self._noise = {}
        out = []
        for p in ps:
            if p.type != "block":
                out.append(p)
                continue
            d = self._noise.get(p.name)
            if d is None:
                r = self._rng("noise", p.name)
                s = self.config.noise_std
                d = (r.gauss(0, s), r.gauss(0, s), r.gauss(0, s) if self.config.noise_z else 0.0)
                self._noise[p.name] = d
            out.append(Percept(p.type, p.name, tuple(
                (k, round(v + d["xyz".index(k)], 6) + 0.0) if k in ("x", "y", "z") else (k, v)
                for k, v in p.attrs)))
        if not self.injected:
            self._log("noise", std=self.config.noise_std, z=self.config.noise_z)
        return tuple(out)

    def start(self, action: Action) -> None:
        self._override = None
        if self._slip_due(action):
            self._slip(action)
            return
        self.world.start(action)
        self._count_move()

    def status(self) -> ActionStatus:
        return self._override if self._override is not None else self.world.status()

    def advance(self) -> None:
        self.world.advance()
        self._advances += 1
        self._count_move()
        if self.config.kind == "push" and self._push_due():
            self._push()

    @property
    def sim_time(self) -> float:
        return self.world.sim_time

    @property
    def on_tick(self):
        return self.world.on_tick

    @on_tick.setter
    def on_tick(self, fn) -> None:
        self.world.on_tick = fn

    def block_positions(self) -> dict[str, tuple[float, float, float]]:
        return self.world.block_positions()

    def __getattr__(self, name: str):  # state(), data, restore_state(), render(), ...
        return getattr(self.world, name)

    def take_new(self) -> list[dict]:
        """The faults injected since the last call (for the cycle record)."""
        new = self.injected[self._unreported:]
        self._unreported = len(self.injected)
        return new

    # -- the faults -----------------------------------------------------------------------
    def _count_move(self) -> None:
        st = self.world.status()
        if (st.status is Status.SUCCEEDED and st.action is not None
                and st.action.name == "*release" and st is not self._counted):
            self._counted = st
            self._moves += 1

    def _push_due(self) -> bool:
        if self.injected:
            return False
        if self.config.at_cycle > 0:
            return self._advances + 1 == self.config.at_cycle
        idle = self.world.status().status is not Status.ONGOING
        return self._moves >= self.config.move and idle

    def _push(self) -> None:
        pos = self.world.block_positions()
        held = {p.get("status") for p in self.world.percepts() if p.type == "gripper"}
        w = self.layout.block_width
        z0 = self.layout.block_z()
        on_table = {b: p for b, p in pos.items() if b not in held and abs(p[2] - z0) < 0.01}
        if self.config.block:
            candidates = [self.config.block] if self.config.block in on_table else []
        else:
            candidates = [b for b in sorted(on_table) if _touching(b, on_table, w)]
        if not candidates:
            self._log("push", skipped="no block to push (held, not on the table, or "
                      "touching no other block)")
            return
        r = self._rng("push")
        r.shuffle(candidates)
        for block in candidates:  # the first, in seeded order, with a free spot near it
            x0, y0, _ = on_table[block]
            for _ in range(DRAWS):
                angle = r.uniform(0, 2 * math.pi)
                dist = r.uniform(self.config.offset_min, self.config.offset_max)
                x, y = x0 + dist * math.cos(angle), y0 + dist * math.sin(angle)
                if self._free(block, x, y, pos):
                    self.world.displace_block(block, x, y)
                    self._log("push", block=block, **{"from": [_r(x0), _r(y0)]},
                              to=[_r(x), _r(y)], distance=_r(dist), after_move=self._moves)
                    return
        self._log("push", skipped=f"no free spot {self.config.offset_min}-"
                  f"{self.config.offset_max} m from {', '.join(sorted(candidates))}")

    def _slip_due(self, action: Action) -> bool:
        return (self.config.kind == "slip" and action.name == "*release"
                and self._moves + 1 >= self.config.move and self._slips < self.config.times)

    def _slip(self, action: Action) -> None:
        block = str(action.args[0]) if action.args else ""
        pos = self.world.block_positions()
        held = {p.get("status") for p in self.world.percepts() if p.type == "gripper"}
        if block not in held or block not in pos:
            self.world.start(action)  # nothing held to slip: the world reports it
            return
        self._slips += 1
        r = self._rng("slip", str(self._slips))
        x0, y0, _ = pos[block]
        x, y = x0, y0  # fallback: straight down, where it was picked up (that spot is free)
        for _ in range(DRAWS):
            angle, dist = r.uniform(0, 2 * math.pi), r.uniform(0, SLIP_SPREAD)
            cx, cy = x0 + dist * math.cos(angle), y0 + dist * math.sin(angle)
            if self._free(block, cx, cy, pos):
                x, y = cx, cy
                break
        landed = self.world.drop_held(x, y)
        reason = f"{action.name}: {block} slipped from the gripper during the carry"
        self._override = ActionStatus(action, Status.FAILED, reason)
        where = {"to": [_r(v) for v in landed]} if landed else {}  # physics: lands later
        self._log("slip", block=block, move=self._moves + 1,
                  **{"from": [_r(v) for v in pos[block]]}, **where)

    def _free(self, block: str, x: float, y: float, pos: dict) -> bool:
        """(x, y) is on the table, in reach, and clear of every other block."""
        lay = self.layout
        t, rc, h = lay.table, lay.reach, lay.block_width / 2
        if not (max(t.xmin + h, rc.xmin) <= x <= min(t.xmax - h, rc.xmax)
                and max(t.ymin + h, rc.ymin) <= y <= min(t.ymax - h, rc.ymax)):
            return False
        gap = lay.block_width + CLEARANCE
        return all(abs(ox - x) >= gap or abs(oy - y) >= gap
                   for b, (ox, oy, _) in pos.items() if b != block)

    def _rng(self, *key: str) -> random.Random:
        return random.Random(f"{self.config.seed}:{self._advances}:" + ":".join(key))

    def _log(self, kind: str, **info) -> None:
        self.injected.append({"kind": kind, "cycle": self._advances + 1,
                              "sim_time": round(float(self.world.sim_time), 6), **info})


def _touching(block: str, pos: dict, w: float, tol: float = 0.005) -> bool:
    x, y, _ = pos[block]
    for b, (ox, oy, _) in pos.items():
        if b == block:
            continue
        dx, dy = abs(ox - x), abs(oy - y)
        if (abs(dx - w) <= tol and dy <= tol) or (abs(dy - w) <= tol and dx <= tol):
            return True
    return False


def _r(v: float) -> float:
    return round(float(v), 4) + 0.0
