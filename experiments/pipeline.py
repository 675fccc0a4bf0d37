"""One run: spec -> world + agent -> episode -> recorders -> summary.

``run(cfg)`` is the whole experiment as a plain function (``run.py`` is a thin Hydra shell
around it). ``execute(spec, out_dir)`` runs from a :class:`RunSpec` alone, which is what
``replay.py --verify`` uses to re-execute a recording.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from icarus.errors import IcarusError
from icarus.layout import Layout, check_goal_blocks, from_mapping

from . import spec as spec_mod
from .spec import RunSpec, canonical_json, make_spec

SUMMARY = "summary.json"
MCAP = "run.mcap"
RRD = "run.rrd"
LEARNED = "learned_skills.lisp"


class RunError(IcarusError):
    """A run could not be set up (bad layout, knowledge or goal); the message names where."""


@dataclass(frozen=True, slots=True)
class Episode:
    """What the episode loop hands back besides the recorded stream."""

    agent: Any
    world: Any


def run(
    cfg: Any,
    out_dir: str | Path | None = None,
    search_dirs: tuple[str, ...] = (),
    layout_file: str = "",
) -> dict:
    """Compose-level entry: build the spec, skip if already complete, execute, summarise.

    ``out_dir`` defaults to ``<output_root>/<run-id>``; ``layout_file`` only names the
    layout's file in error messages. Returns the summary dict.
    """
    spec = make_spec(cfg, search_dirs, layout_file=layout_file)
    root = Path(str(cfg.get("output_root", "recordings")))
    out = Path(out_dir) if out_dir is not None else root / spec.run_id
    done = None if cfg.get("force", False) else completed_summary(out, spec.config_hash)
    if done is not None:
        done = dict(done, skipped=True)
        return done
    return execute(spec, out)


def completed_summary(out: Path, config_hash: str) -> dict | None:
    """The summary in ``out`` if it is complete and for the same config hash."""
    try:
        s = json.loads((out / SUMMARY).read_text())
    except (OSError, ValueError):
        return None
    if s.get("complete") and s.get("config_hash") == config_hash:
        return s
    return None


# -- building the parts ----------------------------------------------------------------------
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


def layout_blocks(layout: Layout) -> list[dict]:
    return [{"name": b.name, "x": b.x, "y": b.y} for b in layout.blocks]


def load_knowledge_files(spec: RunSpec):
    """Load the spec's knowledge from its recorded paths, or from its recorded texts when a
    file changed or is missing (replay on another checkout)."""
    from icarus.knowledge import load_knowledge

    paths = []
    tmp = None
    for k in spec.knowledge:
        p = Path(k.path)
        if p.is_file() and hashlib.sha256(p.read_bytes()).hexdigest() == k.sha256:
            paths.append(str(p))
            continue
        if tmp is None:
            tmp = tempfile.mkdtemp(prefix="icarus-knowledge-")
        q = Path(tmp) / Path(k.name).name
        q.write_text(k.text, encoding="utf-8")
        paths.append(str(q))
    return load_knowledge(paths)


def build_agent(spec: RunSpec):
    from icarus.agent import Agent, AgentConfig, SolverConfig
    from icarus.knowledge import parse_goal

    c = spec.config
    if int(c["max_cycles"]) < 1:
        raise RunError(f"max_cycles must be at least 1, got {c['max_cycles']}")
    if not 0 < float(c["tolerance"]) < 0.025:
        raise RunError(f"tolerance must be in (0, 0.025) m (under half a block), got {c['tolerance']}")
    knowledge = load_knowledge_files(spec)
    try:
        goal = parse_goal(str(c["goal"]), source="<config goal>")
    except IcarusError as exc:
        raise RunError(f"goal {c['goal']!r}: {exc}") from None
    check_goal(goal, knowledge, str(c["goal"]))
    s = c["solver"]
    try:
        solver = SolverConfig(
            variant=str(s["variant"]),
            grounding=str(s["grounding"]),
            seed=int(c["seed"]),
            depth_limit=int(s["depth_limit"]),
        )
    except ValueError as exc:
        raise RunError(f"solver: {exc}") from None
    config = AgentConfig(
        solver=solver, tolerance=float(c["tolerance"]), learning=bool(c["learning"])
    )
    return Agent(knowledge, goal, config)


def check_goal(goal, knowledge, text: str) -> None:
    """The goal must name a concept of the knowledge, with its number of arguments."""
    heads = {c.head.pred: c for c in knowledge.concepts}
    c = heads.get(goal.pred)
    if c is None:
        raise RunError(
            f"goal {text!r}: unknown concept {goal.pred!r}; expected one of the concepts "
            f"defined in the knowledge files: {', '.join(sorted(heads))}"
        )
    if c.head.arity != goal.arity:
        where = f" (defined at {c.pos})" if c.pos else ""
        raise RunError(
            f"goal {text!r}: concept {goal.pred!r} takes {c.head.arity} argument(s), "
            f"got {goal.arity}{where}"
        )


def mujoco_config(spec: RunSpec):
    return spec_mod.mujoco_config(spec.config["sim"])


def build_world(spec: RunSpec, layout: Layout):
    faults = fault_config(spec)
    names = [b.name for b in layout.blocks]
    if faults.kind == "push" and faults.block and faults.block not in names:
        raise RunError(f"faults.block: no block named {faults.block!r} in layout "
                       f"{spec.layout_label!r}; expected one of {', '.join(names)}")
    world = build_plain_world(spec, layout)
    if faults.kind == "none":
        return world
    from icarus.faults import FaultyWorld

    return FaultyWorld(world, faults)


def fault_config(spec: RunSpec):
    """The ``faults`` group as an :class:`icarus.faults.FaultConfig` (seed: the run's if unset)."""
    from icarus.faults import FaultConfig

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
    from icarus.execute import check_actions

    kind = spec.config["sim"]["kind"]
    try:
        if kind == "kinematic":
            from icarus.blocksworld import KinematicWorld as world
        elif kind == "mujoco":
            from robot.world import MujocoWorld as world
        else:
            return
    except ImportError:
        return
    check_actions(knowledge, world.action_names(), f"sim={kind}")


def build_plain_world(spec: RunSpec, layout: Layout):
    kind = spec.config["sim"]["kind"]
    if kind == "kinematic":
        from icarus.blocksworld import KinematicWorld

        return KinematicWorld(layout)
    if kind == "mujoco":
        try:
            from robot.world import MujocoWorld
        except ImportError as exc:
            raise RunError(f"sim=mujoco needs robot.world (not importable: {exc})") from None
        return MujocoWorld(layout, mujoco_config(spec))
    raise RunError(f"sim: unknown kind {kind!r}; known: kinematic, mujoco")


def episode(agent, world, max_cycles: int) -> Iterator[dict]:
    from icarus.runner import run_episode

    take = getattr(world, "take_new", None)  # icarus.faults.FaultyWorld
    for rec in run_episode(agent, world, max_cycles):
        out = rec.to_json()
        if take is not None:  # faults injected before this cycle perceived, as events
            out["events"] = [{**f, "kind": "fault", "fault": f["kind"]} for f in take()] + out["events"]
        yield out


# -- results ---------------------------------------------------------------------------------
def final_state_hash(world) -> str:
    """sha256 of the sorted block positions rounded to 1e-4 m."""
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
    }


