"""Bad layouts, goals the layout cannot hold, and configs that try to name code: an error
naming the block (or the layout and the goal) before any world is built, nothing recorded."""

from __future__ import annotations

import math
import os

import pytest

from domains.blocks.layout import LayoutError, Table, check_goal_blocks, from_mapping, random_layout
from icarus.knowledge import parse_goal
from tests.core_helpers import LETTERS, ROOT, T_GOAL, blocks, knowledge, letter_goal
from tests.exp_helpers import compose_cfg, run_clis


def lay(*entries, **extra):
    return {"name": "bad", "blocks": list(entries), **extra}


@pytest.mark.parametrize("data,needle", [
    (lay({"name": "a", "x": 0.0, "y": 0.0}, {"name": "b", "x": 0.03, "y": 0.01}),
     "block b at (0.03, 0.01) overlaps block a"),
    (lay({"name": "a", "x": 0.59, "y": 0.0}), "block a at (0.59, 0.0) is off the table"),
    (lay({"name": "a", "x": 0.0, "y": -0.4}), "block a at (0.0, -0.4) is off the table"),
    (lay({"name": "a", "x": math.nan, "y": 0.0}), "block a: x must be a number, got nan"),
    (lay({"name": "a", "x": 0.0, "y": math.inf}), "block a: y must be a number, got inf"),
    (lay({"name": "a", "x": "0.1", "y": 0.0}), "block a: x must be a number, got '0.1'"),
    (lay({"name": "a", "x": True, "y": 0.0}), "block a: x must be a number, got True"),
    (lay({"name": "a", "y": 0.0}), "blocks[0] must be a mapping with x and y"),
    (lay([0.0, 0.0]), "blocks[0] must be a mapping with x and y"),
    (lay({"name": "a", "x": 0.0, "y": 0.0}, {"name": "A", "x": 0.2, "y": 0.0}),
     "block a: name used twice"),
    (lay({"name": "b 1", "x": 0.0, "y": 0.0}), "block name 'b 1' is not a lower-case symbol"),
    ({"name": "gen", "generator": {"kind": "random", "count": 400}},
     "random: 400 blocks of 0.05 m do not fit at random on the table (at most 144"),
    ({"name": "gen", "generator": {"kind": "spiral"}}, "unknown generator 'spiral'"),
])
def test_layout_errors_name_the_block(data, needle):
    """Overlap, off the table, NaN/inf/string/bool coordinates, a missing x, a duplicate or
    malformed name, an impossible generator: a LayoutError with the source and the block."""
    with pytest.raises(LayoutError) as e:
        from_mapping(data, "lay.yaml")
    assert str(e.value).startswith("lay.yaml: ") and needle in str(e.value), str(e.value)


