"""Config composition: schemas reject wrong types and unknown keys before any run; bad
inputs give one error line; the effective MuJoCo config is hashed and recorded."""

from __future__ import annotations

import dataclasses
import json

import pytest
from hydra.errors import ConfigCompositionException, MissingConfigException

from experiments import pipeline, spec
from experiments.run import quote_goal_overrides
from tests.exp_helpers import compose_cfg, run_cli, run_clis


@pytest.mark.parametrize(
    "override",
    ["seed=abc", "solver.variant=fast", "solver.grounding=maybe", "layout.colour=red",
     "recording.mcap=perhaps", "max_cycles=1.5", "sim.kind=bullet", "sim.ticks_per_cycle=x",
     "sim.bogus=1"],
)
def test_bad_override_fails_at_composition(override):
    """A wrong type, enum value or unknown key is a composition error."""
    with pytest.raises(ConfigCompositionException):
        compose_cfg(["sim=mujoco", override])


def test_unknown_group_option_lists_options():
    """An unknown group option fails and Hydra lists the valid ones."""
    with pytest.raises(MissingConfigException, match="partial_L"):
        compose_cfg(["layout=nope"])


def test_extra_layout_from_search_path(tmp_path):
    """A layout in an extra search-path dir is usable with no code change, and typed."""
    (tmp_path / "layout").mkdir()
    (tmp_path / "layout" / "two.yaml").write_text(
        "name: two\nblocks:\n  - {name: a, x: 0.0, y: 0.0}\n  - {name: b, x: 0.05, y: 0.0}\n")
    (tmp_path / "layout" / "bad.yaml").write_text("name: bad\ncolour: red\n")
    sp = f"hydra.searchpath=[file://{tmp_path}]"
    cfg = compose_cfg(["sim=kinematic", "layout=two", sp])
    layout = pipeline.build_layout(spec.make_spec(cfg, (f"file://{tmp_path}",),
                                                  knowledge=()))
    assert [b.name for b in layout.blocks] == ["a", "b"]
    with pytest.raises(ConfigCompositionException, match="colour"):
        compose_cfg(["sim=kinematic", "layout=bad", sp])


def test_extra_knowledge_from_search_path(tmp_path):
    """knowledge.files names are looked up in <searchpath dir>/knowledge/ too."""
    (tmp_path / "knowledge").mkdir()
    (tmp_path / "knowledge" / "extra.lisp").write_text("")
    cfg = compose_cfg(["sim=kinematic", "knowledge.files=[blocks.lisp,extra.lisp]",
                       f"hydra.searchpath=[file://{tmp_path}]"])
    s = spec.make_spec(cfg, (f"file://{tmp_path}",))
    assert s.knowledge[1].path == str((tmp_path / "knowledge" / "extra.lisp").resolve())


def test_run_id_is_deterministic_and_config_sensitive():
    """Same config -> same run id; another seed -> another hash."""
    a = spec.make_spec(compose_cfg(["sim=kinematic"]))
    b = spec.make_spec(compose_cfg(["sim=kinematic"]))
    c = spec.make_spec(compose_cfg(["sim=kinematic", "seed=1"]))
    assert a.run_id == b.run_id and a.run_id.startswith("partial_L-extended-kinematic-s0-")
    assert c.config_hash != a.config_hash


def test_effective_mujoco_config_is_recorded_and_hashed():
    """sim=mujoco records every MujocoConfig field with its effective value (defaults filled
    in); setting a field to its default changes nothing, another value changes the hash."""
    from robot.world import MujocoConfig

    plain = spec.make_spec(compose_cfg(["sim=mujoco"]))
    expected = dataclasses.asdict(MujocoConfig())
    sim = plain.config["sim"]
    assert sim["kind"] == "mujoco"
    assert {k: sim[k] for k in expected} == json.loads(json.dumps(expected))
    flat = [v for v in sim.values() if not isinstance(v, dict)]
    flat += [v for d in sim.values() if isinstance(d, dict) for v in d.values()]
    assert None not in flat
    same = spec.make_spec(compose_cfg(
        ["sim=mujoco", f"sim.ticks_per_cycle={MujocoConfig().ticks_per_cycle}"]))
    other = spec.make_spec(compose_cfg(["sim=mujoco", "sim.ticks_per_cycle=26"]))
    nested = spec.make_spec(compose_cfg(["sim=mujoco", "sim.scene.kp_arm=900"]))
    assert same.config_hash == plain.config_hash
    assert other.config_hash != plain.config_hash and other.config["sim"]["ticks_per_cycle"] == 26
    assert nested.config["sim"]["scene"]["kp_arm"] == 900
    # recorded config -> the same spec again (what replay does)
    again = spec.make_spec(dict(other.config, run_id=other.run_id), knowledge=other.knowledge)
    assert again.config_hash == other.config_hash
    # the kinematic world has no MuJoCo fields to hash
    assert spec.make_spec(compose_cfg(["sim=kinematic"])).config["sim"] == {"kind": "kinematic"}


