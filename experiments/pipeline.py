"""One run: spec -> world + agent -> episode -> recorders -> summary.

``run(cfg)`` is the whole experiment as a plain function (``run.py`` is a thin Hydra shell
around it). ``execute(spec, out_dir)`` runs from a :class:`RunSpec` alone, which is what
``replay.py --verify`` uses to re-execute a recording.
"""

from __future__ import annotations

import hashlib
import signal
import tempfile
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from domains.blocks import DOMAIN as BLOCKS
from domains.blocks.events import Fault
from domains.blocks.layout import Layout, check_goal_blocks
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.errors import IcarusError, LocatedError
from icarus.knowledge import load_knowledge, parse_goal, parse_goals
from icarus.runner import run_episode
from icarus.textfile import read_text_file

from . import domain_registry, rundir
from .results import (  # noqa: F401 - final_state_hash, write_json re-exported
    McapFile,
    end_fields,
    final_state_hash,
    outcome,
    write_json,
)
from .rundir import LEARNED, MCAP, RRD, SUMMARY, RunIOError, writing
from .spec import RunSpec, make_spec
from .worlds import (  # noqa: F401 - re-exported: pipeline.build_world, ...
    RunError,
    build_layout,
    build_plain_world,
    build_world,
    check_world_actions,
    fault_config,
    layout_source,
    mujoco_config,
)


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
    on_cycle: Callable[[dict], None] | None = None,
    live: Any = None,
) -> dict:
    """Compose-level entry: build the spec, skip if already complete, execute, summarise.

    ``out_dir`` defaults to ``<output_root>/<run-id>`` (the run id checked to be a safe name
    that stays inside ``output_root``); ``layout_file`` only names the layout's file in error
    messages; ``on_cycle`` sees each cycle record (as :func:`execute`); ``live`` (a
    :class:`experiments.live.LiveView`) each message written to run.mcap. Returns the summary.
    """
    spec = make_spec(cfg, search_dirs, layout_file=layout_file)
    root = Path(str(cfg.get("output_root", "recordings")))
    out = Path(out_dir) if out_dir is not None else rundir.run_folder(root, spec.run_id)
    force = bool(cfg.get("force", False))
    done = None if force else completed_summary(out, spec.config_hash)
    if done is not None:
        return dict(done, skipped=True)
    return execute(spec, out, on_cycle=on_cycle, force=force, live=live)


def completed_summary(out: Path, config_hash: str) -> dict | None:
    """The summary in ``out`` if it is complete, for the same config hash, no run holds the
    folder and its files are intact (sizes and run.mcap's sha256 as recorded)."""
    s = rundir.read_summary(out)
    if s is None or not s.get("complete") or s.get("config_hash") != config_hash:
        return None
    if rundir.is_locked(out) or not rundir.intact(out, s):
        return None
    return s


# -- building the parts ----------------------------------------------------------------------
def layout_blocks(layout: Layout | None) -> list[dict]:
    """The layout's blocks as recorded ([] for a domain run, which has no layout)."""
    return [{"name": b.name, "x": b.x, "y": b.y} for b in layout.blocks] if layout else []


def _same_text(path: Path, sha256: str) -> bool:
    """Whether ``path`` is a readable knowledge file (bounded read) with this text hash."""
    try:
        text = read_text_file(path, "knowledge file")
    except LocatedError:
        return False
    return hashlib.sha256(text.encode()).hexdigest() == sha256


# Parsed knowledge by (path, sha256 of its text) of every file: a sweep's jobs in one process
# (a launcher's worker) parse the same files once; an edited file has another hash. Knowledge
# is frozen, so the jobs can share it.
_KNOWLEDGE_CACHE: OrderedDict[tuple[tuple[str, str], ...], Any] = OrderedDict()
KNOWLEDGE_CACHE_SIZE = 8  # entries (knowledge sets) kept, least recently used dropped


