"""Bad inputs at the command line: one error line naming the file and place, exit 1, no
traceback, nothing recorded."""

import subprocess
import sys

import pytest

from tests.core_helpers import ROOT

CASES = {
    "broken": ("name: broken\nblocks:\n  - {name: b1, x: 0.0, y: 0.0\n",
               "broken.yaml:4:1: invalid YAML"),
    "offt": ("name: offt\nblocks:\n  - {name: b1, x: 0.9, y: 0.0}\n",
             "block b1 at (0.9, 0.0) is off the table"),
    "lap": ("name: lap\nblocks:\n  - {name: b1, x: 0.0, y: 0.0}\n  - {name: b2, x: 0.02, y: 0.0}\n",
            "block b2 at (0.02, 0.0) overlaps block b1"),
    "noy": ("name: noy\nblocks:\n  - {name: b1, x: 0.0}\n", "blocks[0].y: missing value"),
}


def run(tmp_path, *args):
    return subprocess.run(
        [sys.executable, str(ROOT / "experiments/run.py"), "sim=kinematic",
         f"output_root={tmp_path / 'rec'}", *args],
        capture_output=True, text=True, cwd=ROOT, timeout=120)


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_layout_file(tmp_path, name):
    """A layout from the search path with a syntax error, a block off the table, two blocks
    overlapping, a block without y."""
    text, needle = CASES[name]
    (tmp_path / "conf" / "layout").mkdir(parents=True)
    (tmp_path / "conf" / "layout" / f"{name}.yaml").write_text(text)
    r = run(tmp_path, f"hydra.searchpath=[file://{tmp_path / 'conf'}]", f"layout={name}")
    out = r.stdout + r.stderr
    assert r.returncode == 1, out
    assert "Traceback" not in out and needle in out and f"{name}.yaml" in out
    assert not (tmp_path / "rec").exists() or not any((tmp_path / "rec").rglob("run.mcap"))


@pytest.mark.parametrize("args,needle", [
    (["goal=(letter-q ?a)"], "unknown concept 'letter-q'"),
    (["goal=(letter-t ?a"], "<config goal>:1:"),
    (["max_cycles=0"], "max_cycles must be at least 1"),
])
def test_bad_goal_or_setting(tmp_path, args, needle):
    """A goal naming no concept, a goal that does not parse, a nonsensical setting."""
    r = run(tmp_path, *args)
    out = r.stdout + r.stderr
    assert r.returncode == 1 and needle in out and "Traceback" not in out, out


def test_bad_knowledge_file_by_absolute_path(tmp_path):
    """A knowledge file with a syntax error: its file:line:col."""
    bad = tmp_path / "bad.lisp"
    bad.write_text("(create-concepts\n ((c ?x) :percepts ((o ?x))\n")
    r = run(tmp_path, f"knowledge.files=[blocks.lisp,moves.lisp,letters.lisp,{bad}]")
    out = r.stdout + r.stderr
    assert r.returncode == 1 and f"{bad}:3:1" in out and "Traceback" not in out, out


def test_layout_by_absolute_path(tmp_path):
    """layout=/abs/file.yaml works with no code change (and a missing file is one error)."""
    lay = tmp_path / "my_line.yaml"
    lay.write_text("name: my_line\nblocks:\n" + "".join(
        f"  - {{name: b{i}, x: {x}, y: 0.0}}\n" for i, x in enumerate((0.0, 0.05, 0.2, 0.3, 0.4), 1)))
    r = run(tmp_path, f"layout={lay}", "goal=(letter-i ?a ?b ?c ?d ?e)", "json=true")
    assert r.returncode == 0, r.stdout + r.stderr
    assert '"layout": "my_line"' in r.stdout and '"success": true' in r.stdout
    r = run(tmp_path, f"layout={tmp_path / 'missing.yaml'}")
    assert r.returncode == 1 and "not found" in r.stderr and "Traceback" not in r.stderr


def test_group_option_that_reads_as_a_number(tmp_path):
    """``layout=nan`` / ``layout=1``: Hydra would parse the option as a float or int and
    fail with a traceback; run.py quotes it, so it is an unknown option listing the valid
    ones (and a layout file named nan.yaml is found)."""
    (tmp_path / "conf" / "layout").mkdir(parents=True)
    (tmp_path / "conf" / "layout" / "nan.yaml").write_text(
        "name: nan\nblocks:\n  - {name: b1, x: .nan, y: 0.0}\n")
    sp = f"hydra.searchpath=[file://{tmp_path / 'conf'}]"
    for opt, needle in (("1", "Could not find 'layout/1'"),
                        ("nan", "block b1: x must be a number, got nan")):
        r = run(tmp_path, sp, f"layout={opt}")
        out = r.stdout + r.stderr
        assert r.returncode == 1 and needle in out and "Traceback" not in out, out
        assert "partial_L" in out or opt == "nan", out
