"""``python -m icarus run``: a domain run with no glue but its world (issue 12, item 7).
Bad input of every kind is one ``error:`` line and exit status 1, never a traceback."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from domains.stacking import KNOWLEDGE as STACKING
from icarus.__main__ import main
from icarus.env import ActionStatus, Percept, Status
from tests.core_helpers import ROOT

WORLD = "domains.stacking.world:StackingWorld"


class EchoWorld:
    """Records its keyword arguments as percepts: ``(arg NAME value V kind K)``."""

    def __init__(self, **kwargs):
        self.kwargs = kwargs

    def percepts(self):
        return tuple(Percept("arg", k, (("value", v), ("kind", type(v).__name__)))
                     for k, v in sorted(self.kwargs.items()))

    def start(self, action):
        pass

    def status(self):
        return ActionStatus(None, Status.IDLE)

    def advance(self):
        pass

    @property
    def sim_time(self):
        return 0.0


class BrokenWorld(EchoWorld):
    def percepts(self):
        raise RuntimeError("sensor on fire")


def cli(capsys, *argv):
    code = main(["run", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def test_sussman_run_prints_the_summary(capsys):
    code, out, err = cli(capsys, STACKING, "--world", WORLD, "--world-arg", "stacks=a c; b",
                         "--goal", "((on a b) (on b c))")
    assert code == 0 and err == ""
    s = json.loads(out)
    assert s["success"] and s["end"] == "success" and s["end_cause"] == "goal-achieved"
    assert s["actions"][0] == "(*unstack c a)" and s["actions_succeeded"] == len(s["actions"])
    assert s["goals"] == [{"goal": "(on a b)", "holds": True}, {"goal": "(on b c)", "holds": True}]
    assert s["problem_solving_cycles"] > 0 and s["learned_skills"]
    assert s["cycles"] == len(s["actions"]) + 1 and s["world_args"] == {"stacks": "a c; b"}


def test_negated_goal_and_failure_exit_status(capsys):
    code, out, _ = cli(capsys, STACKING, "--world", WORLD, "--world-arg", "stacks=a c d; b",
                       "--goal", "((not (on ?any a)))", "--solver", "original")
    assert code == 0 and json.loads(out)["goals"] == [{"goal": "(not (on ?any a))", "holds": True}]
    code, out, _ = cli(capsys, STACKING, "--world", WORLD, "--goal", "((on a b) (on b c))",
                       "--max-cycles", "2")
    s = json.loads(out)
    assert code == 1 and not s["success"] and s["end_cause"] == "max-cycles" and s["cycles"] == 2


def test_world_args_are_typed(capsys, tmp_path):
    k = tmp_path / "k.lisp"
    k.write_text("(create-concepts ((kind ?a ?k) :percepts ((arg ?a kind ?k))))")
    code, out, _ = cli(capsys, k, "--world", "tests.test_icarus_run:EchoWorld",
                       "--world-arg", "n=3", "--world-arg", "x=-2.5", "--world-arg", "s=pegc",
                       "--world-arg", "big=1e999", "--world-arg", "e=", "--goal",
                       "((kind n int) (kind x float) (kind s str) (kind big str) (kind e str))")
    s = json.loads(out)
    assert code == 0 and s["world_args"] == {"n": 3, "x": -2.5, "s": "pegc", "big": "1e999",
                                             "e": ""}


def test_record_writes_the_summary_and_learned_skills(capsys, tmp_path):
    out_dir = tmp_path / "a" / "run"
    code, out, _ = cli(capsys, STACKING, "--world", WORLD, "--goal", "((on a b) (on b c))",
                       "--record", out_dir)
    assert code == 0
    assert sorted(p.name for p in out_dir.iterdir()) == ["learned_skills.lisp", "summary.json"]
    assert json.loads((out_dir / "summary.json").read_text()) == json.loads(out)
    learned = out_dir / "learned_skills.lisp"
    code, out, _ = cli(capsys, STACKING, learned, "--world", WORLD, "--goal",
                       "((on a b) (on b c))")
    assert code == 0 and json.loads(out)["problem_solving_cycles"] == 0


@pytest.mark.parametrize("argv, expected", [
    (["--world", "nosuch_mod_x:W"], "no module named 'nosuch_mod_x'"),
    (["--world", "domains.stacking.world:Nope"], "has no class 'Nope'"),
    (["--world", "domains.stacking.world"], "expected MODULE:CLASS"),
    (["--world", "os.path:join"], "has no class 'join'"),
    (["--world", "../evil:X"], "expected MODULE:CLASS"),
    (["--world", "tests.test_icarus_run:CLASS_OF_NOTHING"], "has no class"),
    (["--world", WORLD, "--world-arg", "stacks"], "expected KEY=VALUE"),
    (["--world", WORLD, "--world-arg", "1x=2"], "expected KEY=VALUE"),
    (["--world", WORLD, "--world-arg", "a=1", "--world-arg", "a=2"], "a given twice"),
    (["--world", WORLD, "--world-arg", "colour=3", "--goal", "(on a b)"],
     "unexpected keyword argument 'colour'"),
    (["--world", WORLD, "--world-arg", "stacks=a a", "--goal", "(on a b)"],
     "appears twice"),
    (["--world", WORLD, "--goal", "(on a"], "--goal:1:"),
    (["--world", WORLD, "--goal", "(onn a b)"], "unknown concept (onn ...)"),
    (["--world", WORLD, "--goal", "((on a b) x)"], "expected a problem"),
    (["--world", WORLD, "--goal", "(on a b)", "--max-cycles", "0"], "expected 1..1000000"),
    (["--world", WORLD, "--goal", "(on a b)", "--solver", "best"], "invalid choice"),
    (["--goal", "(on a b)"], "required: --world"),
    (["--world", "icarus.env:Percept", "--goal", "(on a b)"], "building the world raised"),
    (["--world", "tests.test_icarus_run:BrokenWorld", "--goal", "(on a b)"],
     "the run raised RuntimeError: sensor on fire"),
    (["--world", WORLD], "no goal"),
])
def test_bad_input_is_one_error_line(capsys, argv, expected):
    code, out, err = cli_exit(capsys, STACKING, *argv)
    assert code == 1 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and expected in lines[0], err


def cli_exit(capsys, *argv):
    try:
        return cli(capsys, *argv)
    except SystemExit as exc:  # argparse's own errors
        out, err = capsys.readouterr()
        return exc.code, out, err


def test_bad_knowledge_and_record_dir(capsys, tmp_path):
    bad = tmp_path / "bad.lisp"
    bad.write_text("(create-skills ((s ?x) :effects ((nope ?x)) :action (*go ?x)))")
    code, _, err = cli_exit(capsys, bad, "--world", WORLD, "--goal", "(on a b)")
    assert code == 1 and err.startswith(f"error: {bad}:1:") and "unknown concept" in err
    f = tmp_path / "file"
    f.write_text("x")
    code, _, err = cli_exit(capsys, STACKING, "--world", WORLD, "--goal", "(on a b)",
                            "--record", f)
    assert code == 1 and "is not a directory" in err and f.read_text() == "x"
    link = tmp_path / "d"
    link.mkdir()
    (link / "summary.json").symlink_to(f)
    code, _, err = cli_exit(capsys, STACKING, "--world", WORLD, "--goal", "(on a b)",
                            "--record", link)
    assert code == 1 and "not a regular file" in err and f.read_text() == "x"


def test_world_module_that_raises_on_import(capsys, tmp_path, monkeypatch):
    (tmp_path / "boom_world_mod.py").write_text("raise ValueError('no world today')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    code, _, err = cli_exit(capsys, STACKING, "--world", "boom_world_mod:W", "--goal",
                            "(on a b)")
    assert code == 1 and "raised ValueError: no world today" in err


def test_help_and_exit_codes_through_python_m():
    py = [sys.executable, "-m", "icarus"]
    for args in (["--help"], ["run", "--help"], ["check", "--help"]):
        r = subprocess.run(py + args, capture_output=True, text=True, cwd=ROOT, timeout=60)
        assert r.returncode == 0 and r.stdout.startswith("usage: python -m icarus")
    r = subprocess.run(py + ["run", "--help"], capture_output=True, text=True, cwd=ROOT)
    assert "--world MODULE:CLASS" in r.stdout and "code you trust" in r.stdout
    r = subprocess.run(py + ["run", str(STACKING), "--world", "nope:X", "--goal", "(on a b)"],
                       capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert r.returncode == 1 and r.stdout == "" and "Traceback" not in r.stderr
    assert r.stderr.count("\n") == 1 and r.stderr.startswith("error: ")
