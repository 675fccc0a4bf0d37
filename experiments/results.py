"""A run's deterministic results (``outcome``: also stored in run.mcap's ``icarus.result``),
the atomic JSON writer of ``summary.json`` and ``run.mcap`` as a run writes it."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .recorder import McapRecorder
from .rundir import RunIOError, writing
from .spec import RunSpec, canonical_json, mujoco_config


def final_state_hash(world) -> str:
    """sha256 of the sorted block positions rounded to 1e-4 m; for a world without blocks
    (another domain's), of its final percepts."""
    if not hasattr(world, "block_positions"):
        return hashlib.sha256(canonical_json([p.to_json() for p in world.percepts()])
                              .encode()).hexdigest()
    pos = world.block_positions()
    rows = [[name, *(f"{round(float(v), 4) + 0.0:.4f}" for v in pos[name])] for name in sorted(pos)]
    return hashlib.sha256(canonical_json(rows).encode()).hexdigest()


def outcome(spec: RunSpec, agent, world, cycles: int, complete: bool, reason: str | None) -> dict:
    """Deterministic results (also stored in run.mcap's ``icarus.result``)."""
    c = spec.config
    return {
        "run_id": spec.run_id,
        "config_hash": spec.config_hash,
        "layout": spec.layout_label,
        "solver": spec.solver_label,
        "sim": str(c["sim"]["kind"]),
        "goal": str(c["goal"]),
        "seed": int(c["seed"]),
        "success": bool(getattr(agent, "success", False)) if agent is not None else False,
        "moves": int(getattr(agent, "moves", 0)) if agent is not None else 0,
        "cycles": cycles,
        "problem_solving_cycles": int(getattr(agent, "problem_solving_cycles", 0))
        if agent is not None
        else 0,
        "learned_skill_count": len(getattr(agent, "learned_skills", ()) or ())
        if agent is not None
        else 0,
        "sim_time": float(world.sim_time) if world is not None else 0.0,
        "final_state_hash": final_state_hash(world) if world is not None else None,
        "complete": complete,
        "failure_reason": reason,
        **end_fields(agent, complete, reason),
        "faults": str((c.get("faults") or {}).get("kind", "none")),
        "faults_injected": list(getattr(world, "injected", ())),
        # another domain's world reports its outcome (the answer written, where things are)
        **({"domain": c["domain"]["name"], "world": world_report(world)}
           if "domain" in c else {}),
    }


def world_report(world) -> dict | None:
    """A domain world's ``report()``, or else its final percepts (JSON-native)."""
    if world is None:
        return None
    if hasattr(world, "report"):
        return world.report()
    return {"percepts": [p.to_sexpr() for p in world.percepts()]}


def end_fields(agent, complete: bool, reason: str | None) -> dict:
    """``end`` (success | failure | limit) and ``end_cause`` (an
    :class:`icarus.events.EndCause`, set by the agent where the run ended)."""
    cause = getattr(agent, "end_cause", None)
    if not complete or cause is None:
        return {"end": "failure", "end_cause": "incomplete"}
    return {"end": cause.end, "end_cause": cause.value}


def write_json(path: Path, data: dict) -> None:
    """Write ``path`` atomically (a failed write leaves the old file, and no temporary)."""
    tmp = path.with_suffix(".json.tmp")
    try:
        tmp.write_text(json.dumps(data, sort_keys=True, indent=2) + "\n")
        os.replace(tmp, path)
    except OSError:
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        raise


class McapFile:
    """run.mcap while a run writes it: an ``OSError`` of any write is a :class:`RunIOError`
    naming the file, after which nothing more is written to it."""

    def __init__(self, path: Path, spec: RunSpec, blocks: list[dict], world,
                 initial_state: Callable[[Any], tuple], live: Any = None) -> None:
        """Open ``path``; in a MuJoCo world record ``initial_state(world)`` and every tick.
        ``live`` (a :class:`experiments.live.LiveView`) sees every message written."""
        self.path, self.failed = path, False
        with writing(path):
            self.stream = open(path, "wb")  # noqa: SIM115 - closed by close()
        is_mujoco = spec.config["sim"]["kind"] == "mujoco"
        self.live = live
        try:
            robot = _robot_scene(world, blocks, spec) if is_mujoco else None
            if live is not None:
                live.begin(spec.run_id, is_mujoco, [b["name"] for b in blocks],
                           spec.config["sim"])
            tap = live.message if live is not None else None
            self.recorder = self._do(McapRecorder, self.stream, spec, blocks, is_mujoco, robot,
                                     tap)
            if is_mujoco:
                self._do(self.recorder.initial_state, world.sim_time, *initial_state(world))
        except BaseException:  # an I/O error, a robot description missing
            self._close_stream()
            raise
        if is_mujoco:
            world.on_tick = self.tick

    def _do(self, fn, *args):
        if self.failed:
            raise RunIOError(self.path, OSError("an earlier write failed"))
        try:
            with writing(self.path):
                return fn(*args)
        except RunIOError:
            self.failed = True
            raise

    def tick(self, sim_time: float, state: Any, ctrl: Any) -> None:
        self._do(self.recorder.tick, sim_time, state, ctrl)

    def cycle(self, rec: dict) -> None:
        self._do(self.recorder.cycle, rec)

    def close(self, result: dict) -> RunIOError | None:
        """Finish the file (its summary section and ``icarus.result``) and close it; the
        I/O error if that fails."""
        try:
            if not self.failed:
                self._do(self.recorder.close, result)
            if self.live is not None:
                self.live.end()
        except RunIOError as exc:
            self._close_stream()
            return exc
        return self._close_stream()

    def _close_stream(self) -> RunIOError | None:
        try:
            with writing(self.path):
                self.stream.close()  # a failed flush still closes the file
        except RunIOError as exc:
            return None if self.failed else exc
        return None


def _robot_scene(world, blocks: list[dict], spec: RunSpec):
    """The robot and blocks of a MuJoCo world for the Foxglove channels of run.mcap (the
    scene's joints from the run's ``sim`` config, as the viewers read them back)."""
    # deferred: example-robot-data meshes, only for MuJoCo runs
    from .foxglove_robot import RobotScene

    t = world.layout.table
    table = {k: float(getattr(t, k)) for k in ("xmin", "xmax", "ymin", "ymax", "height")}
    return RobotScene.talos([b["name"] for b in blocks], table, world.layout.block_width,
                            mujoco_config(spec.config["sim"]))
