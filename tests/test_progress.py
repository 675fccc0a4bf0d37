"""A run you can follow: live lines per move and event on stderr, a short summary at the end,
``quiet=true`` and ``json=true`` (experiments/progress.py, experiments/entry.py)."""

from __future__ import annotations

import io
import json
import re
from pathlib import Path

import pytest

from experiments import progress
from tests.exp_helpers import execute, run_cli, run_clis

KIN = ["experiments/run.py", "layout=partial_L", "sim=kinematic"]
LINE = re.compile(r"cycle \d+  t=\d+\.\ds  \S")


def _lines(records, **kw) -> list[str]:
    out = io.StringIO()
    p = progress.Progress(out, **kw)
    for r in records:
        p(r)
    p.close()
    return out.getvalue().splitlines()


@pytest.fixture(scope="module")
def kin_records(tmp_path_factory) -> list[dict]:
    recs: list[dict] = []
    execute(tmp_path_factory.mktemp("kin"), ["sim=kinematic", "layout=partial_L"],
            on_cycle=recs.append, record=False)
    return recs


def test_lines_of_a_kinematic_run(kin_records):
    lines = _lines(kin_records)
    assert all(LINE.match(x) for x in lines), lines
    moves = [x for x in lines if "  move " in x]
    assert moves == [
        "cycle 3  t=0.2s  move 1: b5 to (0.05, 0.10) [next-on-x-axis b5 b2]",
        "cycle 5  t=0.4s  move 2: b6 to (0.00, -0.05) [next-on-y-axis b4 b6]",
        "cycle 7  t=0.6s  move 3: b7 to (0.00, -0.10) [next-on-y-axis b6 b7]",
    ]
    assert lines[0] == "cycle 1  t=0.0s  impasse on (letter-t ?b1 ?b2 ?b3 ?b4 ?b5 ?b6 ?b7)"
    assert lines[1] == "cycle 1  t=0.0s  bindings chosen: anchors b1 b2 b3 b4, free b5 b6 b7"
    assert "learned skill (letter-t ?block1 ?block2 ?block3 ?block4 ?block5 ?block6 ?block7)" \
        in lines[-2]
    assert lines[-1] == "cycle 7  t=0.6s  goal achieved"
    assert len(lines) == 7  # nothing for grasps, pushes, subgoals


def test_no_line_per_cycle_at_mujoco_rate(kin_records):
    """MuJoCo runs ~100 cycles, most waiting on an action: the same lines as the kinematic
    run, not one per cycle."""
    slow, cycle = [], 0
    for r in kin_records:
        cycle += 1
        slow.append(dict(r, cycle=cycle, sim_time=cycle * 0.1))
        for _ in range(10):  # waiting on the action: no events, no actions
            cycle += 1
            slow.append(dict(r, cycle=cycle, sim_time=cycle * 0.1, events=[], actions=[],
                             impasse=None, done=False,
                             action_status={"action": "x", "status": "ongoing", "reason": ""}))
    slow = slow[: -10]
    lines = _lines(slow)
    strip = [x.split("  ", 2)[2] for x in lines]
    assert strip == [x.split("  ", 2)[2] for x in _lines(kin_records)]
    assert len(lines) == 7 < len(slow) // 5
    assert "cycle 67  t=6.7s  move 3" in lines[-3]  # sim time rounded


