"""Grasp benchmark: seeded pick-and-place trials in MuJoCo (``experiments/benchmark.py grasp``).

``grasp`` is ``sim.grasp`` (friction, the default, or weld; friction needs robot collisions).
A trial: on a seeded random layout (domains.blocks.layout.random_layout), a random block is
grasped and released at a random free spot in reach (no other block within 1.5 widths), the
robot's collision hulls touching table and blocks (``collisions``, the default) or not.
Measured per trial: success of both actions, a slip (the block leaving the hand during the
carry: held() turning empty before the release), the placement error [m] (x, y) of the
released block, the largest displacement [m] of any other block, wall time [s], contacts per
physics step (mean) and contacts between the table and the robot's non-hand links.
``trials_per_layout`` trials share one world.
"""

from __future__ import annotations

import math
import random
import statistics
import time

from domains.blocks.layout import Layout, Table, random_layout
from icarus.env import Action, Status
from robot.benchmark import run_action
from robot.clearance import table_contacts
from robot.scene import SceneConfig
from robot.world import MujocoConfig, MujocoWorld

FREE = 1.5  # [block widths] least distance from a target spot to any other block


def _spot(rng: random.Random, world: MujocoWorld, block: str) -> tuple[float, float] | None:
    lay = world.layout
    r, w = lay.reach, lay.block_width
    pos = world.block_positions()
    for _ in range(200):
        x = round(rng.uniform(r.xmin + w, r.xmax - w), 3)
        y = round(rng.uniform(r.ymin + w, r.ymax - w), 3)
        if all(math.hypot(p[0] - x, p[1] - y) >= FREE * w for b, p in pos.items() if b != block):
            return x, y
    return None


def _trial(world: MujocoWorld, rng: random.Random) -> dict | None:
    block = rng.choice(sorted(world.robot.blocks))
    spot = _spot(rng, world, block)
    if spot is None:
        return None
    before = world.block_positions()
    lay = world.layout
    t0 = time.perf_counter()
    grasp = run_action(world, Action("*grasp", (block, lay.grippers[0], "cube")))
    ok = grasp.status is Status.SUCCEEDED
    lost: list[str] = []  # the release's phase when the block first left the hand
    if ok:
        world.start(Action("*release", (block, spot[0], spot[1], lay.block_z(), "table")))
        hook = world.on_tick

        def watch(t, s, c):
            hook(t, s, c)
            if not lost and world.robot.held() is None:
                lost.append(getattr(getattr(world._controller, "current", None), "name", ""))
        world.on_tick = watch
        while world.status().status is Status.ONGOING:
            world.advance()
        world.on_tick = hook
        ok = world.status().status is Status.SUCCEEDED
    # the weld goes in the release's last tick (its phase then is "release", or "" as the
    # chain moves on): any other phase is a slip during the carry
    slipped = bool(lost) and lost[0] not in ("release", "")
    wall = time.perf_counter() - t0
    after = world.block_positions()
    err = math.hypot(after[block][0] - spot[0], after[block][1] - spot[1])
    moved = max((math.dist(after[b][:2], before[b][:2]) for b in before if b != block),
                default=0.0)
    return {"block": block, "target": spot, "success": ok, "slip": slipped,
            "error_m": err, "neighbour_m": moved, "wall_s": wall,
            "reason": "" if ok else (world.status().reason or grasp.reason)}


def _counter(world: MujocoWorld, ncon: list[int], hits: list[int], collisions: bool):
    """An on_tick hook: contacts per tick into ``ncon``, a tick with a table–robot contact
    away from the hand (robot.clearance) into ``hits``."""
    m, d = world.model, world.data

    def tick(t, s, c):
        ncon.append(int(d.ncon))
        if collisions and table_contacts(m, d):
            hits.append(world.ticks)
    return tick


def bench(trials: int = 200, seed: int = 0, collisions: bool = True,
          grasp: str = MujocoConfig.grasp,
          trials_per_layout: int = 10) -> dict:
    """``trials`` seeded pick-and-place trials; a dict of the figures and every trial."""
    rng = random.Random(seed)
    rows: list[dict] = []
    ncon: list[int] = []
    hits: list[int] = []
    cfg = MujocoConfig(scene=SceneConfig(collisions=collisions), grasp=grasp)
    collisions = cfg.scene.collisions  # (on with the friction grasp: MujocoConfig)
    layout_seed = seed
    while len(rows) < trials:
        specs = random_layout(Table(), 0.05, count=7, seed=layout_seed)
        world = MujocoWorld(Layout(f"random{layout_seed}", tuple(specs)), cfg)
        layout_seed += 1
        world.on_tick = _counter(world, ncon, hits, collisions)
        for _ in range(trials_per_layout):
            if len(rows) >= trials:
                break
            row = _trial(world, rng)
            if row is not None:
                rows.append(row)
            if row is not None and not row["success"]:
                break  # the world's state after a failure is not a fair start for the next
    errs = sorted(r["error_m"] for r in rows if r["success"])
    return {
        "trials": len(rows), "collisions": collisions, "grasp": grasp,
        "success_rate": sum(r["success"] for r in rows) / len(rows),
        "slips": sum(r["slip"] for r in rows),
        "error_median_mm": 1e3 * statistics.median(errs) if errs else None,
        "error_p95_mm": 1e3 * errs[min(len(errs) - 1, math.ceil(0.95 * len(errs)) - 1)]
        if errs else None,
        "neighbour_max_mm": 1e3 * max(r["neighbour_m"] for r in rows),
        "wall_s_per_trial": statistics.mean(r["wall_s"] for r in rows),
        "contacts_per_tick": statistics.mean(ncon) if ncon else 0.0,
        "base_table_contact_ticks": len(hits),
        "failures": [r for r in rows if not r["success"]][:20],
    }


def section(quick: bool, repeats: int) -> dict:
    """The benchmark runner's ``grasp`` section: the default config (the friction grasp,
    robot collisions on), the weld, and the weld without robot collisions."""
    if quick:  # one trial of the default (tests/test_robot_contact.py runs friction trials)
        return {"friction": bench(1)}
    return {"friction": bench(200), "weld": bench(200, grasp="weld"),
            "weld_no_collisions": bench(200, collisions=False, grasp="weld")}


grasp = section  # the section's entry point under its registered name


def grasp_rows(d: dict) -> list[tuple[str, str, str]]:
    """One row per grasp setup: success, slips, placement error, neighbours, contacts."""
    def mm(v):
        return "n/a" if v is None else f"{v:.2f} mm"
    return [(f"grasp: {name}", f"{r['trials']} seeded pick-and-place trials",
             f"success {100 * r['success_rate']:.1f} %, {r['slips']} slips, placement error "
             f"median {mm(r['error_median_mm'])} / p95 {mm(r['error_p95_mm'])}, neighbours "
             f"moved up to {r['neighbour_max_mm']:.1f} mm, {r['contacts_per_tick']:.1f} "
             f"contacts per tick, {r['wall_s_per_trial']:.2f} s per trial")
            for name, r in _setups(d)]


def grasp_figures(d: dict) -> dict[str, float]:
    return {f"grasp {name} success rate": r["success_rate"] for name, r in _setups(d)}


def _setups(d: dict):
    """The (name, figures) of each grasp setup; the runner's own keys (time, memory) left out."""
    return [(k, v) for k, v in d.items() if isinstance(v, dict) and "success_rate" in v]