def test_goal_quoting_shim():
    """goal=(...) as the shell passes it is wrapped in Hydra quotes; other values untouched."""
    assert quote_goal_overrides(["goal=(letter-l ?a ?b)", "seed=1"]) == [
        "goal='(letter-l ?a ?b)'", "seed=1"]
    assert quote_goal_overrides(["goal=(a ?x),(b ?y)"]) == ["goal='(a ?x)','(b ?y)'"]
    for same in ("goal='(a ?x)'", 'goal="(a ?x)"', "goal=choice(x,y)", "layout=(x)"):
        assert quote_goal_overrides([same]) == [same]


def test_goal_override_from_the_shell(tmp_path):
    """`goal='(letter-l ?a ... ?g)'` in a shell (the process sees goal=(letter-l ...)) runs."""
    r = run_cli("experiments/run.py", "sim=kinematic", "recording=off",
                f"output_root={tmp_path}", "goal=(letter-l ?a ?b ?c ?d ?e ?f ?g)", "json=true")
    assert r.returncode == 0, r.stderr
    assert '"goal": "(letter-l ?a ?b ?c ?d ?e ?f ?g)"' in r.stdout
    assert '"success": true' in r.stdout


def test_bad_inputs_exit_1_with_one_line(tmp_path):
    """Each bad input: exit 1, one `error:` line naming the file/place and what was expected,
    no traceback, nothing recorded."""
    (tmp_path / "layout").mkdir()
    layouts = {
        "offtable": "name: offtable\nblocks:\n  - {name: a, x: 5.0, y: 0.0}\n",
        "overlap": "name: overlap\nblocks:\n  - {name: a, x: 0.0, y: 0.0}\n"
                   "  - {name: b, x: 0.01, y: 0.0}\n",
        "noy": "name: noy\nblocks:\n  - {name: a, x: 0.0}\n",
    }
    for name, text in layouts.items():
        (tmp_path / "layout" / f"{name}.yaml").write_text(text)
    bad = tmp_path / "broken.lisp"
    bad.write_text("(create-concepts\n  ((foo ?x) :percepts ((block ?x)))\n")
    lay = str(tmp_path / "layout")
    cases = {  # needles: all must be in the error line
        "offtable": (["layout=offtable"], [f"{lay}/offtable.yaml", "block a", "off the table"]),
        "overlap": (["layout=overlap"], [f"{lay}/overlap.yaml", "block b", "overlaps block a"]),
        "noy": (["layout=noy"], [f"{lay}/noy.yaml", "blocks[0].y", "missing"]),
        "missing file": (["knowledge.files=[missing.lisp]"], ["missing.lisp", "not found"]),
        "syntax": ([f"knowledge.files=[blocks.lisp,{bad}]"], [f"{bad}:", "expected ')'"]),
        "goal syntax": (["goal='(letter-t ?b1'"], ["goal", "expected ')'"]),
        "unknown concept": (["goal='(letter-q ?a)'"], ["unknown concept 'letter-q'",
                                                        "letter-t"]),
        "arity": (["goal='(letter-t ?a ?b)'"], ["takes 7 argument(s), got 2", "letters.lisp"]),
    }
    common = ["experiments/run.py", "sim=kinematic", f"output_root={tmp_path / 'rec'}",
              f"hydra.searchpath=[file://{tmp_path}]"]
    results = run_clis([[*common, *ov] for ov, _ in cases.values()])
    for (label, (_, needles)), r in zip(cases.items(), results, strict=True):
        assert r.returncode == 1, (label, r.stdout, r.stderr)
        assert "Traceback" not in r.stderr, (label, r.stderr)
        err = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
        assert len(err) == 1, (label, r.stderr)
        for n in needles:
            assert n in err[0], (label, n, err[0])
    assert not (tmp_path / "rec").exists()


def test_unknown_solver_is_hydras_error(tmp_path):
    """An unknown solver name: Hydra's message listing the options, exit 1, no traceback."""
    r = run_cli("experiments/run.py", "solver=fast", "sim=kinematic", f"output_root={tmp_path}")
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert "Could not find 'solver/fast'" in r.stderr
    assert all(v in r.stderr for v in ("extended", "optimal", "original"))
    assert not any(tmp_path.iterdir())
