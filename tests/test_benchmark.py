"""The benchmark suite: one command gives the table, benchmark.json and the plots."""

from __future__ import annotations

import json
import math

import pytest

from experiments import benchmark
from tests.exp_helpers import run_cli


def test_slope_recovers_power_law_exponents():
    assert benchmark.slope([(n, 3 * n ** 2) for n in (5, 10, 40)]) == pytest.approx(2.0)
    assert benchmark.slope([(n, 0.5 * n) for n in (7, 100)]) == pytest.approx(1.0)
    assert benchmark.slope([(10, 1.0)]) is None
    # the extrapolation that ends a binding curve: a power law through the last two points
    assert benchmark._predict([(10, 1.0), (20, 4.0)], 40) == pytest.approx(16.0)
    assert benchmark._predict([(10, 2.0), (20, 1.0)], 40) == pytest.approx(1.0)


def test_bad_out_dir_is_one_error_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = run_cli("experiments/benchmark.py", "--quick", "--out", str(blocker / "sub"))
    assert r.returncode == 1
    assert r.stderr.strip().splitlines()[-1].startswith(f"error: --out {blocker / 'sub'}")
    assert "Traceback" not in r.stderr


def _positive(x) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and x > 0 and math.isfinite(x)


@pytest.mark.slow
def test_quick_suite_writes_json_table_and_plots(tmp_path):
    r = run_cli("experiments/benchmark.py", "--quick", "--out", str(tmp_path), timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    data = json.loads((tmp_path / "benchmark.json").read_text())
    assert data["quick"] is True
    m = data["machine"]
    assert m["python"].startswith("3.") and m["cpu_count"] >= 1
    assert m["versions"]["mujoco"] and m["versions"]["numpy"] and len(m["git_commit"]) == 40
    secs = data["sections"]
    assert set(secs) == set(benchmark.SECTIONS)
    for name, sec in secs.items():
        assert "error" not in sec, name
        assert _positive(sec["wall_s"]) and _positive(sec["memory"]["maxrss_mb"]), name
        assert sec["memory"]["work_mb"] >= 0

    inf = secs["inference"]["rows"]
    assert [row["blocks"] for row in inf] == sorted(row["blocks"] for row in inf)
    assert len(inf) >= 3
    for row in inf:
        assert _positive(row["letter_T_ms"]) and _positive(row["shipped_ms"])
        # every concept is a superset of the letter-T concepts: more beliefs
        assert row["shipped_beliefs"] > row["letter_T_beliefs"] > 0
    assert inf[-1]["shipped_beliefs"] > inf[0]["shipped_beliefs"]

    bnd = secs["bindings"]["rows"]
    assert {row["solver"] for row in bnd} == {"extended", "optimal"}
    assert len({row["letter"] for row in bnd}) >= 2
    for row in bnd:
        assert _positive(row["ms"]) and row["blocks"] >= row["cells"] and row["repeats"] >= 1
    ms = {(row["letter"], row["blocks"], row["solver"]): row["ms"] for row in bnd}
    assert secs["bindings"]["ratios"]
    for q in secs["bindings"]["ratios"]:
        p = (q["letter"], q["blocks"])
        assert q["optimal_over_extended"] == pytest.approx(ms[(*p, "optimal")] / ms[(*p, "extended")])

    eps = {row["solver"]: row for row in secs["episode"]["rows"]}
    assert eps["extended"]["moves"] == 3 and eps["original"]["moves"] == 9
    for row in eps.values():
        assert row["success"] and _positive(row["episodes_per_s"])
        assert row["episodes_per_s"] == pytest.approx(1e3 / row["ms"])

    mj = secs["mujoco"]
    assert len(mj["runs"]) == 1  # quick: one short episode
    med = mj["median"]
    assert med["sim_s"] > med["wall_s"] * 0.5 and med["rtf"] == pytest.approx(
        med["sim_s"] / med["wall_s"])
    assert all(_positive(med[f]) for f in ("physics_s", "ik_s", "cognition_s", "build_s", "cpu_s"))
    assert med["physics_s"] + med["ik_s"] + med["cognition_s"] < med["wall_s"]
    assert sum(mj["share_of_wall"].values()) == pytest.approx(1.0)
    # the split in CPU time: every part measured, together within the call's CPU time
    cpu = [med[f"cpu_{f}_s"] for f in ("physics", "ik", "cognition", "other")]
    assert all(_positive(c) for c in cpu) and sum(cpu) < med["cpu_s"]
    assert sum(mj["cpu_of_physics"].values()) == pytest.approx(sum(cpu[1:]) / cpu[0])
    # beside it, in the same minutes: without MuJoCo's sleeping, and the weld grasp
    awake, weld = mj["no_sleep_median"], mj["weld_median"]
    assert _positive(med["physics_us_per_step"]) and _positive(awake["physics_us_per_step"])
    assert awake["contacts_per_tick"] > 2 * med["contacts_per_tick"]  # resting blocks solved
    assert _positive(weld["physics_us_per_step"]) and _positive(weld["rtf"])
    assert {r["figure"] for r in mj["same_run"]} >= {"mujoco RTF", "mujoco physics [us/step]"}

    (rec,) = secs["recording"]["rows"]
    assert rec["sim"] == "kinematic"
    assert _positive(rec["ratio"]) and _positive(rec["off_s"]) and _positive(rec["on_s"])
    assert _positive(rec["cpu_ratio"]) and _positive(rec["cpu_on_s"])
    assert rec["mcap_bytes"] > 10_000 and rec["rrd_bytes"] > 0

    moves = {row["layout"]: row for row in secs["moves"]["letter_t"]}
    assert moves["partial_L"]["extended/none"] == 3
    assert moves["partial_L"]["original/none"] == "fail"

    for png in ("inference.png", "bindings.png"):
        assert png in data["plots"]
        head = (tmp_path / png).read_bytes()[:8]
        assert head == b"\x89PNG\r\n\x1a\n" and (tmp_path / png).stat().st_size > 10_000
    # the one table: printed, and kept in the JSON
    assert "| benchmark | case | result |" in r.stdout and data["table"] in r.stdout
    for label in ("inference per cycle", "binding selection, extended", "kinematic episode",
                  "MuJoCo episode", "recording, kinematic", "peak memory"):
        assert label in data["table"]
    assert "[mujoco] episode 1/1" in r.stderr  # progress goes to stderr
