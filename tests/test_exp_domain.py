"""The Hydra ``domain`` group (conf/domain/, experiments/domain_registry.py): domain=blocks
is the run of before (same spec, same hash); other domains build their registered world
from the config's arguments; bad domain sections are one error line each."""

import json

import pytest

from analysis import runs
from domains.hanoi.world import HanoiWorld
from experiments import domain_registry, mcapio, pipeline, spec
from icarus.env import Percept
from icarus.runner import run_episode
from tests.exp_helpers import compose_cfg, run_cli, run_clis

BLOCKS_KEYS = {"layout", "solver", "sim", "knowledge", "recording", "faults", "seed", "goal",
               "max_cycles", "tolerance", "learning"}


def test_domain_blocks_is_the_default_and_not_part_of_the_spec():
    base = ["sim=kinematic", "layout=partial_L"]
    a = spec.make_spec(compose_cfg(base))
    b = spec.make_spec(compose_cfg([*base, "domain=blocks"]))
    assert a.config == b.config and a.config_hash == b.config_hash and a.run_id == b.run_id
    assert set(a.config) == BLOCKS_KEYS
    assert a.config["goal"] == "(letter-t ?b1 ?b2 ?b3 ?b4 ?b5 ?b6 ?b7)"
    assert a.run_id.startswith("partial_L-extended-kinematic-s0-")


def test_a_domain_spec_holds_its_section_and_its_knowledge():
    s = spec.make_spec(compose_cfg(["domain=subtraction", "domain.top=1000"]))
    # tolerance is the blocks domain's (metres): a domain declares its own
    assert set(s.config) == BLOCKS_KEYS - {"layout", "faults", "knowledge", "tolerance"} | {
        "domain"}
    assert s.config["goal"] == "(all-processed)" and s.config["sim"] == {"kind": "symbolic"}
    assert [k.name for k in s.knowledge] == ["subtraction.lisp", "borrow.lisp"]
    assert all(k.path.endswith(f"domains/subtraction/{k.name}") for k in s.knowledge)
    other = spec.make_spec(compose_cfg(["domain=subtraction", "domain.top=1001"]))
    assert other.config_hash != s.config_hash and s.layout_label == "subtraction"


def test_run_py_domain_stacking_with_a_conjunction_goal(tmp_path):
    """As the shell passes ``domain.stacks='c a; b'`` (a ';' Hydra cannot lex unquoted)."""
    r = run_cli("experiments/run.py", "domain=stacking", "domain.stacks=c a; b",
                "goal=((on a b) (on b c))", "recording.rrd=false", f"output_root={tmp_path}")
    assert r.returncode == 0, r.stderr
    (run_dir,) = list(tmp_path.iterdir())
    s = json.loads((run_dir / "summary.json").read_text())
    assert s["success"] and s["config"]["domain"]["stacks"] == "c a; b"
    final = s["world"]["percepts"]
    assert "(block a on b)" in final and "(block b on c)" in final


def test_bad_domain_sections_are_one_error_line_and_write_nothing(tmp_path):
    cases = {
        "domain.top2": (["domain=subtraction", "+domain.top2=3"],
                        "domain.top2: not an argument of domain subtraction"),
        "type": (["domain=delivery", "domain.capacity=many"],
                 "domain.capacity: expected a whole number"),
        "value": (["domain=subtraction", "domain.top=5", "domain.bottom=9"],
                  "bottom: 9 is larger than top 5"),
        "name": (["domain=subtraction", "domain.name=evil"], "domain.name: unknown domain"),
        "goal": (["domain=delivery", "goal=(flies pkg1)"], "unknown concept 'flies'"),
        "knowledge": (["domain=delivery", "domain.knowledge=[missing.lisp]"],
                      "knowledge file 'missing.lisp' not found"),
    }
    results = run_clis([["experiments/run.py", *args, f"output_root={tmp_path}"]
                        for args, _ in cases.values()])
    for (key, (_, expected)), r in zip(cases.items(), results, strict=True):
        lines = r.stderr.strip().splitlines()
        assert r.returncode == 1 and len(lines) == 1 and lines[0].startswith("error: "), \
            (key, r.stderr)
        assert expected in lines[0], (key, lines[0])
        assert "Traceback" not in r.stderr
    assert not any(tmp_path.iterdir())


def test_hanoi_through_run_py(tmp_path):
    """``run.py domain=hanoi domain.disks=4``: recorded like a blocks run, solved in 2^4 - 1."""
    r = run_cli("experiments/run.py", "domain=hanoi", "domain.disks=4",
                f"output_root={tmp_path}", "recording.rrd=false")
    assert r.returncode == 0, r.stderr
    (summary,) = [json.loads(p.read_text()) for p in tmp_path.glob("*/summary.json")]
    assert summary["success"] and summary["domain"] == "hanoi"
    assert summary["world"]["moves"] == summary["world"]["optimal_moves"] == 15
    assert (tmp_path / summary["run_id"] / "run.mcap").is_file()


class MillimetreHanoi(HanoiWorld):
    """Hanoi with disk sizes in metres, 1 mm apart: within the blocks domain's 5 mm."""

    def percepts(self):
        return tuple(Percept(p.type, p.name, tuple((k, v / 1000 if k == "size" else v)
                                                   for k, v in p.attrs))
                     for p in super().percepts())


@pytest.mark.parametrize("name", ["hanoi", "subtraction", "stacking", "delivery"])
def test_a_domain_run_compares_numbers_exactly(name):
    """The agent a Hydra domain run builds has the domain's tolerance (exact for these),
    not the blocks domain's 5 mm, whatever the top-level ``tolerance`` says."""
    s = spec.make_spec(compose_cfg([f"domain={name}", "tolerance=0.02"]))
    agent = pipeline.build_agent(s)
    assert agent.tolerance == 0 and agent.domain is domain_registry.DOMAINS[name].declares


def test_hanoi_with_sizes_a_millimetre_apart_is_solved():
    """Disk sizes 0.001 .. 0.003: exact comparison tells them apart. With 0.005 no disk is
    smaller than another, each is the largest, and one disk moved to pegc "solves" it."""
    agent = pipeline.build_agent(spec.make_spec(compose_cfg(["domain=hanoi"])))
    world = MillimetreHanoi(3)
    list(run_episode(agent, world, 60))
    assert agent.success, agent.failure_reason
    assert world.report()["solved"] and world.moves == 7 == agent.moves


def test_domain_moves_agree_in_summary_mcap_and_compare(tmp_path):
    """A domain run's ``moves``: what its Domain counts as moves (Hanoi: ``*move``), the
    same in the summary, the world's report, the MCAP's last cycle and analysis.runs."""
    r = run_cli("experiments/run.py", "domain=hanoi", "domain.disks=3", "recording.rrd=false",
                f"output_root={tmp_path}")
    assert r.returncode == 0, r.stderr
    (run_dir,) = list(tmp_path.iterdir())
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["moves"] == summary["world"]["moves"] == 7
    cycles = [m.json() for m in mcapio.read(run_dir / "run.mcap").topic("/icarus/cycle")]
    assert cycles[-1]["moves"] == 7 and len(cycles) == summary["cycles"]
    assert list(runs.load(tmp_path)["moves"]) == [7]
    (run_dir / "summary.json").unlink()  # compare.py salvages the run from the MCAP
    assert list(runs.load(tmp_path)["moves"]) == [7]
