"""Work with a recorded run: verify it, inspect a cycle, render a cycle, rebuild the .rrd.

    python experiments/replay.py RUN.mcap --verify         # re-execute and compare: exit 0/1
    python experiments/replay.py RUN.mcap --cycle K        # percepts, beliefs, goals, skill path
    python experiments/replay.py RUN.mcap --render K OUT.png   # MuJoCo state of cycle K, offscreen
    python experiments/replay.py RUN.mcap --rrd OUT.rrd    # the Rerun view, from the MCAP alone
    python experiments/replay.py RUN.mcap                  # what it holds; exit 1 if cut short

A truncated or damaged recording: one ``error:`` line saying where it ends (byte, cycle),
what is readable is shown or compared, and ``--verify`` exits 1.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from experiments import mcapio, pipeline  # noqa: E402
from experiments.recorder import DETERMINISTIC_TOPICS  # noqa: E402
from experiments.spec import KnowledgeFile, RunSpec, make_spec, resolve_knowledge  # noqa: E402
from icarus.errors import IcarusError  # noqa: E402


# -- rebuilding the spec ---------------------------------------------------------------------
def recorded_spec(rec: mcapio.Recording) -> RunSpec:
    """The run's spec from the recording: config and knowledge texts as recorded."""
    rec.check_version()
    config = rec.config()
    meta = rec.metadata.get("icarus.knowledge", {})
    names = json.loads(meta.get("files", "[]"))
    files = []
    for name in names:
        text = meta.get(f"file:{name}", "")
        digest = hashlib.sha256(text.encode()).hexdigest()
        try:
            path = resolve_knowledge([name])[0].path
        except IcarusError:
            path = ""
        files.append(KnowledgeFile(name, path, digest, text))
    data = dict(config, run_id=rec.metadata.get("icarus.run", {}).get("run_id"))
    spec = make_spec(data, knowledge=tuple(files))
    recorded_hash = rec.metadata.get("icarus.run", {}).get("config_hash")
    if recorded_hash and recorded_hash != spec.config_hash:
        raise mcapio.RecordingError(
            f"config hash of the recording ({recorded_hash[:12]}) differs from the one "
            f"recomputed here ({spec.config_hash[:12]}): hashing changed since it was made"
        )
    return spec