def test_failures_retries_faults_and_repeats():
    act = "(*release b5 0.0500001 0.1 0.775 placetype-table)"
    recs = [
        {"cycle": 1, "sim_time": 0.0, "moves": 0, "actions": [act],
         "goal_stack": ["(letter-t ?a)", "(next-on-x-axis b5 b2)"],
         "events": [{"kind": "fault", "fault": "push", "block": "b5", "to": [0.3, -0.0001]}]},
        {"cycle": 2, "sim_time": 0.1, "moves": 0, "events": [
            {"kind": "action-failed", "action": act, "reason": "slipped"}]},
        *({"cycle": c, "sim_time": c / 10, "moves": 0, "events": [
            {"kind": "impasse", "goal": "(on b1 b2)"}]} for c in range(3, 7)),
        {"cycle": 7, "sim_time": 0.7, "moves": 0, "events": [
            {"kind": "action-failed", "action": act.replace("0.0500001", "0.051"), "reason": "x"},
            {"kind": "retry-limit", "action": act, "attempts": 2}]},
        {"cycle": 8, "sim_time": 0.8, "moves": 0, "done": True, "success": False,
         "failure_reason": "action retry limit", "events": []},
    ]
    lines = _lines(recs)
    assert lines == [
        "cycle 1  t=0.0s  fault injected: push b5 to (0.30, 0.00)",
        f"cycle 2  t=0.1s  action failed: {act}: slipped (retry 1)",
        "cycle 3  t=0.3s  impasse on (on b1 b2)",
        "  (the line above 3 more times, to cycle 6)",
        "cycle 7  t=0.7s  action failed: (*release b5 0.051 0.1 0.775 placetype-table): x "
        "(no retry)",
        f"cycle 7  t=0.7s  giving up: {act} failed 2 times",
        "cycle 8  t=0.8s  stopped without the goal: action retry limit",
    ]


def test_move_words():
    assert progress.action_words("(*release b5 0.05 0.1 0.7749 placetype-table)") == \
        "b5 to (0.05, 0.10)"
    assert progress.action_words("(*release b7 -0.0001 -0.1003 0.77 t)") == "b7 to (0.00, -0.10)"
    assert progress.action_words("(*deliver p1 depot)") == "(*deliver p1 depot)"
    assert progress.action_words("(*put b1 nan inf)") == "(*put b1 nan inf)"
    assert progress.skill_head("((letter-t ?b1 ?b2)\n :percepts ((block ?b1)))") == \
        "(letter-t ?b1 ?b2)"


def test_hostile_text_and_records_never_stop_a_run():
    """Names from user files: one printable, bounded line; a record of the wrong shape or a
    closed stream: no exception (the live lines never end a run)."""
    evil = "(on \x1b[2J\x07b1 " + "x" * 5000 + ")"
    (line,) = _lines([{"cycle": 1, "sim_time": 0.0, "events": [{"kind": "impasse",
                                                              "goal": evil}]}])
    assert line.isprintable() and "\\x1b" in line and len(line) < progress.MAX_LINE + 30
    weird = [{"cycle": 1, "events": "junk", "moves": "3", "goal_stack": 5},
             {"cycle": 2, "events": [{"kind": "bindings", "chosen": 5}, {"kind": "fault"}, 7]},
             object(), {"cycle": 4, "events": [{"kind": "impasse", "goal": "(a)"}]}]
    lines = _lines(weird)
    assert lines[:2] == ["cycle 2  t=?  bindings chosen: anchors none, free none",
                         "cycle 2  t=?  fault injected: fault ?"]
    assert lines[2].startswith("cycle ?  t=?  (no more live lines: unexpected cycle record")
    assert len(lines) == 3  # nothing after that

    class Closed(io.StringIO):
        def write(self, s):
            raise BrokenPipeError(32, "Broken pipe")

    p = progress.Progress(Closed())
    p({"cycle": 1, "sim_time": 0.0, "events": [{"kind": "impasse", "goal": "(a)"}]})
    assert p.broken


def test_record_objects_are_read_through_to_json(kin_records):
    class Rec:
        def __init__(self, d):
            self.d = d

        def to_json(self):
            return self.d

    assert _lines(Rec(r) for r in kin_records) == _lines(kin_records)


def test_summary_text_rounds_and_says_what_is_missing(tmp_path):
    s = {"run_id": "r", "layout": "partial_L", "solver": "extended", "sim": "mujoco",
         "goal": "(letter-t ?b1)", "success": False, "moves": 2, "cycles": 600,
         "problem_solving_cycles": 4, "sim_time": 34.4999999999962, "end": "limit",
         "end_cause": "max-cycles", "failure_reason": "max_cycles (600) reached",
         "wall_clock": {"total_s": 12.345}, "files": []}
    text = progress.summary_text(s, tmp_path / "r")
    assert "limit (max-cycles): max_cycles (600) reached: 2 moves, 600 cycles (4 problem-" \
           "solving), sim time 34.5 s, wall time 12.3 s" in text
    assert "no recording" in text and "--spawn" not in text and "rerun" not in text
    text = progress.summary_text(dict(s, files=["run.mcap"]), tmp_path / "r")
    assert "--spawn" in text and "--verify" in text and "run.rrd" not in text


