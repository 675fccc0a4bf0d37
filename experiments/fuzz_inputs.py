"""The safety campaign's hostile inputs (:mod:`experiments.fuzz`), one generator per class:
layouts, knowledge files, overrides, damaged recordings, and two runs into one folder at once.
Seeded: the same ``random.Random`` gives the same cases."""

from __future__ import annotations

import json
import random
import subprocess
from pathlib import Path

from domains.blocks import KNOWLEDGE_FILES
from experiments.fuzz_core import KINEMATIC, PY, ROOT, Case, Result, Workspace, env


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
                       cwd=cwd, env=env(), capture_output=True, text=True, timeout=300)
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
        procs = [subprocess.Popen(argv, cwd=cwd, env=env(), stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True) for _ in range(2)]
        outs = [p.communicate(timeout=300) for p in procs]
        case = Case("concurrent", f"two runs into {rid}", tuple(argv[1:]), "one-complete")
        text = "".join(o + e for o, e in outs)
        if "Traceback (most recent call last)" in text:
            results.append(Result(case, "traceback", text.strip().splitlines()[-1]))
            continue
        v = subprocess.run([PY, str(ROOT / "experiments" / "replay.py"),
                            str(ws.out / rid / "run.mcap"), "--verify"],
                           cwd=cwd, env=env(), capture_output=True, text=True, timeout=300)
        ok = sum(p.returncode == 0 for p in procs) >= 1 and v.returncode == 0
        results.append(Result(case, "ok" if ok else "wrong",
                              "" if ok else f"exit codes {[p.returncode for p in procs]}, verify: "
                              f"{(v.stdout + v.stderr).strip()[:160]}"))
    return results
