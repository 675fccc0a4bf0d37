"""The Rerun view of a run (``run.rrd``), derived from ``run.mcap`` alone.

Entities::

    world/table                 Boxes3D (static)
    world/talos/...             the robot from its URDF, moved by joint transforms per tick
                                (MuJoCo runs; see ``mujoco_view.py``)
    world/blocks/<name>         Boxes3D (static size; colour and label by role, per cycle) +
                                Transform3D per cycle (kinematic) or per control tick
                                (MuJoCo, from the recorded state)
    world/targets               the chosen binding's target cells on the table
    mind/beliefs, mind/goal_stack[/g0/g1...], log/problem_solving, log/beliefs
                                see ``rrd_mind.py``
    log/actions                 TextLog: action starts DEBUG, ends INFO, failures WARN
    panels/learned_skills       TextDocument (markdown), whenever skills are learned
    panels/run                  TextDocument (static): run id, config, colours, versions
    metrics/moves, metrics/problem_solving_cycles, metrics/cycles   Scalars, one plot each

Timelines: ``cycle`` (sequence) and ``sim_t`` (duration, simulation time); per-tick data
carries both (a tick belongs to the last cycle that started at or before it).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from . import mcapio, outfile
from .eventtext import action_line
from .mujoco_view import RobotView, RobotViewError
from .recorder import blocks_and_table
from .rrd_mind import ROLE_COLORS, TARGET_COLOR, MindLogger

APP_ID = "icarus_mahru"
TABLE_COLOR = (140, 115, 90)
FLUSH_TIMEOUT = 600.0  # [s] encoding in memory; never waits on a disk
EYE = ((1.5, -2.1, 1.9), (0.0, -0.2, 0.8))  # [m] camera position, look target


def make_blueprint() -> rrb.Blueprint:
    """Scene and plots on the left; the agent's mind and the event log on the right."""
    scene = rrb.Spatial3DView(
        name="scene", origin="world",
        eye_controls=rrb.EyeControls3D(position=EYE[0], look_target=EYE[1], eye_up=(0, 0, 1)))
    plots = rrb.Tabs(
        rrb.TimeSeriesView(name="moves", origin="metrics/moves"),
        rrb.TimeSeriesView(name="problem-solving cycles",
                           origin="metrics/problem_solving_cycles"),
        rrb.TimeSeriesView(name="cycles", origin="metrics/cycles"),
    )
    mind = rrb.Tabs(
        rrb.TextDocumentView(name="goal stack", origin="mind/goal_stack"),
        rrb.TextDocumentView(name="beliefs", origin="mind/beliefs"),
        rrb.DataframeView(name="belief changes", origin="mind/beliefs"),
        rrb.TextDocumentView(name="learned skills", origin="panels/learned_skills"),
        rrb.TextDocumentView(name="run", origin="panels/run"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(scene, plots, row_shares=[3, 1]),
            rrb.Vertical(mind, rrb.TextLogView(name="events", origin="log"), row_shares=[3, 2]),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="cycle"),
        collapse_panels=False,
    )


def _text(value: Any) -> str:
    return value if isinstance(value, str) else json.dumps(value, sort_keys=True)


def _lines(items: Any) -> str:
    if not items:
        return "(empty)"
    if isinstance(items, (list, tuple)):
        return "\n".join(_text(x) for x in items)
    return _text(items)


def _set_time(stream: rr.RecordingStream, cycle: int, t_ns: int) -> None:
    stream.set_time("cycle", sequence=int(cycle))
    stream.set_time("sim_t", duration=t_ns * 1e-9)


