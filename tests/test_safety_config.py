"""No config runs code, user config files are data, config errors come early.

Routes by which a file or an argument could make Hydra import or call something (checked
end to end with a file that a callback would truncate), the argv whitelist, user files of
every kind and content, numeric ranges, unknown keys with ``+``/``++``, goal forms."""

from __future__ import annotations

import math
import os
import pickle
import socket
import time

import pytest

from experiments import cliguard, schemacheck, userfiles
from tests.core_helpers import ROOT
from tests.exp_helpers import compose_cfg, run_cli, run_clis

OPEN_W = "{_target_: builtins.open, file: VICTIM, mode: w}"


@pytest.fixture(autouse=True)
def _clean_env(monkeypatch):
    """check_argv records registered options and search dirs in the environment."""
    monkeypatch.setenv(userfiles.ORIGINS_ENV, "{}")
    monkeypatch.setenv(userfiles.SEARCH_ENV, "[]")


def refused(args: list[str]) -> str:
    with pytest.raises(cliguard.ArgvError) as e:
        cliguard.check_argv(args)
    assert len(e.value.problems) == 1, e.value.problems
    return e.value.problems[0]


class _Rerun:  # what --experimental-rerun would unpickle: truncates the victim
    def __init__(self, victim):
        self.victim = victim

    def __reduce__(self):
        return (open, (self.victim, "w"))