def load_knowledge_files(spec: RunSpec):
    """Load the spec's knowledge from its recorded paths, or from its recorded texts when a
    file changed or is missing (replay on another checkout). Files on disk whose text has
    the recorded hash are parsed once per process (:data:`_KNOWLEDGE_CACHE`)."""
    paths = []
    tmp = None
    for k in spec.knowledge:
        p = Path(k.path)
        if _same_text(p, k.sha256):
            paths.append(str(p))
            continue
        if tmp is None:
            tmp = tempfile.mkdtemp(prefix="icarus-knowledge-")
        q = Path(tmp) / Path(k.name).name
        q.write_text(k.text, encoding="utf-8")
        paths.append(str(q))
    if tmp is not None:
        return load_knowledge(paths)
    key = tuple((p, k.sha256) for p, k in zip(paths, spec.knowledge, strict=True))
    if key in _KNOWLEDGE_CACHE:
        _KNOWLEDGE_CACHE.move_to_end(key)
        return _KNOWLEDGE_CACHE[key]
    knowledge = load_knowledge(paths)
    # kept only if no file changed while it was parsed (the key names what was checked)
    if all(_same_text(Path(p), sha) for p, sha in key):
        _KNOWLEDGE_CACHE[key] = knowledge
        while len(_KNOWLEDGE_CACHE) > KNOWLEDGE_CACHE_SIZE:
            _KNOWLEDGE_CACHE.popitem(last=False)
    return knowledge


def build_agent(spec: RunSpec):
    c = spec.config
    if int(c["max_cycles"]) < 1:
        raise RunError(f"max_cycles must be at least 1, got {c['max_cycles']}")
    domain_run = "domain" in c
    if not domain_run and not 0 < float(c["tolerance"]) < 0.025:
        raise RunError(f"tolerance must be in (0, 0.025) m (under half a block), got {c['tolerance']}")
    knowledge = load_knowledge_files(spec)
    try:  # a domain run's goal may be a conjunction, with negations (create-problems form)
        goal = parse_goals(str(c["goal"]), source="<config goal>") if domain_run else \
            parse_goal(str(c["goal"]), source="<config goal>")
    except IcarusError as exc:
        raise RunError(f"goal {c['goal']!r}: {exc}") from None
    for g in goal if isinstance(goal, tuple) else (goal,):
        check_goal(g, knowledge, str(c["goal"]))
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
    # a domain run: the registered domain's declarations, its tolerance among them
    domain = domain_registry.lookup(c["domain"]).declares if domain_run else BLOCKS
    config = AgentConfig(solver=solver, tolerance=None if domain_run else float(c["tolerance"]),
                         learning=bool(c["learning"]))
    return Agent(knowledge, goal, config, domain)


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


def episode(agent, world, max_cycles: int) -> Iterator[dict]:
    take = getattr(world, "take_new", None)  # domains.blocks.faults.FaultyWorld
    for rec in run_episode(agent, world, max_cycles):
        if take is not None:  # faults injected before this cycle perceived, as events
            rec = replace(rec, events=tuple(Fault.from_log(f) for f in take()) + rec.events)
        yield rec.to_json()


# -- the run ---------------------------------------------------------------------------------
def execute(
    spec: RunSpec,
    out: str | Path,
    on_cycle: Callable[[dict], None] | None = None,
    record: bool | None = None,
    rrd: bool | None = None,
    force: bool = False,
    live: Any = None,
) -> dict:
    """Run the spec, recording into ``out``; returns the summary (also ``out/summary.json``).
    ``live``: a :class:`experiments.live.LiveView` fed every message written to run.mcap.

    Setup errors (layout, knowledge, goal) raise before anything is written. Then the run
    claims ``out`` (:func:`rundir.claim`: refused at once if another run writes it, or, unless
    ``force``, if it holds a run of another config) and removes the old run's files. Errors
    and interrupts during the episode, and I/O errors of its files (disk full, file too large,
    permission), write ``summary.json`` with ``complete: false`` and the error, close
    ``run.mcap`` cleanly, then re-raise.
    """
    out = Path(out)
    t0 = time.perf_counter()
    layout = None if "domain" in spec.config else build_layout(spec)
    agent = build_agent(spec)
    if layout is not None:
        check_goal_blocks(layout, agent.goal, agent.knowledge.concepts, layout_source(spec),
                          str(spec.config["goal"]))
    rec_cfg = spec.config["recording"]
    want_mcap = bool(rec_cfg["mcap"]) if record is None else record
    want_rrd = want_mcap and (bool(rec_cfg["rrd"]) if rrd is None else rrd)
    check_world_actions(spec, agent.knowledge)
    world = build_world(spec, layout)
    clock = {"t0": t0, "setup_s": time.perf_counter() - t0}
    with rundir.claim(out, spec.config_hash, force):
        return _record(spec, out, layout, Episode(agent, world), want_mcap, want_rrd,
                       on_cycle, clock, live)


