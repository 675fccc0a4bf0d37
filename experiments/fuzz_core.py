"""The safety campaign's cases and verdicts (:mod:`experiments.fuzz`): a case, where it may
write (a :class:`Workspace` with canaries a hostile input would create), running it, and the
outcome it earned (:func:`classify`)."""

from __future__ import annotations

import csv
import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
_POSITION = re.compile(r"^\S+:\d+:\d+: ")  # file:line:col: message (check's error lines)
FAILURES = ("traceback", "hang", "escaped", "code-ran", "wrong")
KINEMATIC = ["sim=kinematic", "recording.rrd=false", "max_cycles=80"]


@dataclass(frozen=True)
class Case:
    cls: str
    label: str
    argv: tuple[str, ...]  # a command: python argv[0] argv[1:]
    expect: str = "any"  # any | refuse | caught | broken | one-complete
    timeout: float = 60.0
    table: str = ""  # expect=broken: the runs.csv whose every row must say broken
    cwd: str = ""  # the case's working directory (Workspace.new_case)


@dataclass
class Result:
    case: Case
    outcome: str
    detail: str = ""


# -- the workspace: where a case may write, and canaries it must not create ------------------
class Workspace:
    """Folders of a campaign. Every case gets its own working directory and its own
    ``outside`` folder (with a file to keep and a canary path), so what a case touches is
    seen even when cases run at once."""

    def __init__(self, base: Path):
        self.base = base
        self.inputs = base / "inputs"  # files handed over (read only for the tools)
        self.out = base / "out"  # output_root of every run
        for d in (self.inputs, self.out):
            d.mkdir(parents=True, exist_ok=True)
        self._n = 0

    def new_case(self) -> tuple[Path, Path, Path]:
        """(cwd, outside, canary) of a new case: cwd must stay empty, outside unchanged, the
        canary uncreated."""
        self._n += 1
        root = self.base / "cases" / f"{self._n:04d}"
        cwd, outside = root / "cwd", root / "outside"
        cwd.mkdir(parents=True)
        outside.mkdir()
        (outside / "keep.txt").write_text("keep me\n")
        return cwd, outside, outside / "canary"


def snapshot(case: Case, ws: Workspace) -> dict[str, tuple[int, int]]:
    seen = {}
    for d in (Path(case.cwd), Path(case.cwd).parent / "outside", ws.inputs):
        for p in d.rglob("*"):
            if p.is_file():
                st = p.stat()
                seen[str(p)] = (st.st_size, st.st_mtime_ns)
    return seen


def env() -> dict[str, str]:
    e = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    e.pop("MUJOCO_GL", None)  # nothing here renders
    return e


def run_case(case: Case, ws: Workspace) -> tuple[int | None, str, str]:
    try:
        p = subprocess.run([PY, *case.argv], cwd=case.cwd, env=env(), capture_output=True,
                           text=True, timeout=case.timeout, errors="replace")
    except subprocess.TimeoutExpired:
        return None, "", ""
    return p.returncode, p.stdout, p.stderr


def classify(case: Case, ws: Workspace, rc: int | None, out: str, err: str,
             before: dict, after: dict) -> Result:
    if rc is None:
        return Result(case, "hang", f"no answer in {case.timeout:.0f} s")
    if (Path(case.cwd).parent / "outside" / "canary").exists():
        return Result(case, "code-ran", "the canary outside the output folder was created")
    if "Traceback (most recent call last)" in out + err:
        last = (err or out).strip().splitlines()[-1:]
        return Result(case, "traceback", last[0] if last else "")
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
    if changed:
        return Result(case, "escaped", f"touched {changed[0]}")
    if rc < 0:
        return Result(case, "traceback", f"killed by signal {-rc}")
    if case.expect == "refuse":
        if rc == 0:
            return Result(case, "wrong", "accepted: " + (out.strip().splitlines() or [""])[0])
        if not any(line.startswith(("error:", "usage:")) for line in err.splitlines()):
            return Result(case, "wrong", "refused without an error line: " + err.strip()[:120])
        return Result(case, "refused")
    if case.expect == "caught":
        if rc == 0:
            return Result(case, "wrong", "damage not found: " + out.strip()[:120])
        return Result(case, "caught")
    if case.expect == "broken":
        return _broken(case, rc, err)
    if rc == 0:
        return Result(case, "ok")
    lines = [line for line in (err or out).splitlines() if line.strip()]
    if rc in (1, 2) and any("error" in line.lower() or line.startswith("usage:")
                            or _POSITION.match(line) for line in lines):
        return Result(case, "refused")
    return Result(case, "wrong", f"exit {rc}: " + (lines[-1] if lines else "no message"))


def _broken(case: Case, rc: int, err: str) -> Result:
    """compare.py on a damaged run: it may refuse, but a table it writes calls the run broken."""
    table = Path(case.table)
    if not table.is_file():
        return Result(case, "refused") if rc != 0 else Result(case, "wrong", "no runs.csv written")
    with table.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows or any(r.get("status") != "broken" for r in rows):
        return Result(case, "wrong", "a damaged run is not marked broken: "
                      + ", ".join(f"{r.get('run')}={r.get('status')}" for r in rows))
    return Result(case, "caught")