# -- verify ----------------------------------------------------------------------------------
def diff(a: Any, b: Any, path: str = "") -> tuple[str, Any, Any] | None:
    """The first differing field path, with both values (``None`` when equal)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return (f"{path}.{k}".lstrip("."), a.get(k, "<missing>"), b.get(k, "<missing>"))
            d = diff(a[k], b[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list) and isinstance(b, list):
        for i, (x, y) in enumerate(zip(a, b, strict=False)):
            d = diff(x, y, f"{path}[{i}]")
            if d:
                return d
        if len(a) != len(b):
            return (f"{path}.length".lstrip("."), len(a), len(b))
        return None
    if a != b or type(a) is not type(b):
        return (path.lstrip(".") or "<message>", a, b)
    return None


def verify(path: Path) -> tuple[int, str | None]:
    """(messages compared, first divergence as a line or ``None``). A truncated or damaged
    recording is compared as far as it is readable and never passes."""
    original = mcapio.read(path)
    spec = recorded_spec(original)
    if original.truncated:
        return _verify_prefix(original, spec, path)
    with tempfile.TemporaryDirectory(prefix="icarus-replay-") as tmp:
        pipeline.execute(spec, tmp, rrd=False)
        again = mcapio.read(Path(tmp) / pipeline.MCAP)
    a = [m for m in original.messages if m.topic in DETERMINISTIC_TOPICS]
    b = [m for m in again.messages if m.topic in DETERMINISTIC_TOPICS]
    cycle = 0
    for i, (x, y) in enumerate(zip(a, b, strict=False)):
        xj = x.decoded()  # JSON channels parsed, Foxglove Protobuf ones decoded to dicts
        if isinstance(xj, dict) and isinstance(xj.get("cycle"), int):
            cycle = xj["cycle"]
        if x.topic != y.topic:
            return i, f"message {i} (cycle {cycle}): channel {x.topic} recorded, {y.topic} replayed"
        d = diff(xj, y.decoded())
        if d is None and x.encoding == "protobuf" and x.data != y.data:  # e.g. -0.0 vs 0.0
            d = ("<protobuf bytes>", x.data.hex(), y.data.hex())
        if d is None and x.log_time != y.log_time:
            d = ("log_time", x.log_time, y.log_time)
        if d is not None:
            field, va, vb = d
            return i, (
                f"divergence at message {i}: cycle {cycle}, channel {x.topic}, field {field}: "
                f"recorded {json.dumps(va)}, replayed {json.dumps(vb)}"
            )
    if len(a) != len(b):
        return min(len(a), len(b)), (
            f"message count differs: recorded {len(a)}, replayed {len(b)} "
            f"(after cycle {cycle})"
        )
    ra, rb = original.metadata.get("icarus.result"), again.metadata.get("icarus.result")
    if ra != rb:
        d = diff(ra, rb) or ("icarus.result", ra, rb)
        return len(a), f"result metadata differs: field {d[0]}: recorded {d[1]}, replayed {d[2]}"
    return len(a), None


def _verify_prefix(original: mcapio.Recording, spec: RunSpec, path: Path) -> tuple[int, str]:
    """Re-execute and compare the readable messages of a truncated recording: an
    ``error:`` line saying where it ends and how the readable part compares."""
    with tempfile.TemporaryDirectory(prefix="icarus-replay-") as tmp:
        pipeline.execute(spec, tmp, rrd=False)
        again = mcapio.read(Path(tmp) / pipeline.MCAP)
    a = [m for m in original.messages if m.topic in DETERMINISTIC_TOPICS]
    b = [m for m in again.messages if m.topic in DETERMINISTIC_TOPICS]
    for i, (x, y) in enumerate(zip(a, b, strict=False)):
        if x.topic != y.topic or x.data != y.data or x.log_time != y.log_time:
            return i, (f"error: {path}: {original.cut_note()}; the readable part diverges from the "
                       f"re-execution at message {i} (channel {x.topic})")
    if len(a) > len(b):
        return len(b), (f"error: {path}: {original.cut_note()}; the re-execution has only {len(b)} of its "
                        f"{len(a)} messages")
    return len(a), (f"error: {path}: {original.cut_note()}; the {len(a)} readable messages match the "
                    f"re-execution (which has {len(b)})")


def overview(rec: mcapio.Recording, path: Path) -> str:
    """What a recording holds (or, cut short, what of it is readable)."""
    cycles = [m.json().get("cycle") for m in rec.topic("/icarus/cycle")]
    run = rec.metadata.get("icarus.run", {})
    lines = [f"{path}: run {run.get('run_id', '?')}, schema {run.get('schema_version', '?')}",
             f"  messages: {len(rec.messages)} on "
             f"{len({m.topic for m in rec.messages})} channels",
             f"  cycles: {cycles[0]}..{cycles[-1]}" if cycles else "  cycles: none"]
    try:
        c = rec.config()
        lines.append(f"  goal {c.get('goal')}, layout {c.get('layout', {}).get('name')}, "
                     f"solver {c.get('solver', {}).get('variant')}, "
                     f"sim {c.get('sim', {}).get('kind')}")
    except mcapio.RecordingError as exc:
        lines.append(f"  config: {exc}")
    result = rec.metadata.get("icarus.result")
    if result:
        lines.append("  result: " + json.dumps(result, sort_keys=True))
    lines.append(f"  incomplete: {rec.cut_note()}" if rec.truncated else "  complete")
    return "\n".join(lines)


# -- inspect and render ----------------------------------------------------------------------
def cycle_record(rec: mcapio.Recording, k: int) -> tuple[dict, int]:
    for m in rec.topic("/icarus/cycle"):
        c = m.json()
        if c.get("cycle") == k:
            return c, m.log_time
    ks = [m.json().get("cycle") for m in rec.topic("/icarus/cycle")]
    span = f"cycles {ks[0]}..{ks[-1]}" if ks else "no cycles"
    raise mcapio.RecordingError(f"no cycle {k} in this recording ({span})")


def show_cycle(rec: mcapio.Recording, k: int) -> str:
    c, _ = cycle_record(rec, k)

    def block(title: str, items: Any) -> list[str]:
        if not items:
            return [f"{title}: (none)"]
        if not isinstance(items, list):
            items = [items]
        return [f"{title}:"] + [f"  {x if isinstance(x, str) else json.dumps(x)}" for x in items]

    lines = [f"cycle {k}  sim_time {c.get('sim_time')}  moves {c.get('moves')}"]
    lines += block("percepts", c.get("percepts"))
    lines += block("beliefs", c.get("beliefs"))
    lines += block("goal stack", c.get("goal_stack"))
    lines += block("skill path", c.get("skill_path"))
    if c.get("impasse"):
        lines += block("impasse", c.get("impasse"))
    return "\n".join(lines)


def state_at_cycle(rec: mcapio.Recording, k: int) -> list[float]:
    """The last recorded MuJoCo state at or before cycle ``k``'s time."""
    _, t = cycle_record(rec, k)
    best = None
    for m in rec.topic("/mujoco/state"):
        if m.log_time <= t:
            best = m
        else:
            break
    if best is None:
        raise mcapio.RecordingError("this recording has no MuJoCo states (a kinematic run?)")
    return best.json()["state"]


