"""Benchmark sections of whole episodes: kinematic partial_L episodes per second, the MuJoCo
partial_L episode (wall, real-time factor, the split physics/IK/cognition/other), recording
overhead, and the move counts of the solver variants."""

from __future__ import annotations

import contextlib
import statistics
import time

import yaml

from domains.blocks import DOMAIN as BLOCKS
from domains.blocks.layout import from_mapping
from domains.blocks.world import KinematicWorld
from experiments.bench import common as cm
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.knowledge import load_knowledge, parse_goal
from icarus.runner import run_episode

# (sim, pairs): a kinematic episode is ~30 ms, so it takes more pairs for a stable ratio.
RECORDING_SIMS = ((("kinematic", 9), ("mujoco", 5)), (("kinematic", 1),))


def episode(quick: bool, repeats: int) -> dict:
    k = load_knowledge(cm.K)
    lay = from_mapping(yaml.safe_load((cm.ROOT / "conf/layout/partial_L.yaml").read_text()))
    goal = parse_goal("(letter-t ?b1 ?b2 ?b3 ?b4 ?b5 ?b6 ?b7)")
    rows = []
    for variant, grounding in (("extended", "none"), ("optimal", "none"), ("original", "name")):
        out = {}

        def run(v=variant, g=grounding, out=out):
            a = Agent(k, goal, AgentConfig(SolverConfig(v, g)), BLOCKS)
            for _ in run_episode(a, KinematicWorld(lay), 400):
                pass
            out["a"] = a

        cpu, wall, _ = cm.times(run, repeats)
        ms = cm.median_ms(cpu)
        a = out["a"]
        rows.append({"solver": variant, "grounding": grounding, "ms": ms,
                     "wall_ms": cm.median_ms(wall),
                     "episodes_per_s": 1e3 / ms, "moves": a.moves, "cycles": a.cycle,
                     "ms_per_cycle": ms / a.cycle, "success": bool(a.success)})
        cm.progress("episode", f"{variant} grounding={grounding}: {ms:.2f} ms "
                 f"({1e3 / ms:.1f} episodes/s)")
    return {"layout": "partial_L", "repeats": repeats, "rows": rows,
            "unit": "ms CPU time per episode (agent + kinematic world); wall_ms: wall time"}


SPLIT = ("physics_s", "ik_s", "cognition_s", "other_s")
CPU_SPLIT = tuple(f"cpu_{f}" for f in SPLIT)


@contextlib.contextmanager
def _cpu_split(acc: dict[str, float]):
    """CPU time [s] (``time.process_time``) spent in ``mujoco.mj_step``, in the IK
    (``ArmIK.advance``), in ``MujocoWorld.advance`` and in ``Agent.step``, summed into ``acc``
    while the block runs, by wrapping them in this (the benchmark's) process: the control loop
    itself keeps wall-clock timers only. On a loaded machine wall time also counts the waits
    for a core, which fall on whatever runs; CPU time does not. A wrapper costs about a
    microsecond a call, charged to what it wraps."""
    import mujoco  # deferred: only for this section, as robot/ below

    from robot.ik import ArmIK  # deferred: robot/ (mujoco, pinocchio: heavy)
    from robot.world import MujocoWorld  # deferred: as above

    saved = []

    def wrap(owner, name: str, key: str) -> None:
        real = getattr(owner, name)
        saved.append((owner, name, real))

        def timed(*args, **kwargs):
            t = time.process_time()
            try:
                return real(*args, **kwargs)
            finally:
                acc[key] += time.process_time() - t

        setattr(owner, name, timed)

    for owner, name, key in ((mujoco, "mj_step", "physics"), (ArmIK, "advance", "ik"),
                             (MujocoWorld, "advance", "advance"), (Agent, "step", "cognition")):
        acc[key] = 0.0
        wrap(owner, name, key)
    try:
        yield acc
    finally:
        for owner, name, real in saved:
            setattr(owner, name, real)


