"""One definition of a problem-solving cycle (``CycleRecord.problem_solving``): the agent's
count (summary.json), the MCAP's cycle records, the .rrd's metric and the analysis layer's
salvage from the MCAP agree on every run of a set of real episodes (kinematic letters on
several layouts with every solver, and the stacking domain)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from analysis import checks
from domains.stacking import KNOWLEDGE, StackingWorld
from experiments import mcapio, pipeline, rrd, spec
from experiments.recorder import McapRecorder
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.knowledge import load_knowledge, parse_goal
from icarus.runner import run_episode
from icarus.terms import Literal
from tests.exp_helpers import compose_cfg

LAYOUTS = (["layout=partial_L"], ["layout=scattered"], ["layout=random", "seed=2"])
SOLVERS = (["solver=extended"], ["solver=optimal"], ["solver=original"],
           ["solver=original", "solver.grounding=name"])
STACKING = (("a c; b", "(tower a b c)", "extended"), ("a c; b", "(tower a b c)", "original"),
            ("a c; b", "(tower a b c)", "optimal"), ("a c d; b", "(not (on ?any a))", "extended"))


def rrd_count(path: Path) -> int:
    """The last value of ``metrics/problem_solving_cycles`` in a .rrd."""
    values = [v for ch in RrdReader(path).stream().to_chunks()
              if ch.entity_path == "/metrics/problem_solving_cycles"
              for row in ch.to_record_batch().column("Scalars:scalars").to_pylist() for v in row]
    return int(max(values, default=0))


def counts(mcap: Path, summary_count: int, tmp: Path) -> dict[str, int]:
    rec = mcapio.read(mcap)
    flags = [m.json()["problem_solving"] for m in rec.topic("/icarus/cycle")]
    out = tmp / "view.rrd"
    rrd.mcap_to_rrd(mcap, out)
    # what analysis salvages from the cycle records alone (a run killed before its result)
    cut = dataclasses.replace(rec, metadata={k: v for k, v in rec.metadata.items()
                                             if k != "icarus.result"})
    salvaged, source = checks.from_mcap(cut)
    assert source == "mcap-cycles"
    return {"summary": summary_count, "mcap": sum(flags), "rrd": rrd_count(out),
            "analysis": salvaged["problem_solving_cycles"]}


@pytest.mark.parametrize("solver", SOLVERS, ids=lambda s: "-".join(x.split("=")[1] for x in s))
@pytest.mark.parametrize("layout", LAYOUTS, ids=lambda s: "-".join(x.split("=")[1] for x in s))
def test_letters_counts_agree(tmp_path, layout, solver):
    s = spec.make_spec(compose_cfg(["sim=kinematic", *layout, *solver]))
    pipeline.execute(s, tmp_path / "run")
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    c = counts(tmp_path / "run" / "run.mcap", summary["problem_solving_cycles"], tmp_path)
    assert len(set(c.values())) == 1, c
    # and the .rrd the run itself wrote
    assert rrd_count(tmp_path / "run" / "run.rrd") == c["summary"]


def _goal(text: str) -> Literal:
    if text.startswith("(not "):
        g = parse_goal(text[5:-1])
        return Literal(g.pred, g.args, True)
    return parse_goal(text)


@pytest.mark.parametrize("stacks,goal,variant", STACKING)
def test_stacking_counts_agree(tmp_path, stacks, goal, variant):
    agent = Agent(load_knowledge([KNOWLEDGE]), _goal(goal), AgentConfig(SolverConfig(variant)))
    recs = list(run_episode(agent, StackingWorld(stacks), 100))
    assert agent.success and agent.problem_solving_cycles > 0
    s = spec.make_spec(compose_cfg(["sim=kinematic"]))  # the metadata only
    mcap = tmp_path / "run.mcap"
    with open(mcap, "wb") as f:
        r = McapRecorder(f, s, [], mujoco=False)
        for rec in recs:
            r.cycle(rec.to_json())
        r.close({"problem_solving_cycles": agent.problem_solving_cycles})
    c = counts(mcap, agent.problem_solving_cycles, tmp_path)
    assert len(set(c.values())) == 1, c


def test_counts_come_from_the_flag_not_the_events(tmp_path):
    """A cycle with events that are no decision (an action's outcome, a goal achieved) is not
    a problem-solving cycle, in any of the four: the .rrd once counted every cycle with
    events (23 where the summary said 13)."""
    s = spec.make_spec(compose_cfg(["sim=kinematic", "layout=random", "seed=2"]))
    pipeline.execute(s, tmp_path / "run", rrd=False)
    rec = mcapio.read(tmp_path / "run" / "run.mcap")
    cycles = [m.json() for m in rec.topic("/icarus/cycle")]
    with_events = sum(1 for c in cycles if c["events"])
    flagged = sum(c["problem_solving"] for c in cycles)
    assert flagged < with_events  # the case the old .rrd count got wrong
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert counts(tmp_path / "run" / "run.mcap", summary["problem_solving_cycles"],
                  tmp_path) == dict.fromkeys(("summary", "mcap", "rrd", "analysis"), flagged)