def _stderr_lines(r) -> list[str]:
    return [x for x in r.stderr.splitlines() if x.strip()]


def test_cli_live_lines_summary_quiet_and_json(tmp_path):
    loud, quiet, as_json = run_clis([
        [*KIN, f"output_root={tmp_path / 'a'}"],
        [*KIN, f"output_root={tmp_path / 'b'}", "quiet=true"],
        [*KIN, f"output_root={tmp_path / 'c'}", "json=true", "quiet=true"],
    ])
    for r in (loud, quiet, as_json):
        assert r.returncode == 0, r.stdout + r.stderr
    # while it runs: one line per move and event on stderr, no per-cycle lines
    err = _stderr_lines(loud)
    assert all(LINE.match(x) for x in err), err
    assert [x.split("  ")[2].split(":")[0] for x in err if "  move " in x] == \
        ["move 1", "move 2", "move 3"]
    assert err[-1].endswith("goal achieved") and len(err) == 7
    # the end: a short summary for people on stdout, not the JSON
    out = loud.stdout.splitlines()
    (run_dir,) = (tmp_path / "a").iterdir()
    assert out[0] == f"recorded: {run_dir}"
    assert "success (goal-achieved): 3 moves, 7 cycles (" in out[2] and "sim time 0.6 s" in out[2]
    assert re.search(r"wall time \d+\.\d s$", out[2]), out[2]
    assert any(x.strip().endswith(f"rerun {run_dir / 'run.rrd'}") for x in out), out
    for flag in ("--spawn", "--serve-web", "--verify"):
        assert any(f"replay.py {run_dir} {flag}" in x for x in out), (flag, out)
    assert "{" not in loud.stdout and len(out) < 12
    # quiet: only the summary
    q = quiet.stdout.splitlines()
    assert quiet.stderr.strip() == "" and q[0].startswith("recorded: ") and len(q) == len(out)
    assert q[2].split(", wall")[0] == out[2].split(", wall")[0]
    # json: the summary.json on stdout, parseable
    data = json.loads(as_json.stdout)
    assert as_json.stderr.strip() == ""
    run_c = Path(data.pop("run_dir"))
    assert data == json.loads((run_c / "summary.json").read_text())
    assert data["success"] is True and data["moves"] == 3
    # neither changes the run: same folder name (config hash) and the same run.mcap bytes
    assert {p.name for p in (tmp_path / "b").iterdir()} == {run_dir.name} == {run_c.name}
    mcaps = [(tmp_path / d / run_dir.name / "run.mcap").read_bytes() for d in "abc"]
    assert mcaps[0] == mcaps[1] == mcaps[2]


def test_cli_json_of_a_skipped_run(tmp_path):
    args = [*KIN, "recording=off", f"output_root={tmp_path}", "quiet=true"]
    assert run_cli(*args).returncode == 0
    r = run_cli(*args, "json=true")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["skipped"] is True and data["complete"] is True
    r = run_cli(*args)
    assert r.stdout.startswith("skipped (already complete): ") and "no recording" in r.stdout
    assert "(when recorded)" in r.stdout


@pytest.mark.slow
def test_cli_mujoco_run_lines(tmp_path):
    """~80 cycles, most of them waiting on an action: a handful of lines."""
    r = run_cli("experiments/run.py", "layout=partial_L", "recording.rrd=false",
                f"output_root={tmp_path}")
    assert r.returncode == 0, r.stderr
    err = _stderr_lines(r)
    assert all(LINE.match(x) for x in err) and len(err) == 7, err
    assert sum("  move " in x for x in err) == 3
    assert "sim time 39.5 s" in r.stdout and "--spawn" in r.stdout
