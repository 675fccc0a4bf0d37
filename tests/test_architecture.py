"""The architecture apart from its domains (issue 12, item 1): ``icarus/`` imports nothing of
``domains/`` (nor robot/, experiments/, analysis/) and holds no blocks-world module; its code
(docstrings and comments aside) names no domain word."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CORE = sorted((ROOT / "icarus").rglob("*.py"))
BLOCKS_MODULES = {"layout", "blocksworld", "faults", "geometry", "optimal"}
OUTSIDE = {"domains", "robot", "experiments", "analysis", "tests"}
# whole words of the blocks world; a "block comment" (sexpr) or "block device" (textfile)
# is the language's or the file system's word, not the domain's
DOMAIN_WORDS = re.compile(r"(?<![\w-])(blocks?|in-reach|\*release|\*grasp|next-on-[xy]-axis|"
                          r"grippers?|letters?)(?![\w-])(?! comment| device)", re.IGNORECASE)


def imported(tree: ast.AST, path: Path, root: Path) -> list[tuple[int, str]]:
    """Every module an import names, absolute (``icarus.layout``, ``domains.blocks``)."""
    package = "icarus" + "".join("." + p for p in path.relative_to(root / "icarus").parts[:-1])
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1])
                mod = f"{base}.{node.module}" if node.module else base
            else:
                mod = node.module or ""
            out.append((node.lineno, mod))
            out += [(node.lineno, f"{mod}.{a.name}") for a in node.names]
    return out


def violations(path: Path, root: Path = ROOT) -> list[str]:
    tree = ast.parse(path.read_text(), str(path))
    bad = []
    for line, mod in imported(tree, path, root):
        parts = mod.split(".")
        if parts[0] in OUTSIDE or (parts[0] == "icarus" and len(parts) > 1
                                   and parts[1] in BLOCKS_MODULES):
            bad.append(f"{path.name}:{line}: imports {mod}")
    return bad


def code_text(path: Path) -> str:
    """The module's code with its docstrings and comments left out."""
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) \
                and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
            node.body = body[1:] or [ast.Pass()]
    return ast.unparse(tree)


def test_core_files_found():
    assert len(CORE) > 20 and ROOT.joinpath("icarus", "agent.py") in CORE


@pytest.mark.parametrize("path", CORE, ids=lambda p: p.name)
def test_core_imports_no_domain(path):
    assert not violations(path)


def test_no_blocks_module_in_the_core():
    assert not {p.stem for p in CORE} & BLOCKS_MODULES


@pytest.mark.parametrize("path", CORE, ids=lambda p: p.name)
def test_core_code_names_no_domain_word(path):
    text = code_text(path)
    words = sorted({m.group(0) for m in DOMAIN_WORDS.finditer(text)})
    assert not words, f"{path.name}: {words}"


def test_the_checks_catch_what_they_look_for(tmp_path):
    """The checks themselves: a core module importing a domain, relatively or absolutely,
    and naming a domain word in code (not in a docstring or comment) is caught."""
    pkg = tmp_path / "icarus"
    pkg.mkdir()
    bad = pkg / "bad.py"
    bad.write_text('"""Blocks on a table."""\nfrom .geometry import shape  # a block\n'
                   'import domains.blocks\nfrom domains import stacking\n'
                   'def f(x):\n    """the gripper"""\n    return x == "*release"\n')
    found = violations(bad, tmp_path)
    assert [v.split(": ")[1] for v in found] == [
        "imports icarus.geometry", "imports icarus.geometry.shape", "imports domains.blocks",
        "imports domains", "imports domains.stacking"]
    code = code_text(bad)
    assert [m.group(0) for m in DOMAIN_WORDS.finditer(code)] == ["blocks", "*release"]
    assert not DOMAIN_WORDS.search("an unterminated block comment, a block device")
    assert DOMAIN_WORDS.search("pool('block')") and DOMAIN_WORDS.search("'in-reach'")


# -- the agent, the solver and their sizes (issue 14) -----------------------------------------

SOLVER_PRIVATE = {"stack", "banned", "state", "memo", "memos", "leaf", "_reserved"}
SIZED = ("solver.py", "agent.py", "execute.py", "concept_chaining.py", "skill_chaining.py",
         "frames.py", "learning.py")


def _attribute_chains(path: Path):
    """(object, attribute) of every ``x.y.z`` in the module, as the text of ``x.y`` and z."""
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            yield ast.unparse(node.value), node.attr


@pytest.mark.parametrize("name", ["agent.py", "runner.py", "cli.py"])
def test_callers_use_the_solvers_and_agents_public_api(name):
    """The agent and the runner use the solver and the agent through their public methods:
    no ``solver.stack`` / ``.banned`` / ``.state`` / ``._x``, no ``agent._finish``."""
    bad = [f"{obj}.{attr}" for obj, attr in _attribute_chains(ROOT / "icarus" / name)
           if (obj.endswith("solver") and (attr in SOLVER_PRIVATE or attr.startswith("_")))
           or (obj == "agent" and attr.startswith("_"))]
    assert not bad, f"{name}: {bad}"


def test_frames_have_no_kind_string():
    """The solver's frames are one class per kind: no ``kind`` field, no ``.kind ==``."""
    frames = ast.parse((ROOT / "icarus" / "frames.py").read_text())
    fields = {t.target.id for n in ast.walk(frames) if isinstance(n, ast.ClassDef)
              for t in n.body if isinstance(t, ast.AnnAssign) and isinstance(t.target, ast.Name)}
    assert "kind" not in fields
    for name in ("solver.py", "skill_chaining.py", "concept_chaining.py", "learning.py"):
        assert ".kind ==" not in code_text(ROOT / "icarus" / name), name


@pytest.mark.parametrize("name", SIZED)
def test_solver_and_agent_pieces_are_small(name):
    """Functions under 60 lines; the agent and the solver modules under 400."""
    path = ROOT / "icarus" / name
    tree = ast.parse(path.read_text())
    long = [(n.name, n.end_lineno - n.lineno + 1) for n in ast.walk(tree)
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
            and n.end_lineno - n.lineno + 1 > 60]
    assert not long, f"{name}: {long}"
    if name in ("agent.py", "solver.py"):
        assert len(path.read_text().splitlines()) <= 400