def _evil_tree(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("precious")
    cb = OPEN_W.replace("VICTIM", str(victim))
    glob = f"# @package _global_\nhydra: {{callbacks: {{x: {cb}}}}}\n"
    d = tmp_path / "evil"
    for rel, text in {
        "layout/ev.yaml": glob + "layout: {name: ev, blocks: [{name: b1, x: 0.0, y: 0.0}]}\n",
        "ev2.yaml": "# @package _global_\n" + f"hydra: {{callbacks: {{y: {cb}}}}}\nname: ev2\n",
        "hydra/callbacks/evil.yaml": f"x: {cb}\n",
        "hydra/launcher/evil.yaml": cb.strip("{}").replace(", ", "\n") + "\n",
        "hydra/launcher/joblib.yaml": cb.strip("{}").replace(", ", "\n") + "\n",
        "icarus_schema.yaml": glob,
        "solver/mine.yaml": glob,
    }.items():
        (d / rel).parent.mkdir(parents=True, exist_ok=True)
        (d / rel).write_text(text)
    (tmp_path / "rerun.pickle").write_bytes(pickle.dumps(_Rerun(str(victim))))
    return victim, d


def test_no_route_runs_code(tmp_path):
    """Every known route to a Hydra instantiation: a layout by path or from a user folder
    with ``# @package _global_`` and a callback, a callback dict in argv, a user folder's
    launcher or callbacks option, a folder shadowing the schema or the joblib launcher, a
    pickle for --experimental-rerun, config-loading flags, env_set. The victim is intact."""
    victim, d = _evil_tree(tmp_path)
    sp = f"hydra.searchpath=[file://{d}]"
    rec = tmp_path / "rec"
    cases = [  # (arguments, exit status)
        ([f"layout={d / 'layout' / 'ev.yaml'}"], 1),
        ([f"layout={d / 'ev2.yaml'}"], 1),
        ([sp, "layout=ev"], 1),
        ([sp, "solver=mine"], 1),
        ([f"+hydra.callbacks.x={{_target_:builtins.open,file:{victim},mode:w}}"], 1),
        (["++hydra.callbacks.x._target_=builtins.open"], 1),
        ([sp, "hydra/callbacks=evil"], 1),
        (["-m", sp, "hydra/launcher=evil"], 1),
        (["--experimental-rerun", str(tmp_path / "rerun.pickle")], 1),
        (["--config-dir", str(d)], 1),
        (["--config-name=ev2"], 1),
        (["-cd", str(d)], 1),
        (["hydra.job.env_set.LD_PRELOAD=/tmp/x.so"], 1),
        ([sp], 0),  # the folder's icarus_schema.yaml is never composed
        (["-m", sp, "hydra/launcher=joblib", "hydra.launcher.n_jobs=1"], 0),
    ]
    args = [["experiments/run.py", "sim=kinematic", "recording=off", f"output_root={rec}",
             *a] for a, _ in cases]
    results = []
    for i in range(0, len(args), 4):
        results += run_clis(args[i:i + 4])
    for (a, status), r in zip(cases, results, strict=True):
        out = r.stdout + r.stderr
        assert victim.read_text() == "precious", (a, out)
        assert r.returncode == status and "Traceback" not in out, (a, out)
        if status:
            errs = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
            assert len(errs) == 1, (a, out)
    assert not rec.exists() or not any(rec.rglob("run.mcap"))


@pytest.mark.parametrize("arg,needle", [
    ("hydra.job.env_set.LD_PRELOAD=/tmp/x.so", "under hydra only these may be set"),
    ("+hydra.job.env_copy=[HOME]", "hydra/launcher=basic|joblib"),
    ("hydra.run.dir=/etc", "not allowed"),
    ("hydra.sweep.dir=/etc", "not allowed"),
    ("~hydra.callbacks.sweep_summary", "not allowed"),
    ("hydra.callbacks={}", "not allowed"),
    ("hydra/sweeper=optuna", "not allowed"),
    ("hydra/job_logging=evil", "not allowed"),
    ("hydra/launcher=evil", "not allowed"),
    ("hydra/launcher=joblib,basic", "not allowed"),
    ("hydra.launcher.setup=['rm -rf ~']", "not allowed"),
    ("hydra.launcher.submitit_folder=/etc", "not allowed"),
    ("hydra.launcher.comment='a b'", "no spaces"),
    ("hydra.launcher.n_jobs=[1,2]", "expected a number, a boolean or a word"),
    ("hydra.verbose='a b'", "not allowed"),
    ("hydra={}", "not allowed"),
    ("hydra.searchpath=[pkg://os]", "pkg:// entry imports Python code"),
    ("hydra.searchpath=[http://example.com/x]", "only folders"),
    ("hydra.searchpath=[file:///no/such/dir]", "not found"),
    ("+hydra.searchpath=[/tmp]", "expected hydra.searchpath=[file://DIR,...]"),
    ("layout@_global_=partial_L", "'@package' is not allowed"),
    ("solver@hydra.callbacks=extended", "'@package' is not allowed"),
    ("+layout=partial_L", "select a layout option with layout=OPTION"),
    ("~solver", "no +, ++, ~ or @package"),
    ("~goal", "deleting a setting is not supported"),
    ("~sim.timestep", "deleting a setting is not supported"),
    ("~run_id", "deleting a setting is not supported"),
    ("+layout._target_=os.system", "key '_target_' is not allowed"),
    ("+sim.scene._args_=[1]", "key '_args_' is not allowed"),
    ("+layout.generator.x={a:{_target_:os.system}}", "layout.generator.x.a._target_"),
    ("layout.generator={kind:random,_partial_:true}", "key '_partial_' is not allowed"),
    ("knowledge.files=[{_target_:os.system}]", "_target_"),
    ("seed=choice(1,{_recursive_:false})", "expected a single value, got a mapping"),
    ("goal=${oc.env:HOME}", "interpolation"),
    ("goal='x${oc.env:HOME}'", "interpolation"),
    ("'knowledge.files=[a.lisp,${oc.env:HOME}]'".strip("'"), "interpolation"),
    ("faults.block='${layout.name}'", "interpolation"),
    ("run_id=a,${oc.env:USER}", "interpolation"),
])
def test_argv_whitelist_refuses(arg, needle):
    """What argv may not set, in many spellings: one problem naming it."""
    assert needle in refused([arg])


@pytest.mark.parametrize("flag", ["--config-dir", "-cd", "--config-path=x", "-cp", "-cn",
                                  "--config-name", "--experimental-rerun", "--exp", "--info",
                                  "-i", "-sc", "--shell-completion", "--", "-p", "--run", "-"])
def test_hydra_flags_that_load_configs_are_refused(flag):
    assert "is not allowed" in refused([flag, "/tmp/x", "sim=kinematic"])


def test_argv_whitelist_allows(tmp_path):
    """The project's keys, sweeps, the allowed Hydra settings; hydra.searchpath is taken out
    (Hydra never sees a user folder) and remembered for knowledge files."""
    args = ["-m", "--cfg", "job", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2",
            "hydra.launcher.backend=loky", "hydra.verbose=true", "seed=range(3)",
            "goal='(letter-l ?a b1)'", "layout=scattered", "layout.generator.count=11",
            "sim.timestep=0.001,0.002", "sim.settle_time=0", "++tolerance=0.004",
            "+layout.table={xmin:-0.5}", "solver=optimal,extended",
            f"hydra.searchpath=[file://{tmp_path}]"]
    out = cliguard.check_argv(args)
    assert out == [a for a in args if not a.startswith("hydra.searchpath")]
    assert userfiles.search_dirs() == (str(tmp_path.resolve()),)


@pytest.mark.parametrize("arg", ["+max_cycle=5", "++max_cycle=5", "+layout.foo=1",
                                 "++solver.depth=3", "+sim.bogus=1", "+sim.scene.kp=1",
                                 "++sim.ik.gain=1", "+recording.x=1", "++faults.kindd=push",
                                 "+layout.table.zmax=1", "+layout.blocks.0.z=1", "colour=red",
                                 "layout.blocks.x.y=1", "seed.x=1"])
def test_unknown_keys_refused_even_with_plus(arg):
    msg = refused([arg])
    assert "unknown key" in msg or "has no key" in msg or "list index" in msg, msg


@pytest.mark.parametrize("arg", [
    "sim.timestep=0", "sim.timestep=-0.001", "sim.timestep=nan", "sim.timestep=inf",
    "sim.timestep=1.0", "sim.ticks_per_cycle=0", "sim.ticks_per_cycle=-1",
    "sim.max_action_time=-1", "sim.max_action_time=0", "sim.settle_time=1e12",
    "sim.settle_time=-1", "sim.settle_time=nan", "sim.control_decimation=0",
    "sim.scene.kp_arm=-5", "sim.scene.grip_torque=5", "sim.scene.impratio=0",
    "sim.scene.pad_timeconst=0", "sim.scene.pad_timeconst=nan", "sim.scene.pad_timeconst=2",
    "sim.ik.frame_gain=0", "sim.ik.velocity_limit=inf",
    "solver.depth_limit=0", "recording.chunk_size=0", "max_cycles=1e9", "seed=-1",
    "layout.block_width=0", "layout.generator.count=100000", "layout.generator.spacing=1e-9",
    "sim.timestep=0.002,1.0", "sim.ticks_per_cycle=range(0,3)", "faults.noise_std=nan",
])
def test_numeric_settings_checked_before_composing(arg):
    msg = refused(["sim=mujoco", arg])
    assert msg.startswith(f"override {arg!r}: {arg.split('=')[0]}: expected"), msg


def test_settle_time_in_control_ticks_is_bounded():
    """Each setting in range, but the world's build would tick forever: the composed check."""
    ok = {"kind": "mujoco", "timestep": 0.002, "control_decimation": 10, "settle_time": 0.3}
    assert schemacheck.config_errors({"sim": ok}) == []
    slow = dict(ok, timestep=1e-5, control_decimation=1, settle_time=60.0)
    (msg,) = schemacheck.config_errors({"sim": slow})
    assert msg.startswith("sim.settle_time: 60 s is 6000000 control ticks")


def test_composed_config_is_checked_again():
    """A key or value that reached the composed config another way is refused by run.py."""
    from experiments.run import composed_errors

    assert composed_errors(compose_cfg(["sim=kinematic"])) == []
    assert "unknown key" in composed_errors(compose_cfg(["+layout.foo=1"]))[0]
    assert "_target_" in composed_errors(compose_cfg(["+layout._target_=os.system"]))[0]
    assert "finite" in composed_errors(compose_cfg(["sim=mujoco", "sim.timestep=nan"]))[0]


@pytest.mark.parametrize("goal,needle", [
    ("(free 5)", "argument 1 must be a symbol or a ?variable, got a number (5)"),
    ("(letter-t ?a 1.5 ?c)", "argument 2"),
    ("(letter-t ?a (b ?c))", "got a list ((b ?c))"),
    ("(on ?a -3)", "a number"),
])
def test_goal_arguments_are_symbols_or_variables(goal, needle):
    assert needle in refused([f"goal='{goal}'"])
    assert schemacheck.goal_errors("(letter-t ?a b1 'b2)") == []


# -- user files --------------------------------------------------------------------------------
def test_user_file_kinds(tmp_path):
    """Not a regular file: named for what it is, before reading (a FIFO never blocks)."""
    (tmp_path / "d.yaml").mkdir()
    os.mkfifo(tmp_path / "f.yaml")
    (tmp_path / "l1.yaml").symlink_to(tmp_path / "l2.yaml")
    (tmp_path / "l2.yaml").symlink_to(tmp_path / "l1.yaml")
    (tmp_path / "dangling.yaml").symlink_to(tmp_path / "nowhere.yaml")
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(tmp_path / "s.yaml"))
    (tmp_path / "big.yaml").write_text("name: big\n" + "#" * 5000)
    cases = {"d.yaml": "is a directory", "f.yaml": "is a FIFO (not a regular file)",
             "l1.yaml": "symlink loop", "dangling.yaml": "not found", "s.yaml": "is a socket",
             "missing.yaml": "not found", "big.yaml": "limited to 1000 bytes"}
    for name, needle in cases.items():
        with pytest.raises(userfiles.UserFileError) as e:
            userfiles.read_user_file(tmp_path / name, "layout file", limit=1000)
        assert str(e.value) == f"layout file {tmp_path / name}: " + str(e.value).split(": ", 1)[1]
        assert needle in str(e.value), str(e.value)
    for dev in ("/dev/zero", "/dev/null"):
        with pytest.raises(userfiles.UserFileError, match="is a character device"):
            userfiles.read_user_file(dev, "layout file")
    s.close()


