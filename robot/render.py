"""Offscreen rendering to PNG (MuJoCo's Renderer) on an OpenGL backend chosen at the first render.

mujoco picks its GL backend from ``MUJOCO_GL`` when it is first imported, and PyOpenGL binds its
platform and loads its library when first imported: a ``MUJOCO_GL`` naming a library that is not
installed would make ``import mujoco`` itself fail, and a backend that failed in this process
cannot be replaced by another. So this module (imported by :mod:`robot` before anything else)
imports mujoco with GL disabled, which loads no GL library, and :func:`backend` chooses one only
when a render is asked for: the one named by the user's ``MUJOCO_GL`` if set, else EGL then
OSMesa, each tried by a small render in a subprocess; the first that works is then loaded here.
If none does, :class:`RenderUnavailable` says in one line what to install.
"""

from __future__ import annotations

import functools
import importlib
import os
import subprocess
import sys

from icarus.errors import IcarusError

_ALREADY_IMPORTED = "mujoco" in sys.modules  # then mujoco's own choice stands (see _context)
_USER_ENV = os.environ.get("MUJOCO_GL")
_USER_GL = (_USER_ENV or "").strip().lower()
os.environ["MUJOCO_GL"] = "disable"
try:
    import mujoco  # noqa: E402  (after hiding MUJOCO_GL: the reason for this module)
    from mujoco.rendering.classic import gl_context  # noqa: E402
finally:  # subprocesses (and the probes) see the user's setting again
    if _USER_ENV is not None:
        os.environ["MUJOCO_GL"] = _USER_ENV
    else:
        os.environ.pop("MUJOCO_GL", None)

from PIL import Image  # noqa: E402

AUTO = ("egl", "osmesa")  # tried in this order when MUJOCO_GL is not set
_MODULES = {"egl": "mujoco.egl", "osmesa": "mujoco.osmesa", "glfw": "mujoco.glfw",
            "glx": "mujoco.glfw"}
_INSTALL = {"egl": "apt install libegl1 (and a GPU driver, or Mesa's libegl-mesa0)",
            "osmesa": "apt install libosmesa6",
            "glfw": "apt install libglfw3 libgl1 and run with a display",
            "glx": "apt install libgl1 and run with a display"}
_PROBE = """
import mujoco
m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=".1"/></worldbody></mujoco>')
r = mujoco.Renderer(m, 8, 8)
r.update_scene(mujoco.MjData(m))
r.render()
r.close()
"""
_PROBE_TIMEOUT = 120  # [s] a cold `import mujoco` on a loaded machine


class RenderUnavailable(IcarusError):
    """No OpenGL backend can be loaded: the message says what to install."""


def _probe(gl: str) -> bool:
    """True if a tiny scene renders with ``MUJOCO_GL=gl``, tried in a fresh process."""
    env = dict(os.environ, MUJOCO_GL=gl)
    if gl in AUTO and "PYOPENGL_PLATFORM" not in os.environ:
        env["PYOPENGL_PLATFORM"] = gl
    try:
        done = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                              timeout=_PROBE_TIMEOUT, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return done.returncode == 0


@functools.cache
def backend() -> str:
    """The ``MUJOCO_GL`` backend renders use here; :class:`RenderUnavailable` if none loads.

    Only probes (in subprocesses): nothing GL is loaded into this process.
    """
    if _USER_GL:
        if _USER_GL not in _MODULES:
            raise RenderUnavailable(
                f"cannot render: MUJOCO_GL={_USER_GL!r} is not a backend this project uses "
                f"({', '.join(_MODULES)}); unset it to let EGL or OSMesa be chosen")
        if not _probe(_USER_GL):
            raise RenderUnavailable(
                f"cannot render: MUJOCO_GL={_USER_GL} is set but that OpenGL backend cannot be "
                f"loaded; install it ({_INSTALL[_USER_GL]}) or unset MUJOCO_GL to try EGL and OSMesa")
        return _USER_GL
    for gl in AUTO:
        if _probe(gl):
            return gl
    raise RenderUnavailable(
        "cannot render: no OpenGL library for offscreen rendering can be loaded (tried EGL and "
        "OSMesa); install one: apt install libosmesa6 (software) or libegl1 (GPU)")


@functools.cache
def _context() -> type:
    """mujoco's GL context class for :func:`backend`, loaded into this process once."""
    current = getattr(gl_context, "GLContext", None)
    if _ALREADY_IMPORTED and current is not None:  # mujoco chose already; PyOpenGL is bound
        return current
    gl = backend()
    if gl in AUTO:
        os.environ.setdefault("PYOPENGL_PLATFORM", gl)  # as mujoco.<gl> does; before OpenGL
    try:
        cls = importlib.import_module(_MODULES[gl]).GLContext
    except (ImportError, AttributeError, OSError) as exc:  # probed fine, fails here: say so
        raise RenderUnavailable(f"cannot render: MUJOCO_GL={gl}: {exc}") from exc
    # mujoco.Renderer creates its context from this module attribute, read at construction
    gl_context.GLContext = cls
    return cls


def closeup(point, distance: float = 0.45, azimuth: float = 160.0,
            elevation: float = -8.0) -> mujoco.MjvCamera:
    """A free camera looking at ``point`` [m] from ``distance`` [m], ``azimuth`` and
    ``elevation`` [deg] (for :func:`render_png`'s ``camera``)."""
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = point
    cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
    return cam


def render_png(model: mujoco.MjModel, data: mujoco.MjData, path: str, width: int = 640,
               height: int = 480, camera: str | mujoco.MjvCamera = "overview") -> None:
    """Render ``camera`` (a camera name, or a free camera: :func:`closeup`) at ``width`` x
    ``height`` [px] and write a PNG to ``path``.

    :class:`RenderUnavailable` (one line: what to install) if no OpenGL backend loads.
    """
    _context()
    try:
        renderer = mujoco.Renderer(model, height, width)
    except (ImportError, RuntimeError) as exc:  # the GL context could not be created
        raise RenderUnavailable(f"cannot render: MUJOCO_GL={backend()}: {exc}") from exc
    try:
        renderer.update_scene(data, camera=camera)
        Image.fromarray(renderer.render()).save(path)
    finally:
        renderer.close()