def mcap_to_rrd(mcap_path: str | Path, rrd_path: str | Path) -> Path:
    """Write the Rerun recording of ``mcap_path`` to ``rrd_path`` (replaced in one step).

    Logged into an in-memory binary stream, then written here: a write error (disk full, a
    file size limit, a read-only folder) is an :class:`~experiments.outfile.OutputError`
    naming the file, not a hang in Rerun's file sink, and a failed write leaves no half file
    (nor the recording itself: same inode refused)."""
    rrd_path = Path(rrd_path)
    outfile.refuse_input(rrd_path, mcap_path)
    rec = mcapio.read(mcap_path)
    run_meta = rec.metadata.get("icarus.run", {})
    run_id = run_meta.get("run_id", Path(mcap_path).parent.name)
    stream = rr.RecordingStream(APP_ID, recording_id=run_id, send_properties=False)
    stream.set_log_time_enabled(False)  # no wall-clock timeline: only cycle and sim_t
    sink = rr.binary_stream(stream)
    stream.send_blueprint(make_blueprint(), make_active=False, make_default=True)
    try:
        _log_recording(stream, rec)
        data = sink.read(flush=True, flush_timeout_sec=FLUSH_TIMEOUT) or b""
    finally:
        stream.disconnect()
    return outfile.write_bytes(rrd_path, data, mcap_path)


def _log_recording(stream: rr.RecordingStream, rec: mcapio.Recording) -> None:
    stream.log(
        "panels/run",
        rr.TextDocument(_run_text(rec), media_type=rr.MediaType.MARKDOWN),
        static=True,
    )
    stream.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    states = rec.topic("/mujoco/state")
    view = RobotView.from_recording(_block_names(rec), _sim_config(rec)) if states else None
    q = None
    if view is not None:
        try:
            q = view.qpos([m.json().get("state") for m in states])
        except (RobotViewError, ValueError, AttributeError) as exc:
            print(f"rrd: robot not drawn: {exc}", file=sys.stderr)
    # With the MuJoCo state at hand, blocks are posed every tick (below), not per cycle.
    _log_cycles(stream, rec, block_transforms=q is None)
    if view is not None and q is not None:
        times = np.array([m.log_time for m in states], dtype=np.int64)
        view.log(stream, q, [rr.TimeColumn("sim_t", duration=times * 1e-9),
                             rr.TimeColumn("cycle", sequence=tick_cycles(rec, times))])


def _block_names(rec: mcapio.Recording) -> list[str]:
    """The scene's blocks: the layout metadata's names, else the first cycle's percepts."""
    try:
        names = [str(b["name"]) for b in json.loads(rec.metadata["icarus.layout"]["blocks"])]
        if names:
            return names
    except (KeyError, ValueError, TypeError):
        pass
    for m in rec.topic("/icarus/cycle"):
        blocks, _ = blocks_and_table(m.json().get("percepts") or ())
        return [b["name"] for b in blocks]
    return []


def _sim_config(rec: mcapio.Recording) -> Any:
    """The recorded ``sim`` config section (``icarus.config``), or ``None`` if unreadable."""
    try:
        return json.loads(rec.metadata["icarus.config"]["json"]).get("sim")
    except (KeyError, ValueError, TypeError, AttributeError):
        return None


def _run_text(rec: mcapio.Recording) -> str:
    meta = rec.metadata.get("icarus.run", {})
    lines = [f"# {meta.get('run_id', 'run')}", ""]
    lines += [f"- **{k}**: `{v}`" for k, v in sorted(meta.items())]
    if rec.truncated:
        lines.append(f"- **truncated**: {rec.error}")
    result = rec.metadata.get("icarus.result")
    if result:
        lines += ["", "## result", ""] + [f"- **{k}**: `{v}`" for k, v in sorted(result.items())]
    lines += ["", "## colours", ""] + [f"- {role}: rgb{c}" for role, c in ROLE_COLORS.items()]
    lines.append(f"- target cell: rgb{TARGET_COLOR[:3]}")
    versions = rec.metadata.get("icarus.versions", {})
    lines += ["", "## versions", ""] + [f"- {k} {v}" for k, v in sorted(versions.items())]
    return "\n".join(lines)


def _log_cycles(
    stream: rr.RecordingStream, rec: mcapio.Recording, block_transforms: bool = True
) -> None:
    log = CycleLog(stream, block_transforms)
    for m in rec.messages:
        log.message(m)
    log.finish()


