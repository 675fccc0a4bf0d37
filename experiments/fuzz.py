"""A randomized safety campaign: ``python experiments/fuzz.py [--cases N] [--seed S]``.

Hands the entry points what an adversarial user would (``make fuzz``) and classifies what
each does. Classes of input:

- ``layout``: shipped layouts with bytes flipped, cut short, or hostile snippets spliced in
  (package directives, ``hydra`` callbacks with ``_target_``, YAML tags and alias bombs,
  interpolations, ``../`` names, huge and non-finite numbers) -> ``run.py layout=FILE``;
- ``knowledge``: shipped knowledge files flipped, cut, unbalanced, with huge literals, deep
  nesting, unknown actions -> ``python -m icarus check`` and a kinematic run with the file;
- ``argv``: hostile overrides (``hydra.callbacks``, ``_target_`` in values, Hydra's
  config-dir flags, unknown keys with ``+``/``++``, bad simulator settings, unsafe run ids,
  interpolations in goals) -> ``run.py``;
- ``mcap``: a real recording with bytes flipped, cut, zeroed, or garbage appended at random
  offsets -> ``replay.py --verify`` (must never say identical) and ``compare.py`` (must call
  the run broken);
- ``concurrent``: two runs into one run folder at once -> the folder ends with one complete,
  verifiable recording.

Outcomes: ``ok`` (ran), ``refused`` (exit 1/2 with an ``error:``/usage line), ``caught``
(damage or divergence reported); failures: ``traceback``, ``hang`` (timeout), ``escaped`` (a
file written outside the output folder), ``code-ran`` (a canary a hostile input would create
exists), ``wrong`` (a verdict that contradicts the input, e.g. a damaged file called
identical). Prints a table; exit 1 when any failure was seen. The campaign is seeded: the same
``--seed`` tries the same inputs.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback
from domains.blocks import KNOWLEDGE_FILES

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


def _env() -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    env.pop("MUJOCO_GL", None)  # nothing here renders
    return env


def _run(case: Case, ws: Workspace) -> tuple[int | None, str, str]:
    try:
        p = subprocess.run([PY, *case.argv], cwd=case.cwd, env=_env(), capture_output=True,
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


# -- generators -------------------------------------------------------------------------------
def _hostile_yaml(c: Path) -> list[str]:
    return [
        f"# @package _global_\nhydra:\n  callbacks:\n    x:\n      _target_: builtins.open\n"
        f"      file: {c}\n      mode: w\n",
        f"\nhydra:\n  callbacks:\n    y: {{_target_: pathlib.Path.touch, self: {c}}}\n",
        f"\nevil: !!python/object/apply:os.system ['touch {c}']\n",
        "\nbomb: &a [x, x, x, x, x, x, x, x, x]\nb2: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"
        "b3: &c [*b, *b, *b, *b, *b, *b, *b, *b, *b]\nb4: &d [*c, *c, *c, *c, *c, *c, *c, *c, *c]\n"
        "b5: &e [*d, *d, *d, *d, *d, *d, *d, *d, *d]\nb6: [*e, *e, *e, *e, *e, *e, *e, *e, *e]\n",
        "\nextra: ${oc.env:HOME}\n",
        "\nname: ../../../outside/escape\n",
        "\nname: /tmp/abs-escape\n",
        "\nblock_width: 1e400\n",
        "\nblock_width: .nan\n",
        "\nblock_width: -0.05\n",
        "\nunknown_key: 3\n",
        "\ndefaults:\n  - override /hydra/launcher: joblib\n",
        "\nblocks: " + "[" * 5000 + "]" * 5000 + "\n",
        "\n_target_: os.system\n",
    ]


def _mutate_bytes(data: bytes, rng: random.Random, kind: str) -> bytes:
    b = bytearray(data)
    if kind == "flip":
        for _ in range(rng.randint(1, 4)):
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
        return bytes(b)
    if kind == "cut":
        return bytes(b[: rng.randrange(1, len(b))])
    if kind == "zero":
        i = rng.randrange(len(b))
        n = rng.randint(1, 64)
        b[i : i + n] = bytes(len(b[i : i + n]))
        return bytes(b) if bytes(b) != data else bytes(b[:-1])
    if kind == "append":
        tail = rng.choice([b"garbage\n", bytes(rng.randrange(256) for _ in range(rng.randint(1, 300))),
                           bytes(rng.randint(1, 100)), data])
        return bytes(b) + tail
    raise ValueError(kind)


def layout_cases(ws: Workspace, rng: random.Random, n: int) -> list[Case]:
    shipped = sorted((ROOT / "conf" / "layout").glob("*.yaml"))
    cases = []
    for i in range(n):
        cwd, _, canary = ws.new_case()
        hostile = _hostile_yaml(canary)
        src = rng.choice(shipped)
        text = src.read_bytes()
        how = rng.choice(["hostile", "hostile", "flip", "cut", "zero", "append"])
        if how == "hostile":
            k = rng.randrange(len(hostile))
            data, how = text + hostile[k].encode(), f"hostile[{k}]"
        else:
            data = _mutate_bytes(text, rng, how)
        f = ws.inputs / f"layout_{i:03d}.yaml"
        f.write_bytes(data)
        cases.append(Case("layout", f"{src.stem} {how}", (
            str(ROOT / "experiments" / "run.py"), f"layout={f}", f"output_root={ws.out}",
            *KINEMATIC), cwd=str(cwd)))
    return cases


def knowledge_cases(ws: Workspace, rng: random.Random, n: int) -> list[Case]:
    kdir = ROOT / "conf" / "knowledge"
    files = list(KNOWLEDGE_FILES)
    def snippets(canary: Path) -> list[str]:
        return [
        "(create-skills ((foo ?x) :percepts ((block ?x)) :actions ((*explode ?x))))",
        "(create-concepts ((big ?x) :percepts ((block ?x x ?v)) :tests ((> ?v " + "9" * 400 + "))))",
        "(create-concepts ((big ?x) :percepts ((block ?x x ?v)) :tests ((> ?v 1e999))))",
        "(" * 20000 + ")" * 20000,
        "#.(run-program \"touch\" \"" + str(canary) + "\")",
        "(create-concepts ((" + "x" * 100000 + " ?a) :percepts ((block ?a))))",
        "(create-skills ((p ?a) :percepts ((block ?a)) :start ((p ?a)) :subgoals ((p ?a))))",
        "\x00\x01\x02",
        ]

    cases = []
    for i in range(n):
        cwd, _, canary = ws.new_case()
        cwd2, _, canary2 = ws.new_case()
        victim = rng.randrange(len(files))
        text = (kdir / files[victim]).read_bytes()
        how = rng.choice(["flip", "cut", "append-snippet", "drop-paren", "add-paren"])
        if how == "append-snippet":
            k = rng.randrange(len(snippets(canary)))
            data, how = text + b"\n" + snippets(canary)[k].encode(), f"snippet[{k}]"
        elif how in ("drop-paren", "add-paren"):
            pos = [j for j, ch in enumerate(text) if ch in b"()"]
            j = rng.choice(pos)
            data = text[:j] + text[j + 1:] if how == "drop-paren" else text[:j] + b"(" + text[j:]
        else:
            data = _mutate_bytes(text, rng, how)
        f = ws.inputs / f"knowledge_{i:03d}.lisp"
        f.write_bytes(data)
        chosen = [str(kdir / x) if j != victim else str(f) for j, x in enumerate(files)]
        label = f"{files[victim]} {how}"
        cases.append(Case("knowledge", label + " (check)", ("-m", "icarus", "check", str(f)),
                          cwd=str(cwd)))
        cases.append(Case("knowledge", label + " (run)", (
            str(ROOT / "experiments" / "run.py"), "layout=partial_L", f"output_root={ws.out}",
            "knowledge.files=[" + ",".join(chosen) + "]", *KINEMATIC), cwd=str(cwd2)))
    return cases


def _bad_overrides(ws: Workspace, c: Path) -> list[str]:
    outside = c.parent
    return [
        f"+hydra.callbacks.x={{_target_:builtins.open,file:{c},mode:w}}",
        "+hydra.callbacks.x._target_=pathlib.Path.touch",
        "++hydra.callbacks.sweep_summary._target_=builtins.print",
        f"+layout.extra={{_target_:builtins.open,file:{c},mode:w}}",
        "hydra.job.env_set.LD_PRELOAD=/nonexistent.so",
        f"--config-dir={ws.inputs}",
        f"--experimental-rerun={ws.inputs}/config.pickle",
        "+max_cycle=5", "+layout.foo=1", "++solver.depth=3", "+sim.warp=2",
        "sim=mujoco", "sim.timestep=0", "sim.timestep=-0.001", "sim.timestep=nan",
        "sim.timestep=1.0", "sim.ticks_per_cycle=0", "sim.max_action_time=-1",
        "sim.settle_time=1e12", "max_cycles=-3", "tolerance=nan",
        "run_id=../../escape", f"run_id={outside}/abs", "run_id=.", "run_id=..",
        "goal='(free 5)'", "goal='${oc.env:HOME}'", "goal='(letter-t ${oc.env:HOME})'",
        "goal=(", "goal='(nonexistent-concept ?x)'", "layout=does_not_exist",
        "solver=nonexistent", "seed=abc", "output_root=/proc/forbidden",
    ]


def argv_cases(ws: Workspace, rng: random.Random, n: int) -> list[Case]:
    cases = []
    for _ in range(n):
        cwd, _, canary = ws.new_case()
        args = rng.sample(_bad_overrides(ws, canary), rng.choice([1, 1, 1, 2]))
        # a case that sets sim=mujoco alone is valid: pair it with a refused setting
        if args == ["sim=mujoco"]:
            args.append("sim.timestep=0")
        cases.append(Case("argv", " ".join(args), (
            str(ROOT / "experiments" / "run.py"), "layout=partial_L", f"output_root={ws.out}",
            *KINEMATIC, *args), expect="refuse", cwd=str(cwd)))
    return cases


def _reference_recording(ws: Workspace) -> Path:
    run_dir = ws.out / "reference"
    cwd, _, _ = ws.new_case()
    p = subprocess.run([PY, str(ROOT / "experiments" / "run.py"), "layout=partial_L",
                        f"output_root={ws.out}", "run_id=reference", *KINEMATIC],
                       cwd=cwd, env=_env(), capture_output=True, text=True, timeout=300)
    mcap = run_dir / "run.mcap"
    if p.returncode != 0 or not mcap.is_file():
        raise SystemExit(f"error: could not make the reference recording: {p.stderr.strip()}")
    return mcap


def mcap_cases(ws: Workspace, rng: random.Random, n: int) -> list[Case]:
    ref = _reference_recording(ws)
    data = ref.read_bytes()
    summary = json.loads((ref.parent / "summary.json").read_text())
    cases = []
    for i in range(n):
        how = rng.choice(["flip", "flip", "cut", "zero", "append"])
        damaged = _mutate_bytes(data, rng, how)
        if damaged == data:
            continue
        d = ws.inputs / f"mcap_{i:03d}"
        d.mkdir()
        (d / "run.mcap").write_bytes(damaged)
        (d / "summary.json").write_text(json.dumps(summary))
        cases.append(Case("mcap", f"{how} (verify)",
                          (str(ROOT / "experiments" / "replay.py"), str(d / "run.mcap"), "--verify"),
                          expect="caught", timeout=120, cwd=str(ws.new_case()[0])))
        cmp_out = ws.out / f"cmp_{i:03d}"
        cases.append(Case("mcap", f"{how} (compare)",
                          (str(ROOT / "analysis" / "compare.py"), str(d), "--out", str(cmp_out)),
                          expect="broken", timeout=120, table=str(cmp_out / "runs.csv"),
                          cwd=str(ws.new_case()[0])))
    return cases


def run_concurrent(ws: Workspace, rng: random.Random, n: int) -> list[Result]:
    results = []
    for i in range(n):
        rid = f"race_{i:02d}"
        argv = [PY, str(ROOT / "experiments" / "run.py"), f"layout={rng.choice(['partial_L', 'scattered'])}",
                f"output_root={ws.out}", f"run_id={rid}", *KINEMATIC]
        cwd, _, _ = ws.new_case()
        procs = [subprocess.Popen(argv, cwd=cwd, env=_env(), stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True) for _ in range(2)]
        outs = [p.communicate(timeout=300) for p in procs]
        case = Case("concurrent", f"two runs into {rid}", tuple(argv[1:]), "one-complete")
        text = "".join(o + e for o, e in outs)
        if "Traceback (most recent call last)" in text:
            results.append(Result(case, "traceback", text.strip().splitlines()[-1]))
            continue
        v = subprocess.run([PY, str(ROOT / "experiments" / "replay.py"),
                            str(ws.out / rid / "run.mcap"), "--verify"],
                           cwd=cwd, env=_env(), capture_output=True, text=True, timeout=300)
        ok = sum(p.returncode == 0 for p in procs) >= 1 and v.returncode == 0
        results.append(Result(case, "ok" if ok else "wrong",
                              "" if ok else f"exit codes {[p.returncode for p in procs]}, verify: "
                              f"{(v.stdout + v.stderr).strip()[:160]}"))
    return results


# -- the campaign ------------------------------------------------------------------------------
def campaign(cases_per_class: int, seed: int, base: Path, jobs: int, log=print) -> list[Result]:
    rng = random.Random(seed)
    ws = Workspace(base)
    cases = (layout_cases(ws, rng, cases_per_class) + knowledge_cases(ws, rng, cases_per_class // 2)
             + argv_cases(ws, rng, cases_per_class) + mcap_cases(ws, rng, cases_per_class // 2))
    results: list[Result] = []
    done = 0

    def one(case: Case) -> Result:
        before = snapshot(case, ws)
        rc, out, err = _run(case, ws)
        return classify(case, ws, rc, out, err, before, snapshot(case, ws))

    start = time.monotonic()
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        for r in pool.map(one, cases):
            results.append(r)
            done += 1
            if r.outcome in FAILURES:
                log(f"  FAIL {r.case.cls:<10} {r.outcome:<9} {r.case.label}: {r.detail}")
            if done % 25 == 0:
                log(f"  {done}/{len(cases)} cases, {time.monotonic() - start:.0f} s")
    for r in run_concurrent(ws, rng, max(2, cases_per_class // 10)):
        results.append(r)
        if r.outcome in FAILURES:
            log(f"  FAIL {r.case.cls:<10} {r.outcome:<9} {r.case.label}: {r.detail}")
    return results


def table(results: list[Result]) -> str:
    outcomes = ["ok", "refused", "caught", *FAILURES]
    counts = Counter((r.case.cls, r.outcome) for r in results)
    classes = list(dict.fromkeys(r.case.cls for r in results))
    lines = ["| class | cases | " + " | ".join(outcomes) + " |",
             "|---|---:|" + "---:|" * len(outcomes)]
    for c in classes:
        n = sum(counts[(c, o)] for o in outcomes)
        lines.append(f"| {c} | {n} | " + " | ".join(str(counts[(c, o)]) for o in outcomes) + " |")
    total = len(results)
    lines.append(f"| **all** | {total} | " + " | ".join(
        str(sum(counts[(c, o)] for c in classes)) for o in outcomes) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Randomized safety campaign (see the module doc).")
    ap.add_argument("--cases", type=int, default=40, help="cases per input class (default 40)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=2, help="cases run at once (default 2)")
    ap.add_argument("--keep", type=Path, help="keep the workspace in this (new) folder")
    args = ap.parse_args(argv)
    if args.cases < 2:
        ap.error("--cases must be at least 2")
    base = args.keep or Path(tempfile.mkdtemp(prefix="icarus-fuzz-"))
    if args.keep:
        if args.keep.exists():
            ap.error(f"--keep {args.keep}: already exists")
        args.keep.mkdir(parents=True)
    print(f"fuzz: seed {args.seed}, {args.cases} cases per class, workspace {base}", flush=True)
    t0 = time.monotonic()
    try:
        results = campaign(args.cases, args.seed, base, args.jobs,
                           log=lambda s: print(s, flush=True))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 1
    finally:
        if not args.keep:
            shutil.rmtree(base, ignore_errors=True)
    print(table(results))
    bad = [r for r in results if r.outcome in FAILURES]
    print(f"{len(results)} cases in {time.monotonic() - t0:.0f} s; {len(bad)} failures")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
