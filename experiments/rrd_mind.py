"""The agent's side of the Rerun view, per cognitive cycle: beliefs with what changed, the
goal stack as nested entries, problem-solving events as leveled log lines, the blocks' roles
under the chosen binding set and its target cells on the table.

Entities::

    mind/beliefs                  TextDocument (markdown: changes, then all by predicate) +
                                  AnyValues count, added, removed (a DataframeView's columns)
    mind/goal_stack               TextDocument (nested list) + AnyValues depth, top
    mind/goal_stack/g0[/g1...]    AnyValues goal, depth: one nested entity per stack level
                                  (a popped level is cleared)
    log/beliefs                   TextLog DEBUG "+ (belief)" / "- (belief)"
    log/problem_solving           TextLog + AnyValues kind, event (the event as JSON); levels:
                                  failures ERROR, setbacks WARN, decisions INFO, details DEBUG
    world/blocks/<name>           Boxes3D colours and labels by role, AnyValues role
    world/targets                 Boxes3D: the chosen binding's target cells (left-out blocks)
"""

from __future__ import annotations

import json
import re
from typing import Any

import pyarrow as pa
import rerun as rr

from domains.blocks.geometry import OFFSETS

from .eventtext import LEVELS, _strings, event_level, event_line

__all__ = ["LEVELS", "MindLogger", "event_level", "event_line"]

ROLE_COLORS = {
    "anchored": (60, 110, 220),  # stays where it is (bound by a satisfied subgoal)
    "free": (235, 140, 40),  # bound to a goal variable, to be moved onto its target
    "unbound": (150, 150, 150),  # not part of the chosen binding
}
TARGET_COLOR = (40, 190, 90, 160)
_LITERAL = re.compile(r"^\(\s*([^\s()]+)\s+([^\s()]+)\s+([^\s()]+)\s*\)$")
def _literals(items: Any) -> list[tuple[str, str, str]]:
    out = []
    for s in _strings(items):
        m = _LITERAL.match(s.strip())
        if m:
            out.append((m.group(1), m.group(2), m.group(3)))
    return out


def roles_and_targets(ev: dict, positions: dict[str, tuple[float, float]],
                      width: float) -> tuple[dict[str, str], dict[str, tuple[float, float]]]:
    """Block -> role under a ``bindings`` / ``grounded`` event, and block -> target cell
    centre [m] of the bound blocks that must move: placed from the anchors' positions along
    the subgoals' offsets (``next-on-x-axis a b``: a one width to +x of b)."""
    chosen = ev.get("chosen") if isinstance(ev.get("chosen"), dict) else ev
    b = chosen.get("bindings") if isinstance(chosen.get("bindings"), dict) else {}
    bound = {v for v in b.values() if isinstance(v, str) and v in positions}
    anchors = {a for a in _strings(chosen.get("anchors")) if a in positions}
    roles = {n: "anchored" if n in anchors else "free" if n in bound else "unbound"
             for n in positions}
    known = {a: positions[a] for a in anchors}
    rels = [(p, a, c) for p, a, c in _literals(_strings(ev.get("satisfied"))
                                             + _strings(ev.get("left_out"))) if p in OFFSETS]
    changed = True
    while changed:
        changed = False
        for pred, a, c in rels:
            dx, dy = OFFSETS[pred]
            if c in known and a not in known:
                known[a] = (known[c][0] + dx * width, known[c][1] + dy * width)
                changed = True
            elif a in known and c not in known:
                known[c] = (known[a][0] - dx * width, known[a][1] - dy * width)
                changed = True
    return roles, {n: p for n, p in known.items() if roles.get(n) == "free"}


