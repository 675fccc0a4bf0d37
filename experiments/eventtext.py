"""Problem-solving events as one human line each, with a level (failures ERROR, setbacks WARN,
decisions INFO, details DEBUG): shared by the Rerun view (``rrd_mind.py``) and the Foxglove
log channel of run.mcap (``recorder.py``)."""

from __future__ import annotations

import json
from typing import Any

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

LEVELS = {
    "failed": "ERROR", "action-failed": "ERROR", "no-bindings": "ERROR",
    "retry-limit": "ERROR",
    "backtrack": "WARN", "loop": "WARN", "popped": "WARN", "variables-as-constants": "WARN",
    "impasse": "INFO", "decompose": "INFO", "bindings": "INFO", "grounded": "INFO",
    "instantiate": "INFO", "subgoal": "INFO", "push": "INFO", "achieved": "INFO",
    "learned": "INFO", "skill-chain": "INFO",
}
MAIN_FIELDS = ("subgoal", "goal", "action", "skill", "note")


def _text(v: Any) -> str:
    return v if isinstance(v, str) else json.dumps(v, sort_keys=True)


def _strings(items: Any) -> list[str]:
    if not items:
        return []
    return [_text(x) for x in (items if isinstance(items, list) else [items])]


def event_level(kind: str) -> str:
    return LEVELS.get(kind, "DEBUG")


def event_line(ev: Any) -> str:
    """One human line: the kind, its main object, then the telling details."""
    if not isinstance(ev, dict):
        return _text(ev)
    kind = str(ev.get("kind", "event"))
    main = next((_text(ev[k]).split("\n")[0] for k in MAIN_FIELDS if ev.get(k)), "")
    parts = [kind, main] if main else [kind]
    chosen = ev.get("chosen")
    if isinstance(chosen, dict):
        anchors = " ".join(_strings(chosen.get("anchors"))) or "none"
        b = chosen.get("bindings") if isinstance(chosen.get("bindings"), dict) else {}
        parts.append(f"- anchors {anchors}; " + ", ".join(f"{k}={_text(v)}" for k, v in b.items()))
        parts.append(f"({len(_strings(ev.get('satisfied')))} hold, "
                     f"{len(_strings(ev.get('left_out')))} left out)")
    for key in ("free_objects", "bindings"):
        if isinstance(ev.get(key), dict) and not chosen:
            parts.append("- " + ", ".join(f"{k}={_text(v)}" for k, v in ev[key].items()))
    if isinstance(ev.get("subgoals"), list):
        parts.append(f"into {len(ev['subgoals'])} subgoals")
    for key in ("depth", "times", "reason"):
        if ev.get(key) not in (None, ""):
            parts.append(f"{key} {_text(ev[key])}")
    return " ".join(parts)


def action_line(start: bool, action: Any, status: Any = None, reason: Any = "") -> tuple[str, str]:
    """(level, line) of an action start (DEBUG) or end (INFO; a failure WARN)."""
    what = "start" if start else f"end ({status})"
    level = "WARN" if status == "failed" else "DEBUG" if start else "INFO"
    why = f" - {reason}" if reason else ""
    return level, f"{what} {_text(action)}{why}"