class CycleLog:
    """The per-cycle side of the view, one recorded message at a time (a whole recording
    here, or a run while it runs: ``live.py``)."""

    TOPICS = ("/icarus/cycle", "/icarus/events", "/icarus/action/start", "/icarus/action/end")

    def __init__(self, stream: rr.RecordingStream, block_transforms: bool = True):
        self.stream, self.block_transforms = stream, block_transforms
        self.static_done: set[str] = set()
        self.mind = MindLogger(stream)
        self.learned: list[str] = []
        self.ps_cycles = 0

    def message(self, m: mcapio.Msg) -> None:
        if m.topic == "/icarus/cycle":
            self._cycle(m.json(), m.log_time)
        elif m.topic == "/icarus/events":
            e = m.json()
            _set_time(self.stream, int(e.get("cycle", 0)), m.log_time)
            self.mind.event(e.get("event"))
        elif m.topic in ("/icarus/action/start", "/icarus/action/end"):
            _log_action(self.stream, m)

    def _cycle(self, c: dict, t_ns: int) -> None:
        stream = self.stream
        n = int(c.get("cycle", 0))
        _set_time(stream, n, t_ns)
        blocks, table = blocks_and_table(c.get("percepts") or ())
        if table is not None and "table" not in self.static_done:
            self.static_done.add("table")
            _log_table(stream, table)
        for b in blocks:
            path = f"world/blocks/{b['name']}"
            if path not in self.static_done:
                self.static_done.add(path)
                half = b["width"] / 2
                stream.log(path, rr.Boxes3D.from_fields(half_sizes=[[half, half, half]],
                                                        fill_mode="solid"), static=True)
            if self.block_transforms:
                stream.log(path, rr.Transform3D(translation=[b["x"], b["y"], b["z"]]))
        self.mind.cycle(c, blocks, table)
        if c.get("problem_solving"):  # the record's flag: icarus.record.CycleRecord
            self.ps_cycles += 1
        stream.log("metrics/moves", rr.Scalars(float(c.get("moves", 0))))
        stream.log("metrics/cycles", rr.Scalars(float(n + 1)))
        stream.log("metrics/problem_solving_cycles", rr.Scalars(float(self.ps_cycles)))
        if c.get("learned"):
            self.learned.append(_lines(c["learned"]))
            body = "\n\n".join(self.learned)
            stream.log(
                "panels/learned_skills",
                rr.TextDocument(f"```lisp\n{body}\n```", media_type=rr.MediaType.MARKDOWN),
            )

    def finish(self) -> None:
        if not self.learned:
            self.stream.log("panels/learned_skills", rr.TextDocument("(no skills learned)"),
                            static=True)


def _log_action(stream: rr.RecordingStream, m: mcapio.Msg) -> None:
    a = m.json()
    _set_time(stream, int(a.get("cycle", 0)), m.log_time)
    level, line = action_line(m.topic.endswith("start"), a.get("action"), a.get("status"),
                              a.get("reason"))
    stream.log("log/actions", rr.TextLog(line, level=level))


def _log_table(stream: rr.RecordingStream, t: dict) -> None:
    thick = 0.04
    stream.log(
        "world/table",
        rr.Boxes3D(
            centers=[[(t["xmin"] + t["xmax"]) / 2, (t["ymin"] + t["ymax"]) / 2,
                      t["height"] - thick / 2]],
            half_sizes=[[(t["xmax"] - t["xmin"]) / 2, (t["ymax"] - t["ymin"]) / 2, thick / 2]],
            colors=[TABLE_COLOR],
            fill_mode="solid",
        ),
        static=True,
    )


def tick_cycles(rec: mcapio.Recording, times: np.ndarray) -> np.ndarray:
    """For each tick time [ns], the cycle it belongs to (the last cycle started at or before
    it; ticks before the first cycle get the first cycle's number)."""
    cyc = [(m.log_time, int(m.json().get("cycle", 0))) for m in rec.topic("/icarus/cycle")]
    return cycles_of(cyc, times)


def cycles_of(cyc: list[tuple[int, int]], times: np.ndarray) -> np.ndarray:
    """:func:`tick_cycles` from (start time [ns], cycle number) pairs in time order."""
    if not cyc:
        return np.zeros(len(times), dtype=np.int64)
    starts = np.array([t for t, _ in cyc], dtype=np.int64)
    numbers = np.array([n for _, n in cyc], dtype=np.int64)
    idx = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(cyc) - 1)
    return numbers[idx]