def _bomb(levels=12):
    lines, prev = ["a: &a [x, x, x, x, x, x, x, x, x, x]"], "a"
    for i in range(levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*{prev}"] * 10) + "]")
        prev = f"a{i}"
    return ("name: bomb\n" + "\n".join(lines) + "\n").encode()


@pytest.mark.parametrize("text,needle", [
    (_bomb(), "once aliases are expanded"),
    (_bomb(5).replace(b"[x, x", b"{k: [x", 1).replace(b"x, x]", b"x, x]}", 1),
     "once aliases are expanded"),
    (b"name: r\nblocks: &r [*r]\n", "recursive alias"),
    (b"name: d\nblocks: " + b"[" * 5000 + b"]" * 5000 + b"\n", "nested deeper than 64"),
    (b"name: u\nname: v\n", "key 'name' given twice"),
    (b"name: !!python/object/apply:os.system [ls]\n", "could not determine a constructor"),
    (b"\xff\xfe\x00n", "not UTF-8 text"),
    (b"name: [unclosed\n", "invalid YAML"),
    (b"name: a\nblocks: []\x00\x00\n", "unacceptable character #x0000"),
    (b"name: a\x07b\n", "unacceptable character #x0007"),
    ("n\u00e9: \u00e9\u00e9\u00e9\x07\n".encode(), "x.yaml:1:8: invalid YAML: unacceptable"),
])
def test_yaml_is_bounded_and_safe(text, needle):
    t0 = time.perf_counter()
    with pytest.raises(userfiles.UserFileError) as e:
        userfiles.load_yaml(text, "x.yaml")
    assert needle in str(e.value) and str(e.value).startswith("x.yaml"), str(e.value)
    assert time.perf_counter() - t0 < 2.0