def test_too_few_blocks_for_every_letter():
    """One block fewer than each letter needs: an error naming the layout and the goal; the
    exact count passes."""
    k = knowledge()
    for letter, n in LETTERS.items():
        goal = letter_goal(letter)
        few = blocks(*[(-0.5 + 0.1 * i, -0.2 + 0.1 * (i // 10)) for i in range(n - 1)], name="few")
        with pytest.raises(LayoutError) as e:
            check_goal_blocks(few, parse_goal(goal), k.concepts, "layout 'few'", goal)
        assert str(e.value) == (f"layout 'few': {n - 1} block(s), but goal {goal} needs {n} "
                                f"distinct blocks (1 missing)")
        enough = blocks(*[(-0.5 + 0.1 * (i % 10), -0.2 + 0.1 * (i // 10)) for i in range(n)])
        check_goal_blocks(enough, parse_goal(goal), k.concepts, "layout", goal)


def test_goal_naming_a_block_the_layout_lacks():
    """A goal constant at a block argument must be a block of the layout."""
    k = knowledge()
    five = blocks(*[(0.1 * i, 0.0) for i in range(5)], name="five")
    goal = "(letter-i b1 b2 b3 b4 b9)"
    with pytest.raises(LayoutError, match="goal .* names block b9, which the layout does not have"):
        check_goal_blocks(five, parse_goal(goal), k.concepts, "layout 'five'", goal)


def test_random_generator_places_100_blocks():
    """The seeded random generator fits 100 blocks on the 1.2 m x 0.6 m table, validly and
    reproducibly."""
    specs = random_layout(Table(), 0.05, count=100, seed=3)
    assert len(specs) == 100 and specs == random_layout(Table(), 0.05, count=100, seed=3)
    lay100 = from_mapping({"name": "r100", "generator": {"kind": "random", "count": 100,
                                                         "seed": 3}})
    assert len(lay100.blocks) == 100


# -- at the command line ---------------------------------------------------------------------
FIVE = "".join(f"  - {{name: b{i}, x: {0.1 * i:.1f}, y: 0.0}}\n" for i in range(1, 6))
YAML = {  # layout name -> (text, needles of the error line)
    "overlap": ("blocks:\n  - {name: b1, x: 0.0, y: 0.0}\n  - {name: b2, x: 0.03, y: 0.0}\n",
                ["block b2 at (0.03, 0.0) overlaps block b1"]),
    "offtable": ("blocks:\n  - {name: b1, x: 0.0, y: 0.0}\n  - {name: b7, x: 0.7, y: 0.0}\n",
                 ["block b7 at (0.7, 0.0) is off the table"]),
    "dotnan": ("blocks:\n  - {name: b1, x: .nan, y: 0.0}\n", ["block b1: x must be a number, got nan"]),
    "strnan": ("blocks:\n  - {name: b1, x: 0.0, y: 'nan'}\n",
               ["block b1 (blocks[0]): y must be a number [m], got 'nan'"]),
    "strx": ("blocks:\n  - {name: b1, x: 0.0, y: 0.0}\n  - {name: b2, x: left, y: 0.0}\n",
             ["block b2 (blocks[1]): x must be a number [m], got 'left'"]),
    "nox": ("blocks:\n  - {name: b1, y: 0.0}\n", ["blocks[0].x: missing value for block b1"]),
    "five": ("blocks:\n" + FIVE, ["layout 'five'", "5 block(s), but goal (letter-t ?b1 ?b2 ?b3 "
                                  "?b4 ?b5 ?b6 ?b7) needs 7 distinct blocks"]),
    "target": ("_target_: os.system\nblocks:\n" + FIVE, ["_target_"]),
}


@pytest.fixture
def layout_dir(tmp_path):
    d = tmp_path / "conf" / "layout"
    d.mkdir(parents=True)
    for name, (text, _) in YAML.items():
        (d / f"{name}.yaml").write_text(f"name: {name}\n" + text)
    return tmp_path


def _assert_rejected(label, r, needles, rec):
    out = r.stdout + r.stderr
    assert r.returncode == 1, (label, out)
    assert "Traceback" not in out, (label, out)
    err = [ln for ln in out.splitlines() if ln.startswith(("error:", "Error"))]
    assert err or "_target_" in r.stderr, (label, out)
    for n in needles:
        assert n in out, (label, n, out)
    assert not rec.exists() or not any(rec.rglob("*")), (label, list(rec.rglob("*")))


def test_bad_layout_files_kinematic_and_mujoco(layout_dir):
    """Every bad layout file with sim=kinematic, and the NaN, string and too-few cases with
    sim=mujoco: exit 1, one error line naming the block (or layout and goal), no traceback,
    nothing under output_root, before a world is built."""
    rec = layout_dir / "rec"
    sp = f"hydra.searchpath=[file://{layout_dir / 'conf'}]"
    jobs = [(n, "kinematic") for n in YAML] + [(n, "mujoco") for n in ("dotnan", "strx", "five")]
    results = []
    for i in range(0, len(jobs), 4):
        results += run_clis([["experiments/run.py", f"sim={sim}", f"output_root={rec}", sp,
                              f"layout={n}"] for n, sim in jobs[i:i + 4]])
    for (name, sim), r in zip(jobs, results, strict=True):
        needles = YAML[name][1] + ([f"{layout_dir}/conf/layout/{name}.yaml"]
                                   if name != "target" else [])
        _assert_rejected(f"{name}/{sim}", r, needles, rec)
        if name != "target":
            assert len([ln for ln in r.stderr.splitlines() if ln.startswith("error:")]) == 1


def test_bad_layout_by_absolute_path_names_the_original_file(layout_dir):
    """``layout=/abs/file.yaml``: the error names that file, not its staged copy."""
    rec = layout_dir / "rec"
    d = layout_dir / "conf" / "layout"
    results = run_clis([["experiments/run.py", "sim=kinematic", f"output_root={rec}",
                         f"layout={d / n}.yaml"] for n in ("strx", "five")])
    for name, r in zip(("strx", "five"), results, strict=True):
        _assert_rejected(name, r, [*YAML[name][1], f"{d / name}.yaml"], rec)


def test_goal_naming_a_missing_block_cli(tmp_path):
    """A goal with a constant block name the layout lacks: an error before the run."""
    rec = tmp_path / "rec"
    (r,) = run_clis([["experiments/run.py", "sim=kinematic", f"output_root={rec}",
                      "goal='(letter-t b1 b2 b3 b4 b5 b6 b99)'"]])
    _assert_rejected("b99", r, ["layout 'partial_L'", "names block b99"], rec)


# -- no _target_ -------------------------------------------------------------------------------
def test_only_the_sweep_callback_uses_target():
    """conf/ names no class to instantiate except Hydra's callback hook in config.yaml."""
    hits = []
    for p in sorted((ROOT / "conf").rglob("*")):
        if p.is_file():
            for line in p.read_text().splitlines():
                if "_target_" in line:
                    hits.append((p.relative_to(ROOT).as_posix(), line.strip()))
    assert hits == [("conf/config.yaml", "_target_: experiments.callbacks.SweepSummary")]


def test_target_overrides_are_refused_at_the_command_line(tmp_path):
    """``+layout._target_=os.system`` and a Hydra callback added by override: one error
    line, exit 1, nothing run."""
    rec = tmp_path / "rec"
    sentinel = tmp_path / "pwned"
    overrides = ["+layout._target_=os.system", "+_target_=os.system",
                 "+hydra.callbacks.evil._target_=os.system",
                 f"+hydra.callbacks.evil._args_=['touch {sentinel}']"]
    results = run_clis([["experiments/run.py", "sim=kinematic", f"output_root={rec}", ov]
                        for ov in overrides[:3]]
                       + [["experiments/run.py", "sim=kinematic", f"output_root={rec}",
                           *overrides[2:]]])
    for ov, r in zip(overrides, results, strict=False):
        _assert_rejected(ov, r, ["_target_", "not allowed"], rec)
    assert not sentinel.exists()


def test_target_in_a_composed_config_is_never_instantiated(tmp_path, monkeypatch):
    """Composed in-process (no run.py), a ``_target_`` key is data: the run ignores it."""
    calls = []
    monkeypatch.setattr(os, "system", lambda *a: calls.append(a) or 0)
    from experiments import pipeline

    cfg = compose_cfg(["sim=kinematic", "+layout._target_=os.system", "max_cycles=2",
                       f"output_root={tmp_path}", "recording.mcap=false"])
    summary = pipeline.run(cfg)
    assert summary["complete"] and summary["cycles"] == 2 and calls == []
    assert T_GOAL == summary["goal"]