def _mujoco_episode(config, label: str) -> dict:
    """One MuJoCo partial_L episode with ``config`` (a robot.world.MujocoConfig): its times
    (wall, and CPU time by part: :func:`_cpu_split`), moves, cycles and placement error."""
    # deferred: pulls in robot/ (mujoco, heavy), only for this section
    from experiments.letters import episode_row, partial_l, run

    acc: dict[str, float] = {}

    def built(world, agent) -> None:  # the world's construction (settling, IK) left out
        acc.update(dict.fromkeys(acc, 0.0))

    c0 = time.process_time()
    with _cpu_split(acc):
        e = run("t", partial_l(), "mujoco", mujoco_config=config, on_world=built)
    cpu = time.process_time() - c0
    if not e.success:
        raise RuntimeError(f"MuJoCo partial_L episode ({label}) failed: {e.failure_reason}")
    split = (acc["physics"], acc["ik"], acc["cognition"],
             acc["advance"] - acc["physics"] - acc["ik"])
    return dict(episode_row(e), cpu_s=cpu, moves=e.moves, cycles=e.cycles,
                placement_error_mm=1e3 * e.placement_error,
                physics_us_per_step=1e6 * e.physics_per_step,
                contacts_per_tick=e.contacts_mean,
                **dict(zip(CPU_SPLIT, split, strict=True)))


def mujoco(quick: bool, repeats: int) -> dict:
    """The MuJoCo partial_L episode, ``repeats`` times, each beside one with the old IK path
    (pink builds and solves the QP every control tick: ``sim.ik.lean=false``), one without
    MuJoCo's sleeping (``sim.scene.sleep=false``) and one with the weld grasp (the default is
    the friction grasp), interleaved so their ratios are measured under the same load."""
    # deferred: pulls in robot/ (mujoco, heavy), only for this section
    from experiments.letters import EPISODE_FIELDS

    # deferred: robot/ (mujoco, pinocchio: heavy), only on the MuJoCo path
    from robot.ik import IKConfig

    # deferred: robot/ (mujoco, pinocchio: heavy), only on the MuJoCo path
    from robot.world import MujocoConfig, SceneConfig

    variants = {"new": MujocoConfig(), "pink_ik": MujocoConfig(ik=IKConfig(lean=False)),
                "no_sleep": MujocoConfig(scene=SceneConfig(sleep=False)),
                "weld": MujocoConfig(grasp="weld")}
    runs: dict[str, list[dict]] = {v: [] for v in variants}
    for i in range(repeats):
        for v, config in variants.items():
            runs[v].append(_mujoco_episode(config, v))
        r = runs["new"][-1]
        cm.progress("mujoco", f"episode {i + 1}/{repeats}: wall {r['wall_s']:.2f} s, sim "
                    f"{r['sim_s']:.1f} s, RTF {r['rtf']:.1f} (pink IK: wall "
                    f"{runs['pink_ik'][-1]['wall_s']:.2f} s; no sleep: RTF "
                    f"{runs['no_sleep'][-1]['rtf']:.1f}; weld: RTF "
                    f"{runs['weld'][-1]['rtf']:.1f})")
    fields = (*EPISODE_FIELDS, "cpu_s", "placement_error_mm", "physics_us_per_step",
              "contacts_per_tick", *CPU_SPLIT)
    med = {v: {f: statistics.median(r[f] for r in rs) for f in fields} for v, rs in runs.items()}
    median, old = med["new"], med["pink_ik"]
    share = {f: median[f] / median["wall_s"] for f in SPLIT}
    label = "IK through pink every tick (sim.ik.lean=false)"
    same_run = [{"figure": f"mujoco {name}", "old": old[f], "new": median[f], "old_label": label}
                for f, name in (("wall_s", "wall [s]"), ("ik_s", "IK [s]"),
                                ("placement_error_mm", "placement error [mm]"))]
    same_run.append({"figure": "mujoco non-physics / physics", "old_label": label,
                     "old": _over_physics(old), "new": _over_physics(median)})
    same_run.append({"figure": "mujoco non-physics / physics, CPU time", "old_label": label,
                     "old": _cpu_over_physics(old), "new": _cpu_over_physics(median)})
    awake = med["no_sleep"]
    same_run += [{"figure": f"mujoco {name}", "old": awake[f], "new": median[f],
                  "old_label": "no sleeping (sim.scene.sleep=false)"}
                 for f, name in (("rtf", "RTF"), ("physics_us_per_step", "physics [us/step]"),
                                 ("contacts_per_tick", "contacts per tick"))]
    return {"layout": "partial_L", "letter": "T", "repeats": repeats, "runs": runs["new"],
            "pink_ik_runs": runs["pink_ik"], "median": median, "pink_ik_median": old,
            "no_sleep_median": awake, "weld_median": med["weld"],
            "share_of_wall": share,
            "of_physics": {f: median[f] / median["physics_s"] for f in SPLIT[1:]},
            "cpu_of_physics": {f: median[f] / median["cpu_physics_s"] for f in CPU_SPLIT[1:]},
            "same_run": same_run,
            "note": "times [s] are wall time (rtf = sim_s / wall_s; physics = MuJoCo's mj_step "
                    "timer); cpu_s = CPU time of the whole call, world construction included; "
                    "cpu_*_s = the split in CPU time (wrapped mj_step, ArmIK.advance, "
                    "MujocoWorld.advance, Agent.step; other = advance - physics - IK); "
                    "pink_ik = the same episode with the old IK path, no_sleep without MuJoCo's "
                    "sleeping, weld with the weld grasp (the default: friction), run "
                    "alternately"}


