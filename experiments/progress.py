"""What a single run prints for people: live lines while it runs, a short summary at the end.

:class:`Progress` is the ``on_cycle`` hook of :func:`experiments.pipeline.execute`: from each
cycle record (its JSON form, ``CycleRecord.to_json()``) it writes one line per move and per
significant event to stderr (``cycle 14  t=7.0s  move 1: b5 to (0.05, 0.10) [next-on-x-axis
b5 b2]``), not one per cycle; a line that repeats the one before is counted, not printed again.
It only reads the records: nothing it does reaches the recording.

:func:`summary_text` is the end: how the run ended, its moves, cycles, sim and wall time, where
the recording is and the commands to look at it.
"""

from __future__ import annotations

import json
import os
import shlex
import shutil
import sys
from collections.abc import Iterable
from pathlib import Path
from typing import Any, TextIO

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .viewing import ViewError, rerun_program

MAX_LINE = 240  # [characters] of what an event says (names come from user files)
_HERE = Path(__file__).resolve().parent


def clean(text: Any, limit: int = MAX_LINE) -> str:
    """``text`` on one line: whitespace collapsed, control characters escaped, at most
    ``limit`` characters."""
    s = " ".join(str(text).split())
    s = "".join(ch if ch.isprintable() else ascii(ch)[1:-1] for ch in s)
    return s if len(s) <= limit else s[: limit - 3] + "..."


def bare(literal: Any) -> str:
    """``(next-on-x-axis b5 b2)`` -> ``next-on-x-axis b5 b2``."""
    s = str(literal).strip()
    return s[1:-1] if s.startswith("(") and s.endswith(")") else s


def _list(v: Any) -> list | tuple:
    return v if isinstance(v, (list, tuple)) else ()


def _number(token: str) -> float | None:
    try:
        v = float(token)
    except ValueError:
        return None
    return v if v == v and abs(v) != float("inf") else None


def _coord(v: float) -> str:
    return f"{round(v, 2) + 0.0:.2f}"  # + 0.0: no "-0.00"


def action_words(action: Any) -> str:
    """``(*release b5 0.05 0.1 0.775 placetype-table)`` -> ``b5 to (0.05, 0.10)``; an
    action without an object and two coordinates as it is."""
    name, *args = str(action).strip().strip("()").split() or [""]
    nums = [v for v in (_number(a) for a in args) if v is not None]
    objs = [a for a in args if _number(a) is None]
    if objs and len(nums) >= 2:
        return f"{objs[0]} to ({_coord(nums[0])}, {_coord(nums[1])})"
    return str(action)


def action_key(action: Any) -> tuple[str, ...]:
    """An action by its name and objects, whatever its coordinates (noise moves them)."""
    return tuple(a for a in str(action).strip().strip("()").split() if _number(a) is None)


def skill_head(text: Any) -> str:
    """The head ``(letter-t ?block1 ...)`` of a skill's text ``((letter-t ...) :percepts ...)``."""
    s = str(text).lstrip()
    if not s.startswith("(("):
        return s
    depth = 0
    for i, ch in enumerate(s[1:], 1):
        depth += (ch == "(") - (ch == ")")
        if depth == 0:
            return s[1 : i + 1]
    return s


def bindings_words(ev: dict) -> str:
    """``bindings chosen: anchors b1 b2 b3 b4, free b5 b6 b7``."""
    chosen = ev.get("chosen") if isinstance(ev.get("chosen"), dict) else {}
    anchors = [str(a) for a in _list(chosen.get("anchors"))]
    bound = chosen.get("bindings")
    values = bound.values() if isinstance(bound, dict) else ()
    free = [str(v) for v in dict.fromkeys(values) if str(v) not in anchors]
    text = f"bindings chosen: anchors {' '.join(anchors) or 'none'}, free {' '.join(free) or 'none'}"
    rivals = ev.get("rival_count")
    return text + (f" ({rivals} other binding sets)" if isinstance(rivals, int) and rivals else "")


def fault_words(ev: dict) -> str:
    what = str(ev.get("fault", "fault"))
    if ev.get("skipped"):
        return f"fault {what} not injected: {ev['skipped']}"
    if what == "noise":
        return f"fault injected: percept noise, std {ev.get('std')} m"
    block = ev.get("block", "?")
    to = ev.get("to")
    where = f" to ({_coord(to[0])}, {_coord(to[1])})" if isinstance(to, list) and len(to) >= 2 \
        and all(isinstance(v, (int, float)) for v in to[:2]) else ""
    return f"fault injected: {what} {block}{where}"