def _record(spec: RunSpec, out: Path, layout: Layout | None, ep: Episode, want_mcap: bool,
            want_rrd: bool, on_cycle, clock: dict, live: Any = None) -> dict:
    """The claimed part of :func:`execute`: provisional summary, episode, files, summary."""
    # Until the run ends, summary.json says it is incomplete: a killed process (SIGKILL, power
    # loss) leaves this behind, and a sweep rerun redoes the job.
    provisional = outcome(spec, None, None, 0, False, "run did not finish (killed, or still "
                          "running); run.mcap holds what was recorded up to the cut")
    with writing(out / SUMMARY):
        write_json(out / SUMMARY, dict(provisional, config=spec.config))
    t1 = time.perf_counter()
    mcap, cycles, complete, reason, error = _run_episode(spec, out, layout, ep, want_mcap,
                                                         on_cycle, live)
    clock["episode_s"] = time.perf_counter() - t1
    result = outcome(spec, ep.agent, ep.world, cycles, complete, reason)
    closed = mcap.close(result) if mcap is not None else None
    learned = _write_learned(out, ep.agent)
    error = error or closed or learned  # the first error is the one reported
    t2 = time.perf_counter()
    if error is None and want_rrd:
        from .rrd import mcap_to_rrd  # deferred: rerun is heavy, only an .rrd needs it

        try:
            with writing(out / RRD):
                mcap_to_rrd(out / MCAP, out / RRD)
        except RunIOError as exc:
            error = exc
    clock["rrd_s"] = time.perf_counter() - t2 if want_rrd else 0.0
    summary = _summary(spec, out, ep.agent, result, error, clock)
    try:
        with writing(out / SUMMARY):
            write_json(out / SUMMARY, summary)
        written = True
    except RunIOError as exc:
        error, written = error or exc, False
    if error is not None:
        try:
            error.summary_written = written  # type: ignore[attr-defined]
        except AttributeError:
            pass
        raise error
    return summary


def _run_episode(spec: RunSpec, out: Path, layout: Layout | None, ep: Episode, want_mcap: bool,
                 on_cycle, live: Any = None
                 ) -> tuple[McapFile | None, int, bool, str | None, BaseException | None]:
    """(run.mcap, cycles, complete, reason, error): the episode, recorded as it goes."""
    mcap, cycles = None, 0
    complete, reason, error = False, None, None
    agent = ep.agent
    restore_sigterm = _sigterm_as_interrupt()
    try:
        if want_mcap:
            mcap = McapFile(out / MCAP, spec, layout_blocks(layout), ep.world, initial_state,
                            live)
        for rec in episode(agent, ep.world, int(spec.config["max_cycles"])):
            cycles += 1
            if mcap is not None:
                mcap.cycle(rec)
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
    return mcap, cycles, complete, reason, error


def _write_learned(out: Path, agent) -> RunIOError | None:
    try:
        text = agent.learned_skills_text() or ""
    except Exception:  # noqa: BLE001 - never lose the summary for the learned-skills file
        return None
    try:
        with writing(out / LEARNED):
            (out / LEARNED).write_text(text)
    except RunIOError as exc:
        return exc
    return None


def _summary(spec: RunSpec, out: Path, agent, result: dict, error, clock: dict) -> dict:
    """The final summary: the result, an I/O error if any, timings, the files and their
    sizes (and run.mcap's sha256: a complete run is skipped only over intact files)."""
    summary = dict(result)
    if isinstance(error, RunIOError):  # the recording is not whole: not complete
        summary.update(end_fields(agent, False, None), complete=False,
                       failure_reason=str(error),
                       io_error={"file": error.path, "reason": error.reason})
    summary["wall_clock"] = {
        "setup_s": round(clock["setup_s"], 4),
        "episode_s": round(clock["episode_s"], 4),
        "rrd_s": round(clock["rrd_s"], 4),
        "total_s": round(time.perf_counter() - clock["t0"], 4),
    }
    names = sorted(n for n in (MCAP, RRD, LEARNED) if (out / n).is_file())  # the run's own
    summary["files"] = names
    summary.update(rundir.file_record(out, names))
    summary["config"] = spec.config
    return summary


class Terminated(KeyboardInterrupt):
    """SIGTERM during an episode (``kill``, a scheduler's time limit)."""


def _sigterm_as_interrupt() -> Callable[[], None]:
    """While an episode runs, SIGTERM raises :class:`Terminated` so the run is recorded as
    incomplete and run.mcap is closed cleanly. Only when SIGTERM has its default action (a
    launcher such as submitit that installs its own handler keeps it). Returns the undo."""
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
