"""Recording overhead: episode wall time with recording on vs off, and bytes per run.

    python experiments/bench_recording.py [--sims kinematic mujoco] [--repeat 3] [OVERRIDES]

For each sim: the same config run ``--repeat`` times with ``recording=off`` and with
``recording=default``, interleaved in this process, after one untimed warm-up pair. Episode
wall time is ``summary.json`` ``wall_clock.episode_s`` (the cognitive cycles plus, when on,
writing run.mcap); the ratio is the median of the per-pair on/off ratios (each pair ran back
to back, so load the machine shares with others cancels out), times are medians (and the
best); ``rrd_s`` (deriving run.rrd after the episode) and the file sizes are reported apart.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from hydra import compose, initialize_config_dir  # noqa: E402

from experiments import pipeline, schema, spec  # noqa: E402


def bench(sim: str, repeat: int, overrides: list[str], progress=None) -> dict:
    """One untimed warm-up pair, then ``repeat`` interleaved off/on pairs; medians, best,
    and the median per-pair ratio.

    ``progress(text)``, if given, is called after each pair."""
    schema.register()
    specs = {}
    for mode in ("off", "default"):
        with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
            cfg = compose("config", overrides=[f"sim={sim}", f"recording={mode}", *overrides])
        specs[mode] = spec.make_spec(cfg)
    for s in specs.values():  # warm-up pair, untimed: imports, plans, caches
        with tempfile.TemporaryDirectory() as tmp:
            pipeline.execute(s, tmp)
    times: dict[str, list[float]] = {"off": [], "default": []}
    rrd_s: list[float] = []
    sizes: dict[str, list[int]] = {"run.mcap": [], "run.rrd": []}
    for i in range(repeat):
        for mode, s in specs.items():
            with tempfile.TemporaryDirectory() as tmp:
                summary = pipeline.execute(s, tmp)
                if not summary.get("success"):
                    raise RuntimeError(f"{sim} episode ({mode}) did not succeed: "
                                       f"{summary.get('failure_reason')}")
                wc = summary["wall_clock"]
                times[mode].append(wc["episode_s"])
                if mode == "default":
                    rrd_s.append(wc["rrd_s"])
                    for name in sizes:
                        f = Path(tmp) / name
                        sizes[name].append(f.stat().st_size if f.exists() else 0)
        if progress is not None:
            progress(f"{sim} pair {i + 1}/{repeat}: off {times['off'][-1]:.3f} s, "
                     f"on {times['default'][-1]:.3f} s")
    off, on = times["off"], times["default"]
    return {"sim": sim, "repeat": repeat, "off_s": statistics.median(off),
            "on_s": statistics.median(on), "off_best_s": min(off), "on_best_s": min(on),
            "ratio": statistics.median(b / a for a, b in zip(off, on, strict=True)),
            "rrd_s": statistics.median(rrd_s),
            "mcap_bytes": int(statistics.median(sizes["run.mcap"])),
            "rrd_bytes": int(statistics.median(sizes["run.rrd"]))}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sims", nargs="+", default=["kinematic", "mujoco"])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("overrides", nargs="*", help="extra Hydra overrides")
    args = ap.parse_args(argv)
    for sim in args.sims:
        try:
            r = bench(sim, args.repeat, args.overrides)
        except Exception as exc:  # noqa: BLE001 - report and go on to the next sim
            print(f"{sim}: skipped ({type(exc).__name__}: {exc})")
            continue
        print(f"{r['sim']}: episode off {r['off_s']:.3f} s, on {r['on_s']:.3f} s "
              f"(medians of {r['repeat']}; ratio {r['ratio']:.2f}, median per pair); "
              f"run.rrd derived in {r['rrd_s']:.3f} s; "
              f"run.mcap {r['mcap_bytes']} B, run.rrd {r['rrd_bytes']} B")
    return 0


if __name__ == "__main__":
    sys.exit(main())