def _over_physics(m: dict) -> float:
    """(IK + cognition + other) / physics of a median row."""
    return (m["wall_s"] - m["physics_s"]) / m["physics_s"]


def _cpu_over_physics(m: dict) -> float:
    """The same in CPU time (:func:`_cpu_split`)."""
    return sum(m[f] for f in CPU_SPLIT[1:]) / m["cpu_physics_s"]


def recording(quick: bool, repeats: int) -> dict:
    # deferred: pulls in robot/ (mujoco, heavy), only for this section
    from experiments.bench_recording import bench

    # MuJoCo: each pair also records through the reference path (the same bytes), the before
    rows = [bench(sim, repeats or pairs, ["layout=partial_L"],
                  lambda t: cm.progress("recording", t), reference=sim == "mujoco")
            for sim, pairs in RECORDING_SIMS[quick]]
    label = "reference path, recorder.FAST=False"
    same_run = [{"figure": f"recording {r['sim']} on/off, {what}", "old": r[f"ref_{key}"],
                 "new": r[key], "old_label": label}
                for r in rows if "ref_ratio" in r
                for what, key in (("episode wall", "ratio"), ("CPU", "cpu_ratio"))]
    return {"layout": "partial_L", "rows": rows, "same_run": same_run,
            "note": "ratio = median over interleaved off/on pairs of on/off episode wall "
                    "time (writing run.mcap); cpu_ratio the same for CPU time, setup "
                    "included; times are medians; run.rrd is derived after the episode (rrd_s)"}


def moves(quick: bool, repeats: int) -> dict:
    """Move counts of the solver variants on the shipped layouts and letters (kinematic)."""
    k = load_knowledge(cm.K)
    goal_t = "(letter-t ?b1 ?b2 ?b3 ?b4 ?b5 ?b6 ?b7)"

    def count(lay, goal, variant, grounding="none", seed=0):
        a = Agent(k, parse_goal(goal), AgentConfig(SolverConfig(variant, grounding, seed)), BLOCKS)
        for _ in run_episode(a, KinematicWorld(lay), 800):
            pass
        return a.moves if a.success else "fail"

    def lay_of(name, **gen):
        data = yaml.safe_load((cm.ROOT / "conf/layout" / f"{name}.yaml").read_text())
        if gen:
            data["generator"] = {**data["generator"], **gen}
        return from_mapping(data, name)

    layouts = [("partial_L", lay_of("partial_L")), ("complete_T", lay_of("complete_T")),
               ("scattered (7)", lay_of("scattered"))]
    layouts += [(f"random (7, seed {s})", lay_of("random", seed=s)) for s in range(5)]
    variants = (("extended", "none"), ("optimal", "none"), ("original", "none"),
                ("original", "name"), ("original", "random"))
    t_rows = []
    for name, lay in layouts:
        t_rows.append({"layout": name, **{f"{v}/{g}": count(lay, goal_t, v, g)
                                          for v, g in variants}})
        cm.progress("moves", f"T on {name}")
    letters = sorted((c.head.pred, c.head.arity) for c in k.concepts
                     if c.head.pred.startswith("letter-"))
    l_rows = []
    for pred, n in letters:
        lay = lay_of("scattered", count=n)
        goal = f"({pred} " + " ".join(f"?x{i}" for i in range(1, n + 1)) + ")"
        l_rows.append({"letter": pred, "blocks": n, **{
            f"{v}/{g}": count(lay, goal, v, g)
            for v, g in (("extended", "none"), ("optimal", "none"), ("original", "name"))}})
        cm.progress("moves", f"{pred} from scattered")
    return {"letter_t": t_rows, "letters": l_rows,
            "note": "fail = run ended unsuccessful; original/none = the underspecified goal"}