def end_fields(agent, complete: bool, reason: str | None) -> dict:
    """``end`` (success | failure | limit) and ``end_cause`` (see icarus.agent.end_of)."""
    from icarus.agent import end_of

    if not complete or agent is None:
        return {"end": "failure", "end_cause": "incomplete"}
    end, cause = end_of(bool(agent.success), reason or "")
    return {"end": end, "end_cause": cause}


def write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, sort_keys=True, indent=2) + "\n")
    os.replace(tmp, path)


# -- the run ---------------------------------------------------------------------------------
def execute(
    spec: RunSpec,
    out: str | Path,
    on_cycle: Callable[[dict], None] | None = None,
    record: bool | None = None,
    rrd: bool | None = None,
) -> dict:
    """Run the spec, recording into ``out``; returns the summary (also ``out/summary.json``).

    Setup errors (layout, knowledge, goal) raise before anything is written. Errors and
    interrupts during the episode write ``summary.json`` with ``complete: false`` and the
    error, close ``run.mcap`` cleanly, then re-raise.
    """
    from .recorder import McapRecorder

    out = Path(out)
    t0 = time.perf_counter()
    layout = build_layout(spec)
    agent = build_agent(spec)
    check_goal_blocks(layout, agent.goal, agent.knowledge.concepts, layout_source(spec),
                      str(spec.config["goal"]))
    rec_cfg = spec.config["recording"]
    want_mcap = bool(rec_cfg["mcap"]) if record is None else record
    check_world_actions(spec, agent.knowledge)
    world = build_world(spec, layout)
    t_setup = time.perf_counter() - t0

    out.mkdir(parents=True, exist_ok=True)
    # Until the run ends, summary.json says it is incomplete: a killed process (SIGKILL, power
    # loss) leaves this behind, and a sweep rerun redoes the job.
    provisional = outcome(spec, None, None, 0, False, "run did not finish (killed, or still "
                          "running); run.mcap holds what was recorded up to the cut")
    write_json(out / SUMMARY, dict(provisional, config=spec.config))
    is_mujoco = spec.config["sim"]["kind"] == "mujoco"
    stream = open(out / MCAP, "wb") if want_mcap else None  # noqa: SIM115 - closed below
    recorder = McapRecorder(stream, spec, layout_blocks(layout), is_mujoco) if stream else None
    if recorder is not None and is_mujoco:
        recorder.initial_state(world.sim_time, *initial_state(world))
        world.on_tick = recorder.tick
    cycles = 0
    complete, reason, error = False, None, None
    t1 = time.perf_counter()
    restore_sigterm = _sigterm_as_interrupt()
    try:
        for rec in episode(agent, world, int(spec.config["max_cycles"])):
            cycles += 1
            if recorder is not None:
                recorder.cycle(rec)
            if on_cycle is not None:
                on_cycle(rec)
        complete = True
        reason = (agent.failure_reason or None) if not agent.success else None
        if not agent.done:
            reason = f"max_cycles ({spec.config['max_cycles']}) reached"
    except BaseException as exc:  # KeyboardInterrupt too: record, then re-raise
        error = exc
        reason = f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__
    finally:
        restore_sigterm()
    t_episode = time.perf_counter() - t1
    result = outcome(spec, agent, world, cycles, complete, reason)
    if recorder is not None:
        recorder.close(result)
        stream.close()
    try:
        (out / LEARNED).write_text(agent.learned_skills_text() or "")
    except Exception:  # noqa: BLE001 - never lose the summary for the learned-skills file
        pass
    t_rrd = 0.0
    want_rrd = bool(rec_cfg["rrd"]) if rrd is None else rrd
    if error is None and want_mcap and want_rrd:
        from .rrd import mcap_to_rrd

        t2 = time.perf_counter()
        mcap_to_rrd(out / MCAP, out / RRD)
        t_rrd = time.perf_counter() - t2
    summary = dict(result)
    summary["wall_clock"] = {
        "setup_s": round(t_setup, 4),
        "episode_s": round(t_episode, 4),
        "rrd_s": round(t_rrd, 4),
        "total_s": round(time.perf_counter() - t0, 4),
    }
    summary["files"] = sorted(p.name for p in out.iterdir() if p.is_file() and p.name != SUMMARY)
    summary["config"] = spec.config
    write_json(out / SUMMARY, summary)
    if error is not None:
        try:
            error.summary_written = True  # type: ignore[attr-defined]
        except AttributeError:
            pass
        raise error
    return summary


class Terminated(KeyboardInterrupt):
    """SIGTERM during an episode (``kill``, a scheduler's time limit)."""


def _sigterm_as_interrupt() -> Callable[[], None]:
    """While an episode runs, SIGTERM raises :class:`Terminated` so the run is recorded as
    incomplete and run.mcap is closed cleanly. Only when SIGTERM has its default action (a
    launcher such as submitit that installs its own handler keeps it). Returns the undo."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return lambda: None
    if signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL:
        return lambda: None

    def handler(signum, frame):
        raise Terminated("SIGTERM")

    signal.signal(signal.SIGTERM, handler)
    return lambda: signal.signal(signal.SIGTERM, signal.SIG_DFL)


def initial_state(world) -> tuple[list[float], list[float]]:
    """The MuJoCo world's integration state and controls before the first tick."""
    return [float(v) for v in world.state()], [float(v) for v in world.data.ctrl]