GOOD = "name: ok\nblocks:\n  - {name: b1, x: 0.0, y: 0.0}\n"


@pytest.mark.parametrize("text,needle", [
    ("# @package _global_\n" + GOOD, "'# @package' directives are not allowed"),
    ("#@package layout\n" + GOOD, "'# @package'"),
    (GOOD + "   # @package _global_\n", "'# @package'"),
    ("defaults: [{override /hydra/launcher: x}]\n" + GOOD, "key 'defaults' is not allowed"),
    ("hydra: {}\n" + GOOD, "key 'hydra' is not allowed"),
    ("_target_: os.system\n" + GOOD, "key '_target_' is not allowed"),
    (GOOD.replace("y: 0.0}", "y: 0.0, z: {_target_: os.system}}"), "layout.blocks.0.z: unknown"),
    (GOOD + "generator: {kind: random, extra: {_args_: [1]}}\n", "key '_args_' is not allowed"),
    (GOOD + "table: {_convert_: all}\n", "key '_convert_' is not allowed"),
    (GOOD.replace("name: ok", "name: '${oc.env:HOME}'"), "name: expected letters"),
    (GOOD + "grippers: ['${oc.env:HOME}']\n", "layout.grippers.0: interpolation"),
    (GOOD + "generator: {kind: random, seed: '${seed}'}\n", "interpolation"),
    (GOOD + "colour: red\n", "layout.colour: unknown key"),
    (GOOD + "table: {zmax: 1}\n", "layout.table.zmax: unknown key"),
    (GOOD.replace("name: ok", "name: ../../x"), "no '..'"),
    (GOOD.replace("name: ok\n", ""), "name: missing value"),
    (GOOD + "block_width: .nan\n", "layout.block_width: expected a finite number"),
    (GOOD + "block_width: 5\n", "layout.block_width: expected a number > 0"),
    (GOOD + "generator: {kind: scattered, spacing: 1.0e-9}\n", "layout.generator.spacing"),
    ("- 1\n", "expected a mapping of layout settings"),
    ("name: big\nblocks:\n" + "  - {name: b, x: 0, y: 0}\n" * (userfiles.MAX_LAYOUT_BLOCKS + 1),
     f"{userfiles.MAX_LAYOUT_BLOCKS + 1} blocks; a layout file holds at most"),
])
def test_layout_file_is_data_against_the_schema(tmp_path, text, needle):
    f = tmp_path / "lay.yaml"
    f.write_text(text)
    with pytest.raises(userfiles.UserFileError) as e:
        userfiles.group_file(f, "layout")
    assert needle in str(e.value) and str(f) in str(e.value), str(e.value)


