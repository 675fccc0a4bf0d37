"""Recording overhead: episode wall time with recording on vs off, and bytes per run.

    python experiments/bench_recording.py [--sims kinematic mujoco] [--repeat 3] [--reference]
        [OVERRIDES]

For each sim: the same config run ``--repeat`` times with ``recording=off`` and with
``recording=default`` (run.rrd not derived), interleaved in this process, after one untimed
warm-up pair. Episode wall time is ``summary.json`` ``wall_clock.episode_s`` (the cognitive
cycles plus, when on, writing run.mcap); the ratio is the median of the per-pair on/off
ratios (each pair ran back to back, so load the machine shares with others cancels out), and
``cpu_ratio`` the same for the process's CPU time over the whole call (setup included, the
waits for a core left out); times are medians (and the best). ``rrd_s`` (deriving run.rrd
after the episode) and the file sizes come from one more run with run.rrd.

``--reference`` adds a third run to each pair, recorded through the reference path
(``experiments.recorder.FAST = False``: mcap's own Writer, ``json.dumps``, the Protobuf
classes; the same bytes, checked), for the before/after ratio in the same run.
"""

from __future__ import annotations

import argparse
import hashlib
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from experiments import pipeline, recorder, schema, spec  # noqa: E402


def bench(sim: str, repeat: int, overrides: list[str], progress=None,
          reference: bool = False) -> dict:
    """One untimed warm-up pair, then ``repeat`` interleaved off/on pairs (run.rrd not
    derived), then one run with run.rrd for its time and size. Medians, best, and the median
    per-pair ratios of episode wall time and of CPU time (setup, episode, writing run.mcap).

    ``progress(text)``, if given, is called after each pair."""
    specs = {mode: spec.make_spec(schema.compose([f"sim={sim}", f"recording={mode}", *overrides]))
             for mode in ("off", "default")}

    digests: dict[str, set[bytes]] = {"default": set(), "reference": set()}

    def execute(mode: str, rrd: bool = False) -> tuple[dict, float, dict[str, int]]:
        recorder.FAST = mode != "reference"
        with tempfile.TemporaryDirectory() as tmp:
            c0 = time.process_time()
            try:
                summary = pipeline.execute(specs["default" if mode == "reference" else mode],
                                           tmp, rrd=rrd)
            finally:
                recorder.FAST = True
            cpu = time.process_time() - c0
            if mode != "off" and not rrd:
                digests[mode].add(hashlib.sha256((Path(tmp) / "run.mcap").read_bytes()).digest())
            if not summary.get("success"):
                raise RuntimeError(f"{sim} episode ({mode}) did not succeed: "
                                   f"{summary.get('failure_reason')}")
            sizes = {f.name: f.stat().st_size for f in Path(tmp).glob("run.*")}
        return summary["wall_clock"], cpu, sizes

    for mode in specs:  # warm-up pair, untimed: imports, plans, caches (run.rrd's too)
        execute(mode, rrd=True)
    modes = [*specs, "reference"] if reference else list(specs)
    wall: dict[str, list[float]] = {m: [] for m in modes}
    cpu: dict[str, list[float]] = {m: [] for m in modes}
    for i in range(repeat):
        for mode in modes:
            wc, c, _ = execute(mode)
            wall[mode].append(wc["episode_s"])
            cpu[mode].append(c)
        if progress is not None:
            progress(f"{sim} pair {i + 1}/{repeat}: off {wall['off'][-1]:.3f} s, "
                     f"on {wall['default'][-1]:.3f} s (wall)")
    wc, _, sizes = execute("default", rrd=True)
    off, on = wall["off"], wall["default"]

    def ratio(d: dict[str, list[float]], on: str = "default") -> float:
        return statistics.median(b / a for a, b in zip(d["off"], d[on], strict=True))

    extra = {}
    if reference:
        if len(digests["default"] | digests["reference"]) != 1:
            raise RuntimeError(f"{sim}: the reference and the fast path wrote different bytes")
        extra = {"ref_on_s": statistics.median(wall["reference"]),
                 "ref_ratio": ratio(wall, "reference"), "ref_cpu_ratio": ratio(cpu, "reference")}
    return {**extra, "sim": sim, "repeat": repeat, "off_s": statistics.median(off),
            "on_s": statistics.median(on), "off_best_s": min(off), "on_best_s": min(on),
            "ratio": ratio(wall), "cpu_off_s": statistics.median(cpu["off"]),
            "cpu_on_s": statistics.median(cpu["default"]), "cpu_ratio": ratio(cpu),
            "rrd_s": wc["rrd_s"], "mcap_bytes": sizes.get("run.mcap", 0),
            "rrd_bytes": sizes.get("run.rrd", 0)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sims", nargs="+", default=["kinematic", "mujoco"])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--reference", action="store_true",
                    help="also time the reference recording path (same bytes), for before/after")
    ap.add_argument("overrides", nargs="*", help="extra Hydra overrides")
    args = ap.parse_args(argv)
    for sim in args.sims:
        try:
            r = bench(sim, args.repeat, args.overrides, reference=args.reference)
        except Exception as exc:  # noqa: BLE001 - report and go on to the next sim
            print(f"{sim}: skipped ({type(exc).__name__}: {exc})")
            continue
        print(f"{r['sim']}: episode off {r['off_s']:.3f} s, on {r['on_s']:.3f} s "
              f"(medians of {r['repeat']}; ratio {r['ratio']:.2f}, median per pair; CPU time "
              f"ratio {r['cpu_ratio']:.2f}, setup included); "
              f"run.rrd derived in {r['rrd_s']:.3f} s; "
              f"run.mcap {r['mcap_bytes']} B, run.rrd {r['rrd_bytes']} B")
        if "ref_ratio" in r:
            print(f"{r['sim']}: reference path (the same bytes) on {r['ref_on_s']:.3f} s, ratio "
                  f"{r['ref_ratio']:.2f} (CPU {r['ref_cpu_ratio']:.2f}); fast path ratio "
                  f"{r['ratio']:.2f} (CPU {r['cpu_ratio']:.2f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