def render(rec: mcapio.Recording, k: int, out: Path, width: int, height: int) -> None:
    import numpy as np

    spec = recorded_spec(rec)
    if spec.config["sim"]["kind"] != "mujoco":
        raise mcapio.RecordingError("--render needs a MuJoCo run (sim=mujoco)")
    world = pipeline.build_world(spec, pipeline.build_layout(spec))
    world.restore_state(np.asarray(state_at_cycle(rec, k), dtype=float))
    world.render(str(out), width, height)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Verify, inspect or convert a recorded run.")
    ap.add_argument("mcap", type=Path)
    g = ap.add_mutually_exclusive_group()  # none: what the recording holds
    g.add_argument("--verify", action="store_true", help="re-execute and compare messages")
    g.add_argument("--cycle", type=int, metavar="K", help="print cycle K")
    g.add_argument("--render", nargs=2, metavar=("K", "OUT.png"), help="render cycle K")
    g.add_argument("--rrd", type=Path, metavar="OUT.rrd", help="write the Rerun recording")
    ap.add_argument("--size", nargs=2, type=int, default=(640, 480), metavar=("W", "H"))
    args = ap.parse_args(argv)
    try:
        if not (args.verify or args.cycle is not None or args.render or args.rrd):
            rec = mcapio.read(args.mcap)
            print(overview(rec, args.mcap))
            if rec.truncated:
                print(f"error: {args.mcap}: {rec.cut_note()}", file=sys.stderr)
                return 1
            return 0
        if args.verify:
            n, divergence = verify(args.mcap)
            if divergence:
                print(divergence, file=sys.stderr if divergence.startswith("error:") else sys.stdout)
                return 1
            print(f"identical: {n} messages compared")
            return 0
        if args.rrd:
            from experiments.rrd import mcap_to_rrd

            print(mcap_to_rrd(args.mcap, args.rrd))
            return 0
        rec = mcapio.read(args.mcap)
        if rec.truncated:
            print(f"warning: {args.mcap}: {rec.cut_note()}", file=sys.stderr)
        if args.cycle is not None:
            print(show_cycle(rec, args.cycle))
            return 0
        k, out = int(args.render[0]), Path(args.render[1])
        render(rec, k, out, *args.size)
        print(out)
        return 0
    except IcarusError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except (OSError, ValueError) as exc:  # unreadable file, a payload that is not JSON
        print(f"error: {args.mcap}: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
