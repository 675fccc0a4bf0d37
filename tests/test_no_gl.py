"""A machine with no OpenGL library at all: the main run, every module's import and the test
suite's collection work, with MUJOCO_GL unset or naming a missing library; a render says in one
line what to install. Each case runs in a subprocess made GL-less by :mod:`tests.nogl` (ctypes
refuses GL libraries; where a mount namespace can be made, their files are also /dev/null)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests import nogl

ROOT = Path(__file__).resolve().parents[1]
# MUJOCO_GL as a user may have it: unset, or naming a backend whose library is missing.
GL_CASES = {"unset": {}, "osmesa": {"MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa"},
            "egl": {"MUJOCO_GL": "egl"}}
PACKAGES = ("icarus", "robot", "experiments", "analysis")


def no_gl(args: list[str], gl: str, timeout: int = 600) -> subprocess.CompletedProcess:
    """Run ``args`` in ROOT without any loadable GL library, MUJOCO_GL as in ``GL_CASES[gl]``."""
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    env.update(GL_CASES[gl], PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    cmd, env, _ = nogl.command(args, env)
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=timeout)


def assert_one_error_line(done: subprocess.CompletedProcess) -> str:
    """Exit 1, stderr one ``error:`` line naming what to install, no traceback."""
    assert done.returncode == 1, (done.stdout, done.stderr)
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), done.stderr
    assert "install" in lines[0] and "Traceback" not in done.stderr
    return lines[0]


def test_no_gl_library_can_be_loaded():
    """The harness itself: no GL library loads by name or by path, by ctypes or otherwise."""
    probe = (
        "import ctypes, ctypes.util, json, sys\n"
        "names = ['GL', 'EGL', 'OSMesa', 'glfw', 'OpenGL', 'GLX']\n"
        "found = [n for n in names if ctypes.util.find_library(n)]\n"
        "loaded = []\n"
        "for f in sys.argv[1:] + ['libGL.so.1', 'libEGL.so.1', 'libOSMesa.so.8', 'libOSMesa.so.6']:\n"
        "    try:\n"
        "        ctypes.CDLL(f)\n"
        "        loaded.append(f)\n"
        "    except OSError:\n"
        "        pass\n"
        "print(json.dumps([found, loaded, ctypes.util.find_library('m') is not None]))\n")
    files = nogl.gl_files()
    done = no_gl([sys.executable, "-c", probe, *files], "unset")
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout) == [[], [], True]  # nothing GL, other libraries still fine


@pytest.mark.parametrize("layers", ["all", "ctypes only"])
@pytest.mark.parametrize("gl", GL_CASES)
def test_every_module_imports_without_gl(gl, layers, monkeypatch):
    """Every module of the project imports, and mujoco simulates, with no GL library (also
    with the ctypes layer alone, the harness's fallback where no mount namespace can be made)."""
    if layers == "ctypes only":
        monkeypatch.setattr(nogl, "can_mask", lambda: False)
    probe = (
        "import importlib, pkgutil, sys\n"
        f"pkgs = {PACKAGES!r}\n"
        "names = list(pkgs)\n"
        "for p in pkgs:\n"
        "    names += [m.name for m in pkgutil.walk_packages(importlib.import_module(p).__path__, p + '.')]\n"
        "for n in names:\n"
        "    importlib.import_module(n)\n"
        "import mujoco\n"
        "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><body><freejoint/>"
        "<geom size=\".1\"/></body></worldbody></mujoco>')\n"
        "d = mujoco.MjData(m)\n"
        "mujoco.mj_step(m, d)\n"
        "assert d.qpos[2] < 0\n"
        "print(len(names), 'OpenGL' in sys.modules)\n")
    done = no_gl([sys.executable, "-c", probe], gl)
    assert done.returncode == 0, done.stderr
    n, opengl = done.stdout.split()
    assert int(n) > 40 and opengl == "False"  # nothing of PyOpenGL imported either


@pytest.fixture(scope="module", params=["unset", "osmesa"])
def mujoco_run(request, tmp_path_factory):
    """README's `make run` (experiments/run.py layout=partial_L, MuJoCo) with no GL library."""
    out = tmp_path_factory.mktemp(f"run-{request.param}")
    done = no_gl([sys.executable, "experiments/run.py", "layout=partial_L",
                  f"output_root={out}"], request.param)
    return request.param, done, out


@pytest.mark.slow
def test_mujoco_run_without_gl(mujoco_run):
    """The T is built in MuJoCo (3 moves) and recorded."""
    _, done, out = mujoco_run
    assert done.returncode == 0, done.stderr[-3000:]
    (summary,) = out.glob("*/summary.json")
    s = json.loads(summary.read_text())
    assert s["success"] is True and s["moves"] == 3
    assert (summary.parent / "run.mcap").stat().st_size > 0


@pytest.mark.slow
def test_replay_render_without_gl_says_what_to_install(mujoco_run, tmp_path):
    """`replay.py RUN.mcap --render K OUT.png`: one error line, exit 1, no image."""
    gl, done, out = mujoco_run
    assert done.returncode == 0, done.stderr[-3000:]
    (mcap,) = out.glob("*/run.mcap")
    png = tmp_path / "k.png"
    line = assert_one_error_line(no_gl(
        [sys.executable, "experiments/replay.py", str(mcap), "--render", "5", str(png)], gl))
    assert "libosmesa6" in line and not png.exists()


@pytest.mark.parametrize("gl", ["unset", "osmesa"])
def test_kinematic_run_without_gl(gl, tmp_path):
    """`make run ARGS="sim=kinematic"` with no GL library."""
    done = no_gl([sys.executable, "experiments/run.py", "layout=partial_L", "sim=kinematic",
                  f"output_root={tmp_path}"], gl)
    assert done.returncode == 0, done.stderr[-3000:]
    (summary,) = tmp_path.glob("*/summary.json")
    assert json.loads(summary.read_text())["success"] is True


@pytest.mark.parametrize("gl", GL_CASES)
def test_render_demo_without_gl_says_what_to_install(gl, tmp_path):
    """`python -m experiments.render_demo OUT.png`: one line naming the package, exit 1, no image."""
    png = tmp_path / "scene.png"
    line = assert_one_error_line(no_gl([sys.executable, "-m", "experiments.render_demo", str(png)], gl))
    assert {"unset": "libosmesa6", "osmesa": "libosmesa6", "egl": "libegl1"}[gl] in line
    assert (f"MUJOCO_GL={gl}" in line) == (gl != "unset") and not png.exists()


@pytest.mark.slow
def test_suite_collects_and_render_tests_skip_without_gl():
    """`make test` on a machine without GL (and MUJOCO_GL=osmesa, as the Makefile once set):
    the whole suite collects, and the render tests skip with the line saying what to install."""
    pytest_args = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q"]
    done = no_gl([*pytest_args, "--collect-only"], "osmesa")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert " error" not in done.stdout.splitlines()[-1], done.stdout[-3000:]
    done = no_gl([*pytest_args, "-rs", "tests/test_robot_render.py"], "osmesa")
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "2 skipped" in done.stdout and "apt install libosmesa6" in done.stdout, done.stdout
