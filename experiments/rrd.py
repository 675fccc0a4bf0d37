"""The Rerun view of a run (``run.rrd``), derived from ``run.mcap`` alone.

Entities::

    world/table                 Boxes3D (static)
    world/blocks/<name>         Boxes3D (static size) + Transform3D per cycle (kinematic) or
                                per control tick from the recorded MuJoCo state (MuJoCo)
    world/robot/<geom>          Mesh3D / Boxes3D (static) + Transform3D per tick (MuJoCo runs)
    panels/goal_stack           TextDocument per cycle
    panels/beliefs              TextDocument per cycle
    panels/learned_skills       TextDocument (markdown), whenever skills are learned
    panels/run                  TextDocument (static): run id, config, versions
    log/problem_solving         TextLog, one line per problem-solving event
    log/actions                 TextLog, action starts and ends
    metrics/moves, metrics/cycles, metrics/problem_solving_cycles   Scalars

Timelines: ``cycle`` (sequence) and ``sim_t`` (duration, simulation time); per-tick data
carries both (a tick belongs to the last cycle that started at or before it).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from . import mcapio, outfile
from .recorder import blocks_and_table

APP_ID = "icarus_mahru"
BLOCK_COLOR = (217, 140, 51)
TABLE_COLOR = (140, 115, 90)
FLUSH_TIMEOUT = 600.0  # [s] encoding in memory; never waits on a disk


def make_blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="scene", origin="world"),
            rrb.Vertical(
                rrb.Tabs(
                    rrb.TextDocumentView(name="goal stack", origin="panels/goal_stack"),
                    rrb.TextDocumentView(name="beliefs", origin="panels/beliefs"),
                    rrb.TextDocumentView(name="learned skills", origin="panels/learned_skills"),
                    rrb.TextDocumentView(name="run", origin="panels/run"),
                ),
                rrb.TextLogView(name="problem solving", origin="log"),
                rrb.TimeSeriesView(name="moves and cycles", origin="metrics"),
                row_shares=[2, 2, 1],
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline="cycle"),
        collapse_panels=False,
    )


def _text(value: Any) -> str:
    """A goal stack / belief list entry as a line of text."""
    if isinstance(value, str):
        return value
    return json.dumps(value, sort_keys=True)


def _lines(items: Any) -> str:
    if not items:
        return "(empty)"
    if isinstance(items, (list, tuple)):
        return "\n".join(_text(x) for x in items)
    return _text(items)


def _event_line(ev: Any) -> str:
    if isinstance(ev, dict):
        kind = ev.get("kind", "event")
        rest = {k: v for k, v in ev.items() if k != "kind"}
        return f"{kind}: {json.dumps(rest, sort_keys=True)}"
    return _text(ev)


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
    poser = None
    if rec.topic("/mujoco/state"):
        from .mujoco_view import RobotPoser

        poser = RobotPoser.from_recording(rec)
    # With the MuJoCo state at hand, blocks are posed every tick (below), not per cycle.
    _log_cycles(stream, rec, block_transforms=poser is None)
    if poser is not None:
        _log_ticks(stream, rec, poser)


def _run_text(rec: mcapio.Recording) -> str:
    meta = rec.metadata.get("icarus.run", {})
    lines = [f"# {meta.get('run_id', 'run')}", ""]
    lines += [f"- **{k}**: `{v}`" for k, v in sorted(meta.items())]
    if rec.truncated:
        lines.append(f"- **truncated**: {rec.error}")
    result = rec.metadata.get("icarus.result")
    if result:
        lines += ["", "## result", ""] + [f"- **{k}**: `{v}`" for k, v in sorted(result.items())]
    versions = rec.metadata.get("icarus.versions", {})
    lines += ["", "## versions", ""] + [f"- {k} {v}" for k, v in sorted(versions.items())]
    return "\n".join(lines)


def _log_cycles(
    stream: rr.RecordingStream, rec: mcapio.Recording, block_transforms: bool = True
) -> None:
    static_done: set[str] = set()
    learned: list[str] = []
    ps_cycles = 0
    for m in rec.messages:
        if m.topic == "/icarus/cycle":
            c = m.json()
            n = int(c.get("cycle", 0))
            _set_time(stream, n, m.log_time)
            blocks, table = blocks_and_table(c.get("percepts") or ())
            if table is not None and "table" not in static_done:
                static_done.add("table")
                _log_table(stream, table)
            for b in blocks:
                path = f"world/blocks/{b['name']}"
                if path not in static_done:
                    static_done.add(path)
                    half = b["width"] / 2
                    stream.log(
                        path,
                        rr.Boxes3D(half_sizes=[[half, half, half]], colors=[BLOCK_COLOR],
                                   labels=[b["name"]], fill_mode="solid"),
                        static=True,
                    )
                if block_transforms:
                    stream.log(path, rr.Transform3D(translation=[b["x"], b["y"], b["z"]]))
            stream.log("panels/goal_stack", rr.TextDocument(_lines(c.get("goal_stack"))))
            stream.log("panels/beliefs", rr.TextDocument(_lines(c.get("beliefs"))))
            if c.get("problem_solving"):  # the record's flag: icarus.record.CycleRecord
                ps_cycles += 1
            stream.log("metrics/moves", rr.Scalars(float(c.get("moves", 0))))
            stream.log("metrics/cycles", rr.Scalars(float(n + 1)))
            stream.log("metrics/problem_solving_cycles", rr.Scalars(float(ps_cycles)))
            if c.get("learned"):
                learned.append(_lines(c["learned"]))
                body = "\n\n".join(learned)
                stream.log(
                    "panels/learned_skills",
                    rr.TextDocument(f"```lisp\n{body}\n```", media_type=rr.MediaType.MARKDOWN),
                )
        elif m.topic == "/icarus/events":
            e = m.json()
            _set_time(stream, int(e.get("cycle", 0)), m.log_time)
            stream.log("log/problem_solving", rr.TextLog(_event_line(e.get("event")), level="INFO"))
        elif m.topic in ("/icarus/action/start", "/icarus/action/end"):
            a = m.json()
            _set_time(stream, int(a.get("cycle", 0)), m.log_time)
            what = "start" if m.topic.endswith("start") else f"end ({a.get('status')})"
            level = "WARN" if a.get("status") == "failed" else "DEBUG"
            reason = f" - {a['reason']}" if a.get("reason") else ""
            stream.log("log/actions", rr.TextLog(f"{what} {_text(a.get('action'))}{reason}",
                                                 level=level))
    if not learned:
        stream.log("panels/learned_skills", rr.TextDocument("(no skills learned)"), static=True)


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


# -- MuJoCo robot and blocks, every control tick ----------------------------------------
def tick_cycles(rec: mcapio.Recording, times: np.ndarray) -> np.ndarray:
    """For each tick time [ns], the cycle it belongs to (the last cycle started at or before
    it; ticks before the first cycle get the first cycle's number)."""
    cyc = [(m.log_time, int(m.json().get("cycle", 0))) for m in rec.topic("/icarus/cycle")]
    if not cyc:
        return np.zeros(len(times), dtype=np.int64)
    starts = np.array([t for t, _ in cyc], dtype=np.int64)
    numbers = np.array([n for _, n in cyc], dtype=np.int64)
    idx = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(cyc) - 1)
    return numbers[idx]


def _log_ticks(stream: rr.RecordingStream, rec: mcapio.Recording, poser: Any) -> None:
    """Robot geoms static once; robot geoms and blocks posed at every recorded tick from the
    restored MuJoCo state (translation + rotation), on both timelines."""
    for geom in poser.geoms:
        stream.log(f"world/robot/{geom.name}", geom.archetype(), static=True)
    states = rec.topic("/mujoco/state")
    times = np.array([m.log_time for m in states], dtype=np.int64)
    indexes = [
        rr.TimeColumn("sim_t", duration=times * 1e-9),
        rr.TimeColumn("cycle", sequence=tick_cycles(rec, times)),
    ]
    poses = poser.poses([m.json()["state"] for m in states])
    for path, (pos, rot) in poses.items():
        stream.send_columns(
            path, indexes=indexes,
            columns=rr.Transform3D.columns(translation=pos, mat3x3=rot),
        )
