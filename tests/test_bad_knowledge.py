"""Malformed knowledge files (tests/data/bad_knowledge/, one case per file): each gives an
error of the family at file:line:column through the library, ``python -m icarus check`` and
``experiments/run.py``; nothing is executed, nothing is recorded. The reader, fed random
text, returns or raises only the family."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from icarus.errors import IcarusError, LocatedError
from icarus.knowledge import load_knowledge, load_text
from icarus.sexpr import read
from tests.core_helpers import ROOT
from tests.exp_helpers import run_clis

BAD = ROOT / "tests" / "data" / "bad_knowledge"
SENTINELS = (Path("/tmp/icarus_pwned_sentinel"), ROOT / "icarus_pwned_sentinel")

# file -> (line:col, a fragment of the message)
CASES = {
    "action_without_star.lisp": ("5:14", "action names start with '*', got 'grasp'"),
    "attribute_without_value.lisp": ("3:24", "attribute without a value"),
    "bare_symbol.lisp": ("1:1", "expected a top-level form"),
    "binary_nul.lisp": ("1:1", "control character U+007F is not allowed"),
    "binary_png.lisp": ("1:1", "not UTF-8 text: invalid start byte at byte 0 (is this a binary"),
    "deep_nesting.lisp": ("2:641", "nested more than 200 deep"),
    "empty.lisp": ("1:1", "empty knowledge file"),
    "extra_close_paren.lisp": ("3:1", "unexpected ')': no list is open here"),
    "goal_unknown_concept.lisp": ("2:2", "a goal refers to unknown concept (bk-undefined ...)"),
    "goal_wrong_arity.lisp": ("3:2", "(bk-g ...) takes 2 argument(s), got 1"),
    "head_var_unbound.lisp": ("2:3", "head variable ?b is bound by no percept or relation"),
    "keyword_twice.lisp": ("4:3", "keyword :percepts given twice"),
    "lambda_test.lisp": ("4:12", "unknown function 'lambda'"),
    "negation_loop.lisp": ("3:48", "definition loop through negation"),
    "number_as_function.lisp": ("4:11", "expected an expression (function arg ...)"),
    "python_dunder_in_action.lisp": ("5:22", "unknown function '__class__'"),
    "python_eval_string.lisp": ("4:17", "strings are not part of the knowledge language"),
    "python_eval_symbols.lisp": ("4:12", "unknown function 'eval'"),
    "python_import_quoted.lisp": ("5:12", "unknown function '__import__'"),
    "python_import_string.lisp": ("4:23", "strings are not part of the knowledge language"),
    "quote_without_symbol.lisp": ("4:18", "a quote must be followed by a symbol"),
    "skill_subgoals_and_actions.lisp": ("3:2", "either :subgoals or :actions, not both"),
    "string_for_symbol.lisp": ("3:21", "strings are not part of the knowledge language"),
    "unbound_action_var.lisp": ("5:13", "variable ?z in an action is bound nowhere"),
    "unbound_test_var.lisp": ("4:11", "variable ?y in a test is bound nowhere"),
    "unclosed_paren.lisp": ("5:1", "unclosed '(' opened at"),
    "unknown_concept.lisp": ("4:15", "a relation refers to unknown concept (bk-nowhere ...)"),
    "unknown_keyword.lisp": ("4:3", "unknown concept keyword ':colour'"),
    "unknown_test_function.lisp": ("4:15", "unknown function 'sqrt'"),
    "unknown_top_form.lisp": ("1:2", "unknown top-level form 'import'"),
    "unterminated_comment.lisp": ("2:1", "unterminated block comment: expected '|#'"),
    "variable_as_predicate.lisp": ("4:16", "expected a concept name, got '?p'"),
    "whitespace_only.lisp": ("1:1", "empty knowledge file"),
    "wrong_arity_concept.lisp": ("5:15", "(bk-pair ...) takes 2 argument(s), got 3"),
    "wrong_arity_function.lisp": ("4:11", "(abs ...) takes 1 argument(s), got 2"),
}


def test_corpus_is_complete():
    """At least 20 cases, and every file in the folder has an expectation (and vice versa)."""
    assert len(CASES) >= 20
    assert sorted(p.name for p in BAD.iterdir()) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_library_raises_the_family_at_the_place(name):
    """load_knowledge: a LocatedError whose position is file:line:col of the problem."""
    where, fragment = CASES[name]
    path = BAD / name
    with pytest.raises(IcarusError) as e:
        load_knowledge([path])
    assert isinstance(e.value, LocatedError) and e.value.pos is not None, repr(e.value)
    line, col = map(int, where.split(":"))
    assert (e.value.pos.file, e.value.pos.line, e.value.pos.col) == (str(path), line, col)
    assert str(e.value) == f"{path}:{where}: {e.value.message}"
    assert fragment in e.value.message


def test_check_cli_one_line_per_file_exit_1():
    """``python -m icarus check FILE`` for each file: one ``file:line:col: message`` line,
    exit 1, no traceback."""
    procs = {n: subprocess.Popen([sys.executable, "-m", "icarus", "check", str(BAD / n)],
                                 cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                 text=True) for n in sorted(CASES)}
    for name, p in procs.items():
        out, err = p.communicate(timeout=60)
        where, fragment = CASES[name]
        assert p.returncode == 1, (name, out, err)
        assert "Traceback" not in out + err, (name, err)
        lines = out.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"{BAD / name}:{where}: "), (name, out)
        assert fragment in lines[0], (name, lines[0])


def _check_error_line(name: str, stderr: str) -> None:
    where, fragment = CASES[name]
    assert "Traceback" not in stderr, (name, stderr)
    err = [ln for ln in stderr.splitlines() if ln.startswith("error:")]
    assert len(err) == 1, (name, stderr)
    assert f"{BAD / name}:{where}: " in err[0], (name, err[0])
    assert fragment in err[0], (name, err[0])


def _knowledge_override(name: str) -> str:
    return f"knowledge.files=[blocks.lisp,moves.lisp,letters.lisp,{BAD / name}]"


def test_run_entry_error_line_for_every_file(tmp_path, capsys):
    """The run's entry (what ``experiments/run.py`` calls after composing) for every file:
    one ``error:`` line with the file:line:col, exit 1, nothing under output_root."""
    from experiments import entry
    from tests.exp_helpers import compose_cfg

    rec = tmp_path / "rec"
    for name in sorted(CASES):
        cfg = compose_cfg(["sim=kinematic", f"output_root={rec}", _knowledge_override(name)])
        with pytest.raises(SystemExit) as e:
            entry.hydra_job(cfg)
        assert e.value.code == 1, name
        _check_error_line(name, capsys.readouterr().err)
    assert not rec.exists() or not any(rec.rglob("*")), list(rec.rglob("*"))


CLI_SAMPLE = ("binary_png.lisp", "empty.lisp", "python_eval_string.lisp",
              "python_import_quoted.lisp", "unknown_concept.lisp")


def test_run_py_cli_error_line_exit_1_nothing_recorded(tmp_path):
    """``experiments/run.py`` as a command, for a file of each stage (bytes, empty file,
    reader, parser, whole-knowledge check): one ``error:`` line, exit 1, no traceback,
    nothing recorded, no sentinel file."""
    rec = tmp_path / "rec"
    results = run_clis([["experiments/run.py", "sim=kinematic", f"output_root={rec}",
                         _knowledge_override(n)] for n in CLI_SAMPLE])
    for name, r in zip(CLI_SAMPLE, results, strict=True):
        assert r.returncode == 1, (name, r.stdout, r.stderr)
        assert "Traceback" not in r.stdout, name
        _check_error_line(name, r.stderr)
    assert not rec.exists() or not any(rec.rglob("*")), list(rec.rglob("*"))
    for s in SENTINELS:
        assert not s.exists(), s


def test_nothing_is_executed():
    """Loading every bad file under an audit hook: no eval/exec/compile, no process, no
    file opened for writing, no sentinel file created."""
    for s in SENTINELS:
        s.unlink(missing_ok=True)
    code = f"""
