"""Each layer in its room (issue 14): ``analysis/`` only reads recordings, ``robot/`` is the
MuJoCo world and nothing else. Read with ``ast`` (imports at module level and inside
functions alike, followed transitively through the project's modules)."""

from __future__ import annotations

from pathlib import Path

from tests.exp_helpers import ROOT
from tests.test_import_graph import import_graph

# What runs an episode, or drives the agent: never reached from analysis/.
RUNS_EPISODES = ("experiments.pipeline", "experiments.run", "experiments.standard_sweep",
                 "experiments.report", "experiments.letters", "experiments.letter_episode",
                 "experiments.recorder",
                 "icarus.agent", "icarus.runner", "robot")
# What robot/ may import of the project: the world's own vocabulary, nothing of the agent,
# of the experiments or of the analysis.
ROBOT_MAY_IMPORT = ("robot", "icarus.env", "icarus.errors", "icarus.scripts", "domains.blocks.layout")


def reached(graph: dict[str, set[str]], start: str) -> dict[str, str]:
    """Every module ``start`` imports, directly or not: module -> the module importing it."""
    seen: dict[str, str] = {}
    todo = [start]
    while todo:
        m = todo.pop()
        for n in sorted(graph.get(m, ())):
            if n not in seen and n != start:
                seen[n] = m
                todo.append(n)
    return seen


def _within(module: str, prefixes: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in prefixes)


def analysis_violations(root: Path) -> list[str]:
    graph = import_graph(root)
    bad = []
    for m in sorted(g for g in graph if _within(g, ("analysis",))):
        for n, via in sorted(reached(graph, m).items()):
            if _within(n, RUNS_EPISODES):
                bad.append(f"{m} reaches {n} (through {via})")
    return bad


def robot_violations(root: Path) -> list[str]:
    graph = import_graph(root)
    return [f"{m} imports {n}" for m in sorted(g for g in graph if _within(g, ("robot",)))
            for n in sorted(graph[m]) if not _within(n, ROBOT_MAY_IMPORT)]


def test_analysis_only_reads_recordings():
    graph = import_graph(ROOT)
    assert "analysis.runs" in graph and "experiments.mcapio" in reached(graph, "analysis.runs")
    assert analysis_violations(ROOT) == []


def test_robot_is_the_mujoco_world():
    graph = import_graph(ROOT)
    assert "robot.world" in graph and "icarus.env" in graph["robot.world"]
    assert robot_violations(ROOT) == []


def test_the_checks_find_a_violation(tmp_path):
    """A function-level import of the pipeline from analysis (through a reader), and the
    agent from robot, are found."""
    for pkg in ("analysis", "experiments", "robot", "icarus"):
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "analysis" / "a.py").write_text("from experiments import reader\n")
    (tmp_path / "experiments" / "reader.py").write_text("def f():\n    import experiments.pipeline\n")
    (tmp_path / "experiments" / "pipeline.py").write_text("")
    (tmp_path / "icarus" / "agent.py").write_text("")
    (tmp_path / "icarus" / "env.py").write_text("")
    (tmp_path / "robot" / "w.py").write_text("from icarus import env\nfrom icarus.agent import A\n")
    assert analysis_violations(tmp_path) == [
        "analysis.a reaches experiments.pipeline (through experiments.reader)"]
    assert robot_violations(tmp_path) == ["robot.w imports icarus.agent"]
