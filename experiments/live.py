"""``run.py viewer=spawn|serve-web``: the run streamed to a Rerun viewer while it runs.

The live view is built from the very messages written to run.mcap (the recorder hands each
one over as it writes it), through the code that derives run.rrd afterwards (``rrd.py``): the
live view and the derived one show the same things. MuJoCo ticks are buffered and sent once
per cycle (one column batch per joint), so streaming costs little per tick.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import rerun as rr

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .mcapio import Msg
from .mujoco_view import RobotView, RobotViewError
from .rrd import APP_ID, CycleLog, cycles_of, make_blueprint
from .viewing import live_viewer

VIEWERS = ("none", "spawn", "serve-web")


class LiveView:
    """A Rerun stream fed by the recorder: :meth:`begin` when run.mcap opens, :meth:`message`
    for each message written, :meth:`end` when it closes. ``connect(stream)`` attaches the
    stream to its sink (the viewer, by default the one :func:`viewing.live_viewer` starts)."""

    def __init__(self, connect: Any):
        self.stream = rr.RecordingStream(APP_ID, send_properties=False)
        self.stream.set_log_time_enabled(False)  # only cycle and sim_t, as run.rrd
        connect(self.stream)
        self.stream.send_blueprint(make_blueprint(), make_active=True, make_default=True)
        self.view: RobotView | None = None
        self.log = CycleLog(self.stream)
        self._ticks: list[tuple[int, Any]] = []
        self._cycles: list[tuple[int, int]] = []

    @classmethod
    def open(cls, mode: str, **ports: Any) -> LiveView:
        """Start the viewer (``spawn`` or ``serve-web``) and connect to it; a
        :class:`viewing.ViewError` (one line) if it cannot start."""
        url = live_viewer(mode, **ports)
        return cls(lambda stream: stream.connect_grpc(url))

    def begin(self, run_id: str, mujoco: bool, blocks: list[str], sim: Any) -> None:
        """``sim``: the run's effective ``sim`` config section (the scene's joints follow it)."""
        self.stream.log("panels/run", rr.TextDocument(f"# {run_id}\n\n(live)",
                                                      media_type=rr.MediaType.MARKDOWN),
                        static=True)
        self.stream.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        if mujoco:
            self.view = RobotView.from_recording(blocks, sim)
        if self.view is not None:
            self.view.log_static(self.stream)
        self.log.block_transforms = self.view is None

    def message(self, topic: str, t_ns: int, payload: bytes) -> None:
        if topic == "/mujoco/state" and self.view is not None:
            self._ticks.append((t_ns, json.loads(payload)["state"]))
        elif topic in CycleLog.TOPICS:
            m = Msg(topic, t_ns, payload)
            if topic == "/icarus/cycle":
                self._cycles.append((t_ns, int(m.json().get("cycle", 0))))
                self._send_ticks()
            self.log.message(m)

    def _send_ticks(self) -> None:
        if not self._ticks or self.view is None:
            return
        times = np.array([t for t, _ in self._ticks], dtype=np.int64)
        try:
            q = self.view.qpos([s for _, s in self._ticks])
        except RobotViewError:
            self._ticks.clear()
            return
        self.view.log_poses(self.stream, q, [
            rr.TimeColumn("sim_t", duration=times * 1e-9),
            rr.TimeColumn("cycle", sequence=cycles_of(self._cycles, times))])
        self._ticks.clear()

    def end(self) -> None:
        self._send_ticks()
        self.log.finish()
        self.stream.flush(timeout_sec=30.0)  # a viewer closed meanwhile: give up, not hang
