"""Where recordings go when a command is not told: ``recordings/`` of the checkout the
project runs from (``pip install -e .``, as `make` installs it), else of the current directory
(an installed wheel: nothing is written beside the installed code).

The shipped configs need no such rule: ``conf/`` lies beside ``experiments/`` in a checkout
and in site-packages alike (the wheel installs it as the data package ``conf``).
"""

from __future__ import annotations

from pathlib import Path

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

PACKAGE_ROOT = Path(__file__).resolve().parents[1]  # conf/, experiments/, icarus/ ...


def is_checkout() -> bool:
    """Running from a source tree (``pyproject.toml`` beside the packages), not a wheel."""
    return (PACKAGE_ROOT / "pyproject.toml").is_file()


def recordings_dir() -> Path:
    """The default folder for reports and benchmarks (``output_root`` of a run is the config's,
    relative to the current directory)."""
    return PACKAGE_ROOT / "recordings" if is_checkout() else Path("recordings")
