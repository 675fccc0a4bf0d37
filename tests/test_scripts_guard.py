"""A library module run as a script: one line from one home (``icarus/scripts.py``), for a
file run and a ``-m`` run alike; the guard is written nowhere else."""

from __future__ import annotations

import subprocess
import sys

from icarus import scripts
from tests.exp_helpers import ROOT, cli_env

GUARD_TEXT = "is a library module, not a script"


def test_target_reads_the_interpreter_command_line():
    assert scripts.target(["python", "icarus/agent.py", "--help"]) == ("file", "icarus/agent.py")
    assert scripts.target(["python", "-X", "dev", "-u", "-m", "icarus.agent"]) == (
        "module", "icarus.agent")
    assert scripts.target(["python", "-micarus.agent"]) == ("module", "icarus.agent")
    assert scripts.target(["python", "-c", "import icarus"]) is None
    assert scripts.target(["python"]) is None


def test_library_modules_and_scripts_told_apart():
    agent = ROOT / "icarus" / "agent.py"
    assert scripts.library_module(["python", str(agent)]) == agent
    assert scripts.library_module(["python", "-m", "icarus.agent"]) == agent
    assert scripts.library_module(["python", "-m", "analysis.runs"]) == ROOT / "analysis/runs.py"
    for script in (["python", str(ROOT / "experiments" / "run.py")],
                   ["python", "-m", "icarus"],  # icarus/__main__.py
                   ["python", "-m", "experiments.letters"],
                   ["python", "-m", "pytest"], ["python", "-m", "icarus.nosuch"],
                   ["python", str(ROOT / "pyproject.toml")], ["python", "/tmp/elsewhere.py"]):
        assert scripts.library_module(script) is None, script


def test_is_script_wants_a_top_level_main_block():
    assert scripts.is_script('import sys\nif __name__ == "__main__":\n    sys.exit(0)\n')
    assert not scripts.is_script("def f():\n    if __name__ == '__main__':\n        pass\n")
    assert not scripts.is_script("x = '__main__'\n")


def test_one_line_for_a_file_and_a_module_run(tmp_path):
    for cmd in ([sys.executable, str(ROOT / "icarus" / "sexpr.py")],
                [sys.executable, str(ROOT / "experiments" / "paths.py"), "--help"],
                [sys.executable, "-m", "domains.blocks.layout"]):
        r = subprocess.run(cmd, cwd=tmp_path, env=cli_env(), capture_output=True, text=True,
                           timeout=120)
        assert r.returncode == 1 and not r.stdout, cmd
        assert r.stderr.count("\n") == 1 and r.stderr.startswith("error: "), r.stderr
        assert GUARD_TEXT in r.stderr and "icarus-run" in r.stderr


def test_the_guard_has_one_home():
    homes = [str(f.relative_to(ROOT)) for pkg in scripts.PACKAGES
             for f in sorted((ROOT / pkg).rglob("*.py")) if GUARD_TEXT in f.read_text()]
    assert homes == ["icarus/scripts.py"]