# kind -> what the event says; kinds not here (push, subgoal, popped...) are not printed
_WORDS = {
    "grounded": lambda e: f"goal grounded by {e.get('grounding')}: {e.get('result')}",
    "variables-as-constants": lambda e: f"goal variables taken as constants: {e.get('goal')}",
    "impasse": lambda e: f"impasse on {e.get('goal')}",
    "bindings": bindings_words,
    "no-bindings": lambda e: f"no bindings for {e.get('goal')}: {e.get('reason')}",
    "backtrack": lambda e: f"backtrack on {e.get('goal')}: {e.get('reason')}",
    "failed": lambda e: f"gave up {e.get('goal')}: {e.get('reason')}",
    "loop": lambda e: f"loop: {e.get('skill')} started {e.get('times')} times in the same "
                      "state; that instance is banned",
    "thinking": lambda e: f"still thinking: {e.get('note')}",
    "retry-limit": lambda e: f"giving up: {e.get('action')} failed {e.get('attempts')} times",
    "learned": lambda e: f"learned skill {skill_head(e.get('skill'))}",
    "fault": fault_words,
}


class Progress:
    """The live lines of one run (call it with each cycle record; :meth:`close` at the end)."""

    def __init__(self, stream: TextIO | None = None) -> None:
        self.stream = stream
        self.moves = 0
        self.serves: dict[str, str] = {}  # issued action -> the goal it serves
        self.failures: dict[tuple[str, ...], int] = {}
        self.last = ""  # the text of the last line written
        self.repeats, self.repeat_cycle = 0, 0
        self.broken = False  # the stream failed: nothing more is written

    def __call__(self, rec: Any) -> None:
        if self.broken:
            return
        stop = False
        try:
            rec = rec if isinstance(rec, dict) else rec.to_json()
            lines = list(self.lines(rec))
        except Exception as exc:  # noqa: BLE001 - the live lines never stop a run
            lines, stop = [f"(no more live lines: unexpected cycle record: {exc!r})"], True
            rec = rec if isinstance(rec, dict) else {}
        for text in lines:
            self._emit(text, rec.get("cycle"), rec.get("sim_time"))
        self.broken = self.broken or stop

    def lines(self, rec: dict) -> Iterable[str]:
        """What a cycle says, in order: the move it completed (with the action's outcome),
        the events, the end."""
        events = [e for e in _list(rec.get("events")) if isinstance(e, dict)]
        # the outcome of the last action first: it ended before anything injected since
        events.sort(key=lambda e: e.get("kind") not in ("action-succeeded", "action-failed"))
        moves = rec.get("moves")
        moved = isinstance(moves, int) and moves > self.moves
        for ev in events:
            kind = ev.get("kind")
            if kind == "action-succeeded" and moved:
                yield self._move(moves, ev.get("action"))
                moved = False
            elif kind == "action-failed":
                yield self._failed(ev, events)
            elif kind in _WORDS:
                yield _WORDS[kind](ev)
        if moved:  # a move the events do not name: the action the world reports on
            status = rec.get("action_status")
            yield self._move(moves, status.get("action") if isinstance(status, dict) else None)
        stack, path = _list(rec.get("goal_stack")), _list(rec.get("skill_path"))
        served = stack[-1] if stack else (path[0].get("skill", "") if path and
                                          isinstance(path[0], dict) else "")
        issued = _list(rec.get("actions"))
        if issued:  # the agent waits for these: what it issued before is over
            self.serves = {str(a): str(served) for a in issued}
        if rec.get("done"):
            yield "goal achieved" if rec.get("success") else \
                f"stopped without the goal: {rec.get('failure_reason')}"

    def _move(self, moves: int, action: Any) -> str:
        """``move 1: b5 to (0.05, 0.10) [next-on-x-axis b5 b2]`` (the goal it was issued for)."""
        self.moves = moves
        goal = self.serves.pop(str(action), "")
        return f"move {moves}: {action_words(action)}" + (f" [{bare(goal)}]" if goal else "")

    def _failed(self, ev: dict, events: list[dict]) -> str:
        key = action_key(ev.get("action"))
        n = self.failures[key] = self.failures.get(key, 0) + 1
        last = any(e.get("kind") == "retry-limit" for e in events)
        return (f"action failed: {ev.get('action')}: {ev.get('reason')} "
                f"({'no retry' if last else f'retry {n}'})")

    def _emit(self, text: str, cycle: Any, t: Any) -> None:
        text = clean(text)
        if text == self.last:
            self.repeats, self.repeat_cycle = self.repeats + 1, cycle
            return
        self._flush_repeats()
        self.last = text
        when = f"t={t:.1f}s" if isinstance(t, (int, float)) else "t=?"
        self._write(f"cycle {cycle if isinstance(cycle, int) else '?'}  {when}  {text}")

    def _flush_repeats(self) -> None:
        if self.repeats:
            times = "time" if self.repeats == 1 else "times"
            self._write(f"  (the line above {self.repeats} more {times}, to cycle "
                        f"{self.repeat_cycle})")
        self.repeats = 0

    def close(self) -> None:
        self._flush_repeats()

    def _write(self, line: str) -> None:
        if self.broken:
            return
        try:
            print(line, file=self.stream or sys.stderr, flush=True)
        except (OSError, ValueError):  # stderr closed or a broken pipe: the run goes on
            self.broken = True


