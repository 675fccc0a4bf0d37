"""Run a command as on a machine where no OpenGL library can be loaded.

    python -m tests.nogl CMD [ARG ...]     # e.g. python -m tests.nogl make test

Two layers. Always: ``tests/nogl_site`` first on ``PYTHONPATH``, whose ``sitecustomize`` makes
``ctypes`` refuse every GL library (the way PyOpenGL, glfw and mujoco load them) in this Python
process and in every child that keeps ``PYTHONPATH``. Where a private mount namespace can be
made (root, or a user namespace): also every GL library file the dynamic linker or glfw could
find is covered by ``/dev/null`` in that namespace, so nothing, in any child, can load one;
elsewhere the first layer alone is used and the mode says so.
"""

from __future__ import annotations

import functools
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

SITE = Path(__file__).resolve().parent / "nogl_site"
_UNSHARE = ["unshare", "--mount", "--propagation", "private"]
# Covers each file named before "--" with /dev/null, then runs the command after it.
_MASK = 'while [ "$1" != -- ]; do mount --bind /dev/null "$1" || exit 97; shift; done; shift; ' \
        'exec "$@"'


def _site_module():
    """The sitecustomize module, loaded under another name: its names, no patching."""
    spec = importlib.util.spec_from_file_location("nogl_site", SITE / "sitecustomize.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _library_dirs() -> set[Path]:
    """Folders the dynamic linker searches: its cache, LD_LIBRARY_PATH, the usual ones."""
    dirs = {Path(d) for d in os.environ.get("LD_LIBRARY_PATH", "").split(os.pathsep) if d}
    ldconfig = shutil.which("ldconfig") or "/sbin/ldconfig"
    try:
        cache = subprocess.run([ldconfig, "-p"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.TimeoutExpired):
        cache = ""
    dirs |= {Path(line.rsplit("=> ", 1)[1]).parent for line in cache.splitlines() if "=> " in line}
    dirs |= {Path(d) for d in ("/lib", "/lib64", "/usr/lib", "/usr/lib64", "/usr/local/lib")}
    return {d for d in dirs if d.is_dir()}


def gl_files() -> list[str]:
    """The real files of every GL library on this machine (system and glfw's bundled one)."""
    is_gl = _site_module().is_gl_library
    found = [p for d in _library_dirs() for p in d.iterdir() if is_gl(p.name)]
    glfw = importlib.util.find_spec("glfw")
    for where in (glfw.submodule_search_locations or []) if glfw else []:
        found += [p for p in Path(where).rglob("*") if is_gl(p.name)]
    return sorted({os.path.realpath(p) for p in found if ".so" in p.name and p.is_file()})


@functools.cache
def can_mask() -> bool:
    """True if a file can be covered by /dev/null in a private mount namespace here."""
    if shutil.which("unshare") is None or shutil.which("mount") is None:
        return False
    with tempfile.NamedTemporaryFile() as probe:
        probe.write(b"x")
        probe.flush()
        try:
            done = subprocess.run([*_UNSHARE, "sh", "-c", 'mount --bind /dev/null "$0" && '
                                   'test ! -s "$0"', probe.name], capture_output=True, timeout=30)
        except (OSError, subprocess.TimeoutExpired):
            return False
    return done.returncode == 0


def command(argv: list[str], env: dict[str, str] | None = None
            ) -> tuple[list[str], dict[str, str], list[str]]:
    """``(argv, env, masked)``: ``argv`` run without GL, with the GL files masked (or none)."""
    env = dict(os.environ if env is None else env)
    env["PYTHONPATH"] = os.pathsep.join([str(SITE), *filter(None, [env.get("PYTHONPATH")])])
    files = gl_files() if can_mask() else []
    if files:
        return [*_UNSHARE, "sh", "-c", _MASK, "sh", *files, "--", *argv], env, files
    return list(argv), env, files


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__.strip().splitlines()[0], file=sys.stderr)
        return 2
    cmd, env, masked = command(argv)
    how = "in a mount namespace" if masked else "(no private mount namespace here)"
    print(f"no-GL: ctypes refuses GL libraries; {len(masked)} GL library files masked {how}",
          file=sys.stderr, flush=True)
    os.execvpe(cmd[0], cmd, env)
    return 1  # not reached


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