def episode_rows(d: dict) -> list[tuple[str, str, str]]:
    out = []
    for r in d["rows"]:
        g = "" if r["grounding"] == "none" else f", grounding={r['grounding']}"
        out.append(("kinematic episode, partial_L", f"{r['solver']}{g}",
                    f"{r['episodes_per_s']:.1f} episodes/s ({cm.g3(r['ms'])} CPU ms, {r['moves']} "
                    f"moves, {r['cycles']} cycles, {cm.g3(r['ms_per_cycle'])} ms/cycle)"))
    return out


def mujoco_rows(d: dict) -> list[tuple[str, str, str]]:
    out = []
    m, s = d["median"], d["share_of_wall"]
    out.append(("MuJoCo episode, partial_L", f"median of {d['repeats']}",
                f"{m['wall_s']:.2f} s wall for {m['sim_s']:.1f} s sim, RTF {m['rtf']:.1f} "
                f"(build {m['build_s']:.2f} s; CPU {m['cpu_s']:.2f} s with the build)"))
    out.append(("MuJoCo episode, partial_L", "split of wall",
                ", ".join(f"{label} {100 * s[f]:.0f} %" for f, label in (
                    ("physics_s", "physics"), ("ik_s", "IK"), ("cognition_s", "cognition"),
                    ("other_s", "other")))))
    if "of_physics" in d:
        p = d["of_physics"]
        out.append(("MuJoCo episode, partial_L", "non-physics / physics",
                    f"{100 * sum(p.values()):.0f} % (IK {100 * p['ik_s']:.0f} %, cognition "
                    f"{100 * p['cognition_s']:.0f} %, other {100 * p['other_s']:.0f} %); "
                    f"placement error {d['median']['placement_error_mm']:.2f} mm"))
    if "cpu_of_physics" in d:
        p, c = d["cpu_of_physics"], d["median"]["cpu_physics_s"]
        out.append(("MuJoCo episode, partial_L", "non-physics / physics, CPU time",
                    f"{100 * sum(p.values()):.0f} % of {c:.2f} s physics (IK "
                    f"{100 * p['cpu_ik_s']:.0f} %, cognition {100 * p['cpu_cognition_s']:.0f} "
                    f"%, other {100 * p['cpu_other_s']:.0f} %)"))
    for key, label in (("no_sleep_median", "without sleeping"), ("weld_median", "weld grasp")):
        if key in d:
            o = d[key]
            out.append(("MuJoCo episode, partial_L", label,
                        f"RTF {o['rtf']:.1f} (default {m['rtf']:.1f}), physics "
                        f"{o['physics_us_per_step']:.1f} us/step (default "
                        f"{m['physics_us_per_step']:.1f}), {o['contacts_per_tick']:.1f} contacts "
                        f"per tick (default {m['contacts_per_tick']:.1f})"))
    return out