import json, sys
from pathlib import Path
from icarus.errors import IcarusError
from icarus.knowledge import load_knowledge
events = []
WATCH = ("exec", "compile", "os.system", "subprocess.Popen", "os.exec", "os.posix_spawn",
         "os.spawn", "os.fork", "ctypes.dlopen", "os.remove", "os.rename")
def hook(event, args):
    if event in WATCH or (event == "open" and len(args) > 1 and isinstance(args[1], str)
                          and any(c in args[1] for c in "wax+")):
        events.append([event, repr(args)[:200]])
families = []
sys.addaudithook(hook)
for p in sorted(Path({str(BAD)!r}).iterdir()):
    try:
        load_knowledge([p])
        families.append("loaded")
    except IcarusError as exc:
        families.append(type(exc).__name__)
print(json.dumps({{"events": events, "families": families}}))
"""
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    assert got["events"] == []
    assert len(got["families"]) == len(CASES)
    assert set(got["families"]) <= {"ParseError", "KnowledgeError"}, got["families"]
    for s in SENTINELS:
        assert not s.exists(), s


# -- the reader and the parser on random text ----------------------------------------------
PAREN_HEAVY = st.text(alphabet=st.sampled_from(list("()()(); ?x'\"#|\n\t1.5e-3-:abc*\x00\u2019")),
                      max_size=300)


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.text(max_size=300), PAREN_HEAVY))
def test_reader_returns_or_raises_only_the_family(text):
    """Random text and random paren-heavy text: read() returns forms or raises the family."""
    try:
        read(text, "rand.lisp")
    except IcarusError as exc:
        assert isinstance(exc, LocatedError) and str(exc).startswith("rand.lisp:")


@settings(max_examples=200, deadline=None)
@given(st.one_of(PAREN_HEAVY, st.builds(
    lambda body: f"(create-concepts ((c ?x) :percepts ((block ?x)) {body}))", PAREN_HEAVY)))
def test_parser_returns_or_raises_only_the_family(text):
    """The whole load (reader, parser, checks) on random text raises only the family."""
    try:
        load_text(text, "rand.lisp")
    except IcarusError:
        pass


def test_nesting_at_the_limit_reads_and_beyond_is_an_error():
    """200 nested lists read; 202 are a located error, not a RecursionError."""
    assert read("(" * 200 + ")" * 200)
    with pytest.raises(IcarusError, match="nested more than 200 deep"):
        read("(" * 202 + ")" * 202)


def test_core_never_evaluates_text():
    """Every module of icarus/ (recursively): no eval/exec/compile/__import__ (as a name or
    an attribute), and no import of modules that run or load code. The one exception is
    by design: ``python -m icarus run --world MODULE:CLASS`` imports the user's own world
    module by name, in icarus/cli.py's ``world_class`` alone (checked below)."""
    banned_calls = {"eval", "exec", "compile", "__import__", "execfile", "import_module"}
    banned_mods = {"importlib", "pickle", "marshal", "subprocess", "code", "codeop", "runpy",
                   "ctypes", "shelve"}
    files = sorted((ROOT / "icarus").rglob("*.py"))
    assert len(files) >= 20
    for path in files:
        world_loader = path == ROOT / "icarus" / "cli.py"
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Call):
                f = node.func
                if isinstance(f, ast.Name):
                    assert f.id not in banned_calls, (path, node.lineno, f.id)
                elif isinstance(f, ast.Attribute) and f.attr != "compile":  # re.compile is fine
                    if world_loader and f.attr == "import_module":
                        continue
                    assert f.attr not in banned_calls, (path, node.lineno, f.attr)
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if world_loader and a.name == "importlib":
                        continue
                    assert a.name.split(".")[0] not in banned_mods, (path, node.lineno, a.name)
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                assert node.module.split(".")[0] not in banned_mods, (path, node.lineno)
    cli = ast.parse((ROOT / "icarus" / "cli.py").read_text())
    loaders = [fn.name for fn in ast.walk(cli) if isinstance(fn, ast.FunctionDef)
               for n in ast.walk(fn) if isinstance(n, ast.Attribute) and n.attr == "import_module"]
    assert loaders == ["world_class"]
