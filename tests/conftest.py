"""Shared fixtures. Imports :mod:`robot` first, so mujoco is imported with its GL backend
deferred to the first render (robot.render) before any test module imports mujoco itself:
collecting and running the non-render tests needs no OpenGL library, whatever MUJOCO_GL says."""

from __future__ import annotations

import pytest

import robot  # noqa: F401  (first: see the docstring)
from robot.render import RenderUnavailable, backend


@pytest.fixture(scope="session")
def gl_backend() -> str:
    """The OpenGL backend renders will use; the test is skipped, with the one line saying what
    to install, where none can be loaded."""
    try:
        return backend()
    except RenderUnavailable as exc:
        pytest.skip(str(exc))
