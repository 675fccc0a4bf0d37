"""Make a Python process behave as if no OpenGL library were installed.

With this folder first on ``PYTHONPATH`` (``python -m tests.nogl CMD`` puts it there), Python
imports this module at startup: ``ctypes`` then refuses to load libGL, libEGL, libGLX,
libOpenGL, libOSMesa, libGLES*, libglfw (PyOpenGL, glfw and mujoco's GL backends load them
through ``ctypes``) and ``ctypes.util.find_library`` does not find them, as on a machine where
they are not installed. Imported under another name (``tests.nogl`` reads ``GL_LIBRARY``) it
patches nothing.
"""

import ctypes
import ctypes.util
import os
import re

# A GL library's file or ctypes name: libGL.so.1, libEGL_mesa.so.0, OSMesa, glfw, libglfw.so.3
GL_LIBRARY = re.compile(
    r"^(lib)?(GL|EGL|GLX|OpenGL|OSMesa|GLES\w*|GLdispatch|glapi|glfw|gbm)([._-]|$)", re.IGNORECASE)


def is_gl_library(name: object) -> bool:
    """True for a library name or path that names a GL library."""
    return isinstance(name, str | bytes | os.PathLike) and bool(
        GL_LIBRARY.match(os.path.basename(os.fsdecode(name))))


def _install() -> None:
    load, find = ctypes.CDLL.__init__, ctypes.util.find_library

    def cdll_init(self, name, *args, **kwargs):
        if is_gl_library(name):
            raise OSError(f"{name}: cannot open shared object file: No such file or directory")
        load(self, name, *args, **kwargs)

    ctypes.CDLL.__init__ = cdll_init
    ctypes.util.find_library = lambda name: None if is_gl_library(name) else find(name)


if __name__ == "sitecustomize":
    _install()
