"""Packaging: the console scripts, no ``sys.path`` hacks, library modules are not scripts, and
the project installed from a wheel runs outside the checkout (configs found, same recording)."""

from __future__ import annotations

import ast
import fnmatch
import os
import re
import shutil
import subprocess
import sysconfig
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from domains.blocks import KNOWLEDGE_FILES
from tests.exp_helpers import PY, ROOT, cli_env

PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
SCRIPTS = PYPROJECT["project"]["scripts"]
PACKAGE_DIRS = ("icarus", "experiments", "analysis", "robot", "domains")
KINEMATIC = ["layout=partial_L", "sim=kinematic"]


def module_files() -> list[Path]:
    return sorted(p for d in PACKAGE_DIRS for p in (ROOT / d).rglob("*.py")
                  if "__pycache__" not in p.parts)


def _run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None,
         timeout: int = 180) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=cwd, env=env or cli_env(), capture_output=True, text=True,
                          timeout=timeout)


def _has_imports(f: Path) -> bool:
    return any(isinstance(n, ast.Import | ast.ImportFrom) for n in ast.parse(f.read_text()).body)


def _assert_help_or_one_error_line(f: Path, cmd: list[str], r: subprocess.CompletedProcess) -> None:
    """``--help`` of a script: its usage, exit 0. Of a library module: one ``error:`` line
    saying what to run instead (or nothing at all, for a module that imports nothing). Never
    a traceback."""
    what, out = " ".join(cmd[1:]), r.stdout + r.stderr
    assert "Traceback" not in out, f"{what}:\n{out}"
    if r.returncode == 0:
        assert out.strip() or not _has_imports(f), f"{what}: exit 0 and no usage"
    else:
        # -m of a module its package's __init__ imports: runpy warns (Python's line, not ours)
        lines = [ln for ln in r.stderr.strip().splitlines()
                 if not ln.startswith("<frozen runpy>") or "RuntimeWarning" not in ln]
        assert len(lines) == 1 and lines[0].startswith("error: "), f"{what}: {r.returncode}\n{out}"
        assert not r.stdout, what


def _check_all(tmp_path: Path, form) -> None:
    files = [f for f in module_files() if form(f)]
    cmds = [form(f) for f in files]
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda c: _run(c, tmp_path), cmds))
    for f, cmd, r in zip(files, cmds, results, strict=True):
        _assert_help_or_one_error_line(f, cmd, r)
    assert not any(tmp_path.iterdir()), sorted(tmp_path.iterdir())


def test_every_module_file_run_as_a_script_gives_usage_or_one_line(tmp_path):
    """``python path/to/mod.py --help`` for every module of the packages: a script's usage,
    or one line for a library module; nothing written."""
    _check_all(tmp_path, lambda f: [PY, str(f), "--help"])


@pytest.mark.slow
def test_every_module_run_with_dash_m_gives_usage_or_one_line(tmp_path):
    """The same with ``python -m pkg.mod --help`` (the package imported first)."""
    def form(f: Path) -> list[str] | None:
        name = ".".join(f.relative_to(ROOT).with_suffix("").parts)
        return None if f.name == "__init__.py" else [PY, "-m", name, "--help"]

    _check_all(tmp_path, form)


def test_library_module_run_as_a_file_names_the_commands(tmp_path):
    """A library module run as a file says so in one line with the commands to use; a script
    that is run with ``-m`` says how to run it."""
    r = _run([PY, str(ROOT / "icarus" / "agent.py")], tmp_path)
    assert r.returncode == 1 and r.stderr.startswith(f"error: {ROOT / 'icarus' / 'agent.py'} is a "
                                                     "library module, not a script")
    assert "icarus-run" in r.stderr
    r = _run([PY, str(ROOT / "robot" / "benchmark.py")], tmp_path)
    assert r.returncode == 1 and "python -m robot.benchmark" in r.stderr
    r = _run([PY, "-m", "experiments.letters", "nosuchletter"], tmp_path)
    assert r.returncode == 2 and "no letter nosuchletter; shipped: t" in r.stderr
    assert "Traceback" not in r.stderr


def test_no_sys_path_hacks():
    """No module changes ``sys.path`` or sets ``PYTHONPATH`` for itself: the project is
    installed (`make`: ``pip install -e .``)."""
    hack = re.compile(r"sys\.path\.(insert|append|extend)|sys\.path\s*(\[|\+?=)|"
                      r"os\.environ\[.PYTHONPATH.\]\s*=")
    hits = [f"{f.relative_to(ROOT)}:{i}" for f in module_files()
            for i, line in enumerate(f.read_text().splitlines(), 1) if hack.search(line)]
    assert hits == []


def test_console_scripts_are_the_commands(tmp_path):
    """Each ``[project.scripts]`` entry is a ``main`` the installed wrapper can call: its
    ``--help`` is the usage, exit 0 (what ``icarus-run --help`` ... run)."""
    assert {"icarus", "icarus-run", "icarus-replay", "icarus-compare"} <= set(SCRIPTS)
    for name, target in SCRIPTS.items():
        module, func = target.split(":")
        assert func == "main", name
        code = (f"import sys; from {module} import main; sys.argv = [{name!r}, '--help']; "
                "sys.exit(main())")
        r = _run([PY, "-c", code], tmp_path)
        assert r.returncode == 0 and r.stdout.strip(), f"{name}: {r.stdout}{r.stderr}"
        assert "Traceback" not in r.stderr, name
    assert not any(tmp_path.iterdir())


