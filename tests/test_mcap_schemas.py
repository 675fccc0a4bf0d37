"""Every JSON channel of run.mcap has a JSON Schema that says what its messages are, and every
message of real recordings conforms to the schema stored in its own file; a recording of an
older schema version is refused by version."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest
from mcap.reader import make_reader

from analysis import checks, runs
from domains.stacking import KNOWLEDGE, StackingWorld
from experiments import mcapio, pipeline, spec
from experiments.recorder import ICARUS_CHANNELS, SCHEMAS, McapRecorder
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.knowledge import load_knowledge, parse_goal
from icarus.runner import run_episode
from tests.exp_helpers import ROOT, compose_cfg, run_cli
from tests.jsonschema_subset import errors

OLD = ROOT / "tests" / "data" / "recordings" / "schema3_complete_T.mcap"
RUNS = {
    "extended": [], "optimal": ["solver=optimal"], "original": ["solver=original"],
    "original-name": ["solver=original", "solver.grounding=name"],
    "random": ["layout=random", "seed=2"], "scattered": ["layout=scattered"],
    "push": ["faults=push", "faults.at_cycle=4"], "slip": ["faults=slip", "faults.move=1"],
    "noise": ["faults=noise"], "retry-limit": ["faults=slip", "faults.times=100"],
}


def stored_schemas(mcap: Path) -> dict[str, dict]:
    """topic -> the JSON Schema the file itself stores for it (JSON channels)."""
    with open(mcap, "rb") as f:
        summary = make_reader(f).get_summary()
    out = {}
    for ch in summary.channels.values():
        sc = summary.schemas[ch.schema_id]
        if ch.message_encoding == "json":
            assert sc.encoding == "jsonschema", ch.topic
            out[ch.topic] = json.loads(sc.data)
    return out


def check_recording(mcap: Path) -> tuple[int, set[str]]:
    """(messages checked, event kinds seen); every JSON message conforms to its schema."""
    schemas = stored_schemas(mcap)
    n, kinds = 0, set()
    for m in mcapio.read(mcap).messages:
        if m.encoding != "json":
            continue
        data = m.json()
        bad = errors(data, schemas[m.topic])
        assert not bad, (m.topic, bad[:3])
        n += 1
        if m.topic == "/icarus/events":
            kinds.add(data["event"]["kind"])
    return n, kinds


@pytest.fixture(scope="module")
def recordings(tmp_path_factory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("schemas")
    out = {}
    for name, over in RUNS.items():
        s = spec.make_spec(compose_cfg(["sim=kinematic", "layout=partial_L", *over]))
        pipeline.execute(s, tmp / name, rrd=False)
        out[name] = tmp / name / "run.mcap"
    for variant in ("extended", "original"):  # the stacking domain, recorded as a run is
        agent = Agent(load_knowledge([KNOWLEDGE]), parse_goal("(tower a b c)"),
                      AgentConfig(SolverConfig(variant)))
        path = tmp / f"stacking-{variant}.mcap"
        with open(path, "wb") as f:
            r = McapRecorder(f, spec.make_spec(compose_cfg(["sim=kinematic"])), [], mujoco=False)
            for rec in run_episode(agent, StackingWorld("a c; b"), 100):
                r.cycle(rec.to_json())
            r.close({"success": agent.success})
        out[f"stacking-{variant}"] = path
    return out


def test_schemas_say_what_the_payload_is():
    """Each JSON channel: an object schema with typed properties, all of them required."""
    assert set(ICARUS_CHANNELS) <= set(SCHEMAS)
    for topic, s in SCHEMAS.items():
        assert s["type"] == "object" and s["properties"] and s["required"], topic
        assert s["additionalProperties"] is False, topic
        assert all(p for p in s["properties"].values()), topic


def test_every_message_conforms(recordings):
    total, kinds = 0, set()
    for path in recordings.values():
        n, k = check_recording(path)
        total, kinds = total + n, kinds | k
    assert total > 1000
    # the runs above report most kinds of event (each checked against its own schema)
    assert {"action-succeeded", "action-failed", "retry-limit", "variables-as-constants",
            "grounded", "learned", "impasse", "popped", "achieved", "skill-chain", "push",
            "failed", "subgoal", "decompose", "bindings", "instantiate", "backtrack",
            "fault"} <= kinds, kinds


@pytest.mark.parametrize("topic,change,where", [
    ("/icarus/cycle", lambda d: d.update(problem_solving="yes"), "$.problem_solving"),
    ("/icarus/cycle", lambda d: d["skill_path"].append({"skill": "(x)"}), "$.skill_path"),
    ("/icarus/cycle", lambda d: d.pop("moves"), "missing 'moves'"),
    ("/icarus/events", lambda d: d["event"].update(extra=1), "$.event"),
    ("/icarus/events", lambda d: d["event"].update(kind="nonsense"), "$.event"),
    ("/icarus/action/end", lambda d: d.update(status="ongoing"), "$.status"),
    ("/icarus/goal_stack", lambda d: d.update(goal_stack=[1]), "$.goal_stack[0]"),
])
def test_a_wrong_message_is_caught(recordings, topic, change, where):
    mcap = recordings["slip"]
    schema = stored_schemas(mcap)[topic]
    data = next(m.json() for m in mcapio.read(mcap).topic(topic)
                if topic != "/icarus/cycle" or m.json()["skill_path"])
    assert not errors(data, schema)
    change(data)
    bad = errors(data, schema)
    assert bad and where in bad[0], bad


def test_older_schema_version_is_refused(tmp_path):
    """A recording made before the version-4 schemas (on the code of schema version 3):
    re-executing it (replay --verify) is refused naming both versions, exit 1, one error
    line; reading it (the cycle view) still works; analysis does not count its cycles'
    problem_solving flags (another definition then), it takes its recorded result."""
    rec = mcapio.read(OLD)
    assert rec.schema_version() == 3 < spec.SCHEMA_VERSION
    with pytest.raises(mcapio.RecordingError, match="schema version 3; this code reads "
                       f"version {spec.SCHEMA_VERSION}"):
        rec.check_version()
    r = run_cli("experiments/replay.py", str(OLD), "--verify")
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert f"schema version 3; this code reads version {spec.SCHEMA_VERSION}" in r.stderr
    r = run_cli("experiments/replay.py", str(OLD), "--cycle", "1")
    assert r.returncode == 0 and "goal stack" in r.stdout, r.stderr
    row = runs.load_run(OLD.parent, mcap=OLD)
    assert row["source"] == "mcap-result" and row["problem_solving_cycles"] == 0
    cut = dataclasses.replace(rec, metadata={k: v for k, v in rec.metadata.items()
                                             if k != "icarus.result"})
    salvaged, source = checks.from_mcap(cut)
    assert source == "mcap-cycles" and salvaged["cycles"] >= 1
    assert salvaged["problem_solving_cycles"] is None
