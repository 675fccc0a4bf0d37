"""Offscreen rendering produces a non-blank PNG, on whichever backend loads (EGL, OSMesa or the
user's MUJOCO_GL): skipped, saying what to install, where none does. Run in a fresh process, as
a user would."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[1]


def test_render_png_is_not_blank(tmp_path, gl_backend):
    """`python -m experiments.render_demo OUT.png` writes an image with the scene in it."""
    out = tmp_path / "scene.png"
    subprocess.run([sys.executable, "-m", "experiments.render_demo", str(out)], cwd=ROOT,
                   check=True, timeout=300, capture_output=True)
    pixels = np.asarray(Image.open(out).convert("RGB"), dtype=float)
    assert pixels.shape == (720, 960, 3)
    assert pixels.std() > 10.0  # not a flat colour


@pytest.mark.slow
def test_render_episode_builds_the_t(tmp_path, gl_backend):
    """`python -m experiments.render_demo OUT.png --episode` runs the agent on partial_L (the T in
    3 moves, every check passed) and writes the final scene."""
    out = tmp_path / "t.png"
    done = subprocess.run([sys.executable, "-m", "experiments.render_demo", str(out), "--episode"],
                          cwd=ROOT, check=True, timeout=300, capture_output=True,
                          text=True)
    row = next(line.split() for line in done.stdout.splitlines() if line.startswith("t "))
    assert row[1:4] == ["partial_L", "yes", "3"], done.stdout
    pixels = np.asarray(Image.open(out).convert("RGB"), dtype=float)
    assert pixels.shape == (720, 960, 3) and pixels.std() > 10.0