# -- installed from a wheel --------------------------------------------------------------------
def _copy_sources(dest: Path) -> None:
    """What the wheel is built from: pyproject.toml and the packages it includes (copied, so
    that building writes nothing into the checkout)."""
    include = PYPROJECT["tool"]["setuptools"]["packages"]["find"]["include"]
    shutil.copy(ROOT / "pyproject.toml", dest)
    for d in sorted(ROOT.iterdir()):
        if d.is_dir() and any(fnmatch.fnmatch(d.name, pat) for pat in include):
            shutil.copytree(d, dest / d.name, ignore=shutil.ignore_patterns("__pycache__"))


def _clean_env() -> dict[str, str]:
    """No PYTHONPATH: what the installed project sees, not the checkout."""
    return {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}


def _venv_with_wheel(tmp: Path) -> Path:
    """A venv holding only the project's wheel; the dependencies are this interpreter's
    (a ``.pth`` naming its site-packages, and cmeel's for pinocchio): only the build backend
    is fetched."""
    src, wheels, venv = tmp / "src", tmp / "wheels", tmp / "venv"
    src.mkdir()
    _copy_sources(src)
    pip = [PY, "-m", "pip", "--disable-pip-version-check", "-q"]
    # the build backend pinned in pyproject.toml, from the package index (pip caches it)
    r = _run([*pip, "wheel", "--no-deps", str(src), "-w", str(wheels)], tmp, _clean_env(),
             timeout=300)
    assert r.returncode == 0, r.stderr
    (wheel,) = wheels.glob("icarus_mahru-*.whl")
    r = _run([PY, "-m", "venv", "--without-pip", str(venv)], tmp)
    assert r.returncode == 0, r.stderr
    purelib = sysconfig.get_paths(vars={"base": str(venv), "platbase": str(venv)})["purelib"]
    deps = sysconfig.get_paths()["purelib"]
    cmeel = "import cmeel_pth\n" if (Path(deps) / "cmeel.pth").is_file() else ""
    (Path(purelib) / "zz_deps.pth").write_text(f"{deps}\n{cmeel}")
    # forced: the dependencies' folder may list an icarus-mahru (an editable install) too
    r = _run([*pip, "--python", str(venv / "bin" / "python"), "install", "--no-deps",
              "--no-index", "--force-reinstall", str(wheel)], tmp, _clean_env(), timeout=300)
    assert r.returncode == 0, r.stderr
    return venv


@pytest.mark.slow
def test_wheel_installed_outside_the_checkout(tmp_path):
    """Installed from a wheel (not editable) and run from a folder outside the checkout, with
    no PYTHONPATH: the code and the configs come from the install; ``icarus-run`` records
    the same run.mcap as the checkout; a joblib sweep's workers find the package; ``icarus
    check`` reads the installed knowledge."""
    venv = _venv_with_wheel(tmp_path)
    bin_ = venv / "bin"
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = _clean_env()
    r = _run([str(bin_ / "python"), "-c", "import experiments.spec as s; print(s.CONF_DIR)"],
             work, env)
    conf = Path(r.stdout.strip())
    assert r.returncode == 0 and conf.is_relative_to(venv) and (conf / "config.yaml").is_file()

    r = _run([str(bin_ / "icarus-run"), *KINEMATIC, f"output_root={tmp_path / 'inst'}"], work, env)
    assert r.returncode == 0, r.stderr
    ref = _run([PY, str(ROOT / "experiments" / "run.py"), *KINEMATIC,
                f"output_root={tmp_path / 'ref'}"], ROOT)
    assert ref.returncode == 0, ref.stderr
    (inst,) = (tmp_path / "inst").glob("*/run.mcap")
    (mcap,) = (tmp_path / "ref").glob("*/run.mcap")
    assert inst.read_bytes() == mcap.read_bytes()

    sweep = tmp_path / "sweep"
    r = _run([str(bin_ / "icarus-run"), "-m", "hydra/launcher=joblib",
              "hydra.launcher.n_jobs=2", *KINEMATIC, "seed=0,1", f"output_root={sweep}"],
             work, env, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert len(list(sweep.rglob("run.mcap"))) == 2, r.stdout + r.stderr

    knowledge = [str(conf / "knowledge" / f) for f in KNOWLEDGE_FILES]
    r = _run([str(bin_ / "icarus"), "check", *knowledge], work, env)
    assert r.returncode == 0 and r.stdout.count(": ok (") == 3, r.stdout + r.stderr
    # a domain's knowledge is installed beside its world (package data of domains.*)
    r = _run([str(bin_ / "icarus-run"), "domain=stacking", f"output_root={tmp_path / 'dom'}"],
             work, env)
    assert r.returncode == 0 and len(list((tmp_path / "dom").glob("*/run.mcap"))) == 1, r.stderr
    assert sorted(p.name for p in work.iterdir()) == []


def test_usage_shows_the_command_typed(tmp_path):
    """``python -m icarus --help`` reads ``usage: python -m icarus``; the console script (a
    wrapper file named ``icarus``, as pip writes it) reads ``usage: icarus``, in subcommands
    too; neither says the other."""
    r = _run([PY, "-m", "icarus", "--help"], tmp_path)
    assert r.returncode == 0 and r.stdout.startswith("usage: python -m icarus "), r.stdout
    wrapper = tmp_path / "bin" / "icarus"
    wrapper.parent.mkdir()
    wrapper.write_text("import sys\nfrom icarus.__main__ import main\nsys.exit(main())\n")
    for args, head in ((["--help"], "usage: icarus [-h]"),
                       (["check", "--help"], "usage: icarus check ")):
        r = _run([PY, str(wrapper), *args], tmp_path)
        assert r.returncode == 0 and r.stdout.startswith(head), r.stdout + r.stderr
        assert "python -m" not in r.stdout
    r = _run([PY, "-m", "icarus", "check", "--help"], tmp_path)
    assert r.stdout.startswith("usage: python -m icarus check "), r.stdout