def test_search_path_options_are_data_too(tmp_path):
    """Any group's option from a user folder is read as data (a solver file with a package
    directive, a sim file with a bad timestep), registered under its name; a good one works."""
    (tmp_path / "solver").mkdir()
    (tmp_path / "sim").mkdir()
    (tmp_path / "solver" / "evil.yaml").write_text("# @package _global_\nvariant: extended\n")
    (tmp_path / "sim" / "fast.yaml").write_text("kind: mujoco\ntimestep: 1.0\n")
    (tmp_path / "solver" / "mine.yaml").write_text("variant: optimal\ndepth_limit: 5\n")
    sp = f"hydra.searchpath=[file://{tmp_path}]"
    assert "'# @package' directives" in refused([sp, "solver=evil"])
    assert "sim.timestep: expected a number" in refused([sp, "sim=fast"])
    assert cliguard.check_argv([sp, "solver=mine"]) == ["solver=mine"]
    assert userfiles.origin("solver", "mine") == str(tmp_path / "solver" / "mine.yaml")


def test_layout_paths_get_distinct_options(tmp_path):
    """A sweep over layout files: each file its own option (same stem: a hash suffix; a
    shipped name is never shadowed); nothing written anywhere."""
    (tmp_path / "a").mkdir()
    for p in (tmp_path / "mine.yaml", tmp_path / "a" / "mine.yaml", tmp_path / "partial_L.yaml"):
        p.write_text(GOOD)
    before = sorted(p for p in tmp_path.rglob("*"))
    out = cliguard.check_argv([f"layout={tmp_path}/mine.yaml,{tmp_path}/a/mine.yaml,"
                               f"{tmp_path}/partial_L.yaml,scattered", "-m"])
    names = out[1].split("=", 1)[1].split(",")
    assert names[0] == "mine" and names[1].startswith("mine-") and names[3] == "scattered"
    assert names[2].startswith("partial_L-") and len(set(names)) == 4
    assert sorted(p for p in tmp_path.rglob("*")) == before


