"""Shared helpers for the experiment-layer tests (compose, run in-process or by CLI)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from experiments import schema

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "conf"
PY = sys.executable
RERUN = ROOT / ".venv" / "bin" / "rerun"


def compose_cfg(overrides: list[str]):
    return schema.compose(overrides)


def execute(out: Path, overrides: list[str], **kw) -> dict:
    """Compose ``overrides`` and run the spec into ``out`` (in this process)."""
    from experiments import pipeline, spec

    return pipeline.execute(spec.make_spec(compose_cfg(overrides)), out, **kw)


def cli_env() -> dict[str, str]:
    return dict(os.environ, PYTHONPATH=str(ROOT))


def run_cli(*args: str, cwd: Path | None = None, timeout: int = 240,
            env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    """``env``: variables added to :func:`cli_env`'s."""
    return subprocess.run([PY, *args], cwd=cwd or ROOT, env=dict(cli_env(), **(env or {})),
                          capture_output=True, text=True, timeout=timeout)


def run_clis(arg_lists: list[list[str]], timeout: int = 240) -> list[subprocess.CompletedProcess]:
    """Several CLI calls at once (independent processes); results in order."""
    procs = [subprocess.Popen([PY, *a], cwd=ROOT, env=cli_env(), stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for a in arg_lists]
    out = []
    for a, p in zip(arg_lists, procs, strict=True):
        so, se = p.communicate(timeout=timeout)
        out.append(subprocess.CompletedProcess([PY, *a], p.returncode, so, se))
    return out