class MindLogger:
    """Logs one cycle at a time, remembering the previous cycle for the differences."""

    def __init__(self, stream: rr.RecordingStream):
        self.stream = stream
        self.beliefs: set[str] = set()
        self.stack: list[str] | None = None  # None: nothing logged yet
        self.roles: dict[str, str] = {}

    def cycle(self, c: dict, blocks: list[dict], table: dict | None) -> None:
        self._beliefs(_strings(c.get("beliefs")))
        self._goal_stack(_strings(c.get("goal_stack")))
        positions = {b["name"]: (b["x"], b["y"]) for b in blocks}
        width = blocks[0]["width"] if blocks else 0.05
        for ev in c.get("events") or ():
            if isinstance(ev, dict) and ev.get("kind") in ("bindings", "grounded"):
                roles, targets = roles_and_targets(ev, positions, width)
                self._targets(targets, width, table)
                self._roles(roles)
        if not self.roles and positions:
            self._roles(dict.fromkeys(positions, "unbound"))

    def event(self, ev: Any) -> None:
        kind = str(ev.get("kind", "event")) if isinstance(ev, dict) else "event"
        self.stream.log("log/problem_solving",
                        rr.TextLog(event_line(ev), level=event_level(kind)),
                        rr.AnyValues(kind=kind, event=json.dumps(ev, sort_keys=True)))

    def _beliefs(self, now: list[str]) -> None:
        cur = set(now)
        added, removed = sorted(cur - self.beliefs), sorted(self.beliefs - cur)
        self.beliefs = cur
        lines = [f"**{len(cur)} beliefs**, {len(added)} added, {len(removed)} removed", ""]
        lines += [f"- **+** `{x}`" for x in added] + [f"- **-** ~~`{x}`~~" for x in removed]
        by_pred: dict[str, list[str]] = {}
        for x in sorted(cur):
            by_pred.setdefault(x.strip("( ").split(" ")[0], []).append(x)
        for pred, xs in by_pred.items():
            lines += ["", f"### {pred} ({len(xs)})", ""] + [f"- `{x}`" for x in xs]
        self.stream.log("mind/beliefs",
                        rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN),
                        rr.AnyValues(count=len(cur), added=pa.array(added, pa.string()),
                                     removed=pa.array(removed, pa.string())))
        for x in added:
            self.stream.log("log/beliefs", rr.TextLog(f"+ {x}", level="DEBUG"))
        for x in removed:
            self.stream.log("log/beliefs", rr.TextLog(f"- {x}", level="DEBUG"))

    def _goal_stack(self, stack: list[str]) -> None:
        if stack == self.stack:
            return
        old = self.stack or []
        nested = [f"{'  ' * i}- `{g}`" for i, g in enumerate(stack)] or ["(empty)"]
        self.stream.log("mind/goal_stack",
                        rr.TextDocument("\n".join(nested), media_type=rr.MediaType.MARKDOWN),
                        rr.AnyValues(depth=len(stack), top=stack[-1] if stack else ""))
        same = 0
        while same < min(len(stack), len(old)) and stack[same] == old[same]:
            same += 1
        if same < len(old):
            self.stream.log(goal_path(same), rr.Clear(recursive=True))
        for i in range(same, len(stack)):
            self.stream.log(goal_path(i), rr.AnyValues(goal=stack[i], depth=i))
        self.stack = stack

    def _roles(self, roles: dict[str, str]) -> None:
        for name, role in sorted(roles.items()):
            if self.roles.get(name) == role:
                continue
            self.stream.log(f"world/blocks/{name}",
                            rr.Boxes3D.from_fields(colors=[ROLE_COLORS[role]],
                                                   labels=[f"{name} ({role})"]),
                            rr.AnyValues(role=role))
        self.roles = dict(roles)

    def _targets(self, targets: dict[str, tuple[float, float]], width: float,
                 table: dict | None) -> None:
        z = (table or {}).get("height", 0.0) + 0.001
        names = sorted(targets)
        self.stream.log("world/targets", rr.Boxes3D(
            centers=[[targets[n][0], targets[n][1], z] for n in names],
            half_sizes=[[width / 2, width / 2, 0.001]] * len(names),
            colors=[TARGET_COLOR] * len(names), labels=[f"{n} target" for n in names],
            fill_mode="solid"))


def goal_path(depth: int) -> str:
    """``mind/goal_stack/g0/g1/.../g<depth>``."""
    return "mind/goal_stack/" + "/".join(f"g{i}" for i in range(depth + 1))