def recording_rows(d: dict) -> list[tuple[str, str, str]]:
    out = []
    for r in d["rows"]:
        out.append((f"recording, {r['sim']} partial_L", f"on/off, {r['repeat']} pairs",
                    f"x{r['ratio']:.2f} episode wall ({r['off_s']:.3f} s -> "
                    f"{r['on_s']:.3f} s), x{r['cpu_ratio']:.2f} CPU with setup "
                    f"({r['cpu_off_s']:.3f} s -> {r['cpu_on_s']:.3f} s)"))
        if "ref_ratio" in r:
            out.append((f"recording, {r['sim']} partial_L", "reference path, same pairs",
                        f"x{r['ref_ratio']:.2f} episode wall ({r['ref_on_s']:.3f} s), "
                        f"x{r['ref_cpu_ratio']:.2f} CPU (the same bytes)"))
        out.append((f"recording, {r['sim']} partial_L", "bytes per run",
                    f"run.mcap {cm.mb(r['mcap_bytes'])}, run.rrd {cm.mb(r['rrd_bytes'])} "
                    f"(derived in {r['rrd_s']:.2f} s)"))
    return out


def moves_rows(d: dict) -> list[tuple[str, str, str]]:
    out = []
    keys = [k for k in d["letter_t"][0] if k != "layout"]
    for key in keys:
        fixed = [r for r in d["letter_t"] if not r["layout"].startswith("random")]
        rand = [r for r in d["letter_t"] if r["layout"].startswith("random")]
        text = ", ".join(f"{r['layout']} {r[key]}" for r in fixed)
        if rand:
            text += f", random (7, seeds 0-{len(rand) - 1}) " + "/".join(
                str(r[key]) for r in rand)
        out.append(("moves, T (kinematic)", _variant(key), text))
    keys = [k for k in d["letters"][0] if k not in ("letter", "blocks")]
    for key in keys:
        out.append(("moves, letters from scattered", _variant(key),
                    ", ".join(f"{r['letter'].removeprefix('letter-').upper()} {r[key]}"
                              for r in d["letters"])))
    return out


def episode_figures(d: dict) -> dict[str, float]:
    """Before/after figures: CPU ms per kinematic episode by solver."""
    return {f"kinematic episode {r['solver']}/{r['grounding']} [ms]": r["ms"] for r in d["rows"]}


def mujoco_figures(d: dict) -> dict[str, float]:
    """Before/after figures: the median MuJoCo episode and its split."""
    m = d["median"]
    out = {"mujoco wall [s]": m["wall_s"], "mujoco RTF": m["rtf"]}
    out.update({f"mujoco {f.removesuffix('_s')} [s]": m[f]
                for f in ("physics_s", "ik_s", "cognition_s", "other_s")})
    out["mujoco non-physics / physics"] = _over_physics(m)
    if "cpu_physics_s" in m:
        out.update({f"mujoco CPU {f.removeprefix('cpu_').removesuffix('_s')} [s]": m[f]
                    for f in CPU_SPLIT})
        out["mujoco CPU non-physics / physics"] = _cpu_over_physics(m)
    if "placement_error_mm" in m:
        out["mujoco placement error [mm]"] = m["placement_error_mm"]
    if "physics_us_per_step" in m:
        out["mujoco physics [us/step]"] = m["physics_us_per_step"]
    if "weld_median" in d:
        out["mujoco weld RTF"] = d["weld_median"]["rtf"]
        out["mujoco weld physics [us/step]"] = d["weld_median"]["physics_us_per_step"]
    return out


def recording_figures(d: dict) -> dict[str, float]:
    """Before/after figures: recording on/off ratio per sim."""
    return {f"recording {r['sim']} on/off": r["ratio"] for r in d["rows"]}


def _variant(key: str) -> str:
    """``original/name`` -> ``original, grounding=name``; ``original/none`` -> underspecified."""
    solver, grounding = key.split("/")
    if grounding != "none":
        return f"{solver}, grounding={grounding}"
    return "original (underspecified goal)" if solver == "original" else solver


def moves_text(d: dict) -> str:
    """The two move-count tables of the README."""
    lines = ["moves for the T (fail = run ended unsuccessful; original = underspecified goal)",
             "| layout | extended | optimal | original | original, grounding=name "
             "| original, grounding=random (seed 0) |", "|---|---|---|---|---|---|"]
    lines += ["| " + " | ".join(str(v) for v in r.values()) + " |" for r in d["letter_t"]]
    lines += ["", "| letter from scattered | blocks | extended | optimal | original, "
              "grounding=name |", "|---|---|---|---|---|"]
    lines += ["| " + " | ".join(str(v) for v in r.values()) + " |" for r in d["letters"]]
    return "\n".join(lines)