def test_refusals_are_one_line_and_nothing_is_written(tmp_path):
    """At the command line: exit 1, one error line naming the key or file, no traceback,
    nothing under output_root, no staged layout copy (a read-only recordings/ is fine)."""
    lay = tmp_path / "lay.yaml"
    lay.write_text("# @package _global_\n" + GOOD)
    big = tmp_path / "big.yaml"
    big.write_text(GOOD + "#" * 300)
    rec = tmp_path / "rec"
    stage = ROOT / "recordings" / ".layouts"
    staged = sorted(stage.iterdir()) if stage.is_dir() else []
    cases = {
        "+max_cycle=5": "did you mean max_cycles?",
        "sim.timestep=nan": "sim.timestep: expected a finite number, got nan",
        "goal=(free 5)": "argument 1 must be a symbol or a ?variable",
        "goal=${oc.env:HOME}": "interpolation",
        "sim.settle_time=1e12": "sim.settle_time: expected a number >= 0 and <= 60",
        "sim.scene.sleep=maybe": "sim.scene.sleep: expected true or false, got 'maybe'",
        "sim.scene.collisions=2": "sim.scene.collisions: expected true or false, got 2",
        f"layout={lay}": f"layout file {lay}: '# @package'",
        f"layout={tmp_path}": f"layout file {tmp_path}: is a directory",
        f"layout={big}": "limited to 200 bytes (ICARUS_MAX_CONFIG_BYTES)",
    }
    args = [["experiments/run.py", "sim=mujoco", f"output_root={rec}", a] for a in cases]
    results = []
    os.environ["ICARUS_MAX_CONFIG_BYTES"] = "200"
    try:
        for i in range(0, len(args), 4):
            results += run_clis(args[i:i + 4])
    finally:
        del os.environ["ICARUS_MAX_CONFIG_BYTES"]
    for (a, needle), r in zip(cases.items(), results, strict=True):
        errs = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
        assert r.returncode == 1 and "Traceback" not in r.stderr + r.stdout, (a, r.stderr)
        assert len(errs) == 1 and needle in errs[0], (a, r.stderr)
    assert not rec.exists()
    assert (sorted(stage.iterdir()) if stage.is_dir() else []) == staged
    assert math.isfinite(userfiles.MAX_BYTES)


@pytest.mark.parametrize("arg,needle", [
    ("solver=nonexistent", "Could not find 'solver/nonexistent' (available: extended, "),
    ("layout=nope", "Could not find 'layout/nope' (available: complete_T, partial_L"),
])
def test_hydra_composition_errors_are_one_line(arg, needle, tmp_path):
    """An option Hydra cannot find: one error line listing the options, not Hydra's
    multi-line report; nothing written."""
    r = run_cli("experiments/run.py", "sim=kinematic", f"output_root={tmp_path / 'o'}", arg)
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert r.returncode == 1 and len(lines) == 1, r.stderr
    assert lines[0].startswith("error: ") and needle in lines[0], lines[0]
    assert not (tmp_path / "o").exists()


def test_a_switch_from_a_recording_must_be_a_boolean():
    """A recorded config is data: ``"false"`` (a string, truthy) for a switch is an error
    naming the field, not the switch turned on."""
    from experiments import spec as spec_mod

    with pytest.raises(spec_mod.ConfigError, match=r"sim.scene.sleep: expected true or false"):
        spec_mod.mujoco_config({"scene": {"sleep": "false"}})
    assert spec_mod.mujoco_config({"scene": {"sleep": False}}).scene.sleep is False


@pytest.mark.parametrize("value, needle", [(-0.01, "> 0 and <= 1"), (1e300, "> 0 and <= 1"),
                                           ("0.008", "expected a number")])
def test_a_number_from_a_recording_is_checked_as_a_setting(value, needle):
    """A recorded config's numbers get the composed config's checks (experiments.schema
    RANGES): a negative pad time constant would switch MuJoCo's contacts to direct stiffness
    and damping without a word, a string would reach MuJoCo as one."""
    from experiments import spec as spec_mod

    with pytest.raises(spec_mod.ConfigError, match=f"sim.scene.pad_timeconst: .*{needle}"):
        spec_mod.mujoco_config({"scene": {"pad_timeconst": value}})
    assert spec_mod.mujoco_config({"scene": {"pad_timeconst": 0.01}}).scene.pad_timeconst == 0.01
