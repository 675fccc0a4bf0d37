"""Shared helpers for the core tests: knowledge, layouts and kinematic episodes."""

from __future__ import annotations

from pathlib import Path

import yaml

from domains.blocks import DOMAIN as BLOCKS
from domains.blocks import knowledge_paths
from domains.blocks.layout import from_mapping
from domains.blocks.world import KinematicWorld
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.env import ActionStatus, Status
from icarus.knowledge import load_knowledge, parse_goal
from icarus.runner import run_episode

ROOT = Path(__file__).resolve().parents[1]
KDIR = ROOT / "conf" / "knowledge"
DEFAULT = knowledge_paths()
PRIMITIVE = [KDIR / "blocks.lisp", KDIR / "letters.lisp"]
T_GOAL = "(letter-t ?b1 ?b2 ?b3 ?b4 ?b5 ?b6 ?b7)"
LETTERS = {"t": 7, "i": 5, "l": 7, "f": 8, "e": 11, "h": 11, "u": 11}

_cache: dict = {}


def knowledge(files=None, extra=()):
    key = tuple(map(str, files or DEFAULT)) + tuple(map(str, extra))
    if key not in _cache:
        _cache[key] = load_knowledge(list(key))
    return _cache[key]


def layout(spec, seed: int = 0):
    if isinstance(spec, str):
        data = yaml.safe_load((ROOT / "conf" / "layout" / f"{spec}.yaml").read_text())
    else:
        data = dict(spec)
    gen = data.get("generator")
    if gen and isinstance(gen.get("seed"), str):
        data["generator"] = {**gen, "seed": seed}
    return from_mapping(data, data.get("name", "layout"))


def blocks(*xy, name="custom"):
    return layout({"name": name, "blocks": [
        {"name": f"b{i + 1}", "x": x, "y": y} for i, (x, y) in enumerate(xy)]})


def letter_goal(letter: str, n: int | None = None) -> str:
    n = n or LETTERS[letter]
    return f"(letter-{letter} " + " ".join(f"?x{i}" for i in range(1, n + 1)) + ")"


def episode(lay, goal=T_GOAL, variant="extended", grounding="none", seed=0, files=None,
            extra=(), max_cycles=400, learning=True):
    """Run a kinematic episode; returns (agent, records, world)."""
    k = knowledge(files, extra)
    agent = Agent(k, parse_goal(goal), AgentConfig(SolverConfig(variant, grounding, seed),
                                                   learning=learning), BLOCKS)
    world = KinematicWorld(lay)
    recs = list(run_episode(agent, world, max_cycles))
    return agent, recs, world


def events(recs, kind=None):
    out = [e.to_json() for r in recs for e in r.events]  # as recorded
    return [e for e in out if kind is None or e["kind"] == kind]


def failed_actions(recs):
    return [r for r in recs if r.action_status.status == "failed"] + events(
        recs, "action-failed")


class StepWorld:
    """The bookkeeping of a small test world: the last action's status, one time step per
    :meth:`advance`. Subclasses set ``self._status`` in ``start``."""

    _status = ActionStatus(None, Status.IDLE)
    _t = 0

    def status(self):
        return self._status

    def advance(self):
        self._t += 1

    @property
    def sim_time(self):
        return float(self._t)