# -- the end ----------------------------------------------------------------------------------
def _shown(path: Path) -> str:
    """``path`` relative to the current folder when under it, quoted for a shell."""
    try:  # symlinks kept: a virtual environment's python is a link out of it
        p = Path(os.path.abspath(path)).relative_to(os.path.abspath(os.getcwd()))
    except (ValueError, OSError):
        p = path
    return shlex.quote(str(p))


def _python() -> str:
    """``python`` when that is this interpreter, else this interpreter's path."""
    found = shutil.which("python")
    try:
        if found and Path(found).resolve() == Path(sys.executable).resolve():
            return "python"
    except OSError:
        pass
    return _shown(Path(sys.executable))


def _rerun() -> str:
    try:
        prog = rerun_program()
    except ViewError:
        return "rerun"  # the line after says how to get it
    return "rerun" if shutil.which("rerun") == prog else _shown(Path(prog))


def _seconds(v: Any) -> str:
    return f"{v:.1f} s" if isinstance(v, (int, float)) else "? s"


def outcome_line(s: dict) -> str:
    """``success (goal-achieved): 3 moves, 70 cycles (1 problem-solving), sim time 34.5 s,
    wall time 5.2 s``."""
    end = s.get("end") or ("success" if s.get("success") else "failure")
    head = f"{end} ({s.get('end_cause')})" if s.get("end_cause") else str(end)
    if s.get("failure_reason") and not s.get("success"):
        head += f": {clean(s['failure_reason'])}"
    wall = (s.get("wall_clock") or {}).get("total_s")
    wall_text = f"wall time {_seconds(wall)}" + (" (when recorded)" if s.get("skipped") else "")
    return (f"{head}: {s.get('moves')} moves, {s.get('cycles')} cycles "
            f"({s.get('problem_solving_cycles')} problem-solving), "
            f"sim time {_seconds(s.get('sim_time'))}, {wall_text}")


def summary_text(summary: dict, out: Path) -> str:
    """The human end of a run: where, how it ended, and the commands to look at it."""
    tag = "skipped (already complete)" if summary.get("skipped") else "recorded"
    lines = [f"{tag}: {out}"]
    what = [f"{k} {summary[k]}" for k in ("domain", "layout", "solver", "sim") if summary.get(k)]
    lines.append(", ".join(what) + f", goal {summary.get('goal')}")
    lines.append(outcome_line(summary))
    if summary.get("world") is not None:  # a domain run: what its world reports at the end
        lines.append(f"world: {clean(json.dumps(summary['world'], sort_keys=True))}")
    files = set(summary.get("files") or ())
    if "run.mcap" not in files:
        lines.append(f"no recording (recording.mcap=false); the summary: {_shown(out / 'summary.json')}")
        return "\n".join(lines)
    run, replay = _shown(out), f"{_python()} {_shown(_HERE / 'replay.py')}"
    lines.append("look at it:")
    if "run.rrd" in files:
        lines.append(f"  {_rerun()} {_shown(out / 'run.rrd')}")
    lines += [f"  {replay} {run} --spawn       # the Rerun viewer",
              f"  {replay} {run} --serve-web   # headless: the viewer in a browser",
              f"  {replay} {run} --verify      # re-execute and compare",
              f"the summary: {_shown(out / 'summary.json')} (json=true prints it)"]
    return "\n".join(lines)


def summary_json(summary: dict, out: Path) -> str:
    """What ``json=true`` prints: the summary (as in summary.json) and the run's folder."""
    return json.dumps(dict(summary, run_dir=str(out)), indent=2, sort_keys=True)
