"""A sweep job's config derived from a composed job of the same shape equals Hydra's own full
composition of it; another shape (a group, an edited config file) is composed afresh."""

from __future__ import annotations

import gc
import shutil
import weakref
from types import SimpleNamespace

import pytest
from hydra import initialize_config_dir
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from hydra.errors import ConfigCompositionException
from hydra.types import RunMode
from omegaconf import OmegaConf

from experiments import hydracompose, schema, sweepdirs, userfiles
from tests.exp_helpers import CONF

BASE = ["hydra/launcher=joblib", "hydra.launcher.n_jobs=1", "sim=kinematic"]


@pytest.fixture()
def loader(tmp_path):
    """Hydra's config loader over a copy of conf/ (so a test may edit a file)."""
    schema.register()
    sweepdirs.register()
    hydracompose.install()
    hydracompose._templates.clear()
    hydracompose._handover.clear()
    conf = tmp_path / "conf"
    shutil.copytree(CONF, conf)
    with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
        yield GlobalHydra.instance().config_loader(), conf


def _compose(loader, overrides, full: bool):
    fn = hydracompose._original if full else hydracompose._load
    return fn(loader, "config", overrides, RunMode.RUN)


def _same(a, b) -> None:
    assert OmegaConf.to_yaml(a) == OmegaConf.to_yaml(b)
    assert OmegaConf.is_struct(a) == OmegaConf.is_struct(b)
    assert a.hydra.sweep.dir == b.hydra.sweep.dir  # resolved: from hydra.overrides.task
    assert a.hydra.job.override_dirname == b.hydra.job.override_dirname


def test_derived_job_equals_full_composition(loader):
    ld, _ = loader
    _compose(ld, [*BASE, "seed=0", "max_cycles=100", "solver.depth_limit=5"], full=False)
    n = hydracompose.stats["derived"]
    for values in (["seed=7", "max_cycles=3", "solver.depth_limit=9"],
                   ["seed=123", "max_cycles=600", "solver.depth_limit=1"]):
        derived = _compose(ld, [*BASE, *values], full=False)
        _same(derived, _compose(ld, [*BASE, *values], full=True))
        assert derived.seed == int(values[0].split("=")[1])
        assert list(derived.hydra.overrides.task) == ["sim=kinematic", *values]
    assert hydracompose.stats["derived"] == n + 2


def test_other_shapes_are_composed(loader):
    ld, conf = loader
    _compose(ld, [*BASE, "seed=0"], full=False)
    n = hydracompose.stats["composed"]
    # a config group choice changes the defaults list: composed, and equal to Hydra's
    _same(_compose(ld, [*BASE, "layout=complete_T", "seed=1"], full=False),
          _compose(ld, [*BASE, "layout=complete_T", "seed=1"], full=True))
    assert hydracompose.stats["composed"] == n + 1
    # an edited config file: a new shape, its new value seen
    path = conf / "config.yaml"
    path.write_text(path.read_text().replace("max_cycles: 600", "max_cycles: 599"))
    cfg = _compose(ld, [*BASE, "seed=2"], full=False)
    assert cfg.max_cycles == 599 and hydracompose.stats["composed"] == n + 2


def test_bad_value_fails_as_in_hydra(loader):
    ld, _ = loader
    _compose(ld, [*BASE, "seed=0"], full=False)
    for full in (True, False):
        with pytest.raises((ConfigCompositionException, Exception)) as exc:
            _compose(ld, [*BASE, "seed=abc"], full=full)
        assert "seed" in str(exc.value) or "abc" in str(exc.value)


def test_option_registered_again_is_a_new_shape(loader):
    """A user option registered again with other data (a layout file edited between two
    sweeps of one process) is composed afresh, not derived from the old data's template."""
    ld, _ = loader
    blocks = [{"name": "b1", "x": 0.0, "y": 0.0}]
    userfiles.register("layout", "rv_user", {"name": "rv_user", "blocks": blocks}, "/nowhere")
    _compose(ld, [*BASE, "layout=rv_user", "seed=0"], full=False)
    blocks = [{"name": "b9", "x": 0.1, "y": 0.0}]
    userfiles.register("layout", "rv_user", {"name": "rv_user", "blocks": blocks}, "/nowhere")
    fast = _compose(ld, [*BASE, "layout=rv_user", "seed=1"], full=False)
    _same(fast, _compose(ld, [*BASE, "layout=rv_user", "seed=1"], full=True))
    assert fast.layout.blocks[0].name == "b9"


def test_checked_configs_of_an_aborted_sweep_are_not_handed_over(loader, tmp_path,
                                                                 monkeypatch):
    """A config checked for a sweep whose jobs never ran is not given to a later sweep's
    launcher (its hydra.runtime.cwd, its environment are of that time)."""
    ld, _ = loader
    master = hydracompose._original(ld, "config", [*BASE, "seed=0,1"], RunMode.MULTIRUN)
    sweeper = SimpleNamespace(hydra_context=None, config_loader=ld, config=master)
    hydracompose._check_batch(sweeper, [["seed=0"], ["seed=1"]])  # then aborted
    monkeypatch.chdir(tmp_path)
    hydracompose._check_batch(sweeper, [["seed=5"]])  # the next sweep
    cfg = ld.load_sweep_config(master, ["seed=0"])
    assert cfg.hydra.runtime.cwd == str(tmp_path)


def test_broken_link_in_the_config_folder(loader):
    """A dangling link in conf/ (an editor's lock file, ``.#config.yaml``) is no error: Hydra
    never reads it, so the derived path does not either."""
    ld, conf = loader
    (conf / ".#config.yaml").symlink_to(conf / "no-such-file")
    _compose(ld, [*BASE, "seed=0"], full=False)
    _same(_compose(ld, [*BASE, "seed=1"], full=False),
          _compose(ld, [*BASE, "seed=1"], full=True))


def test_kept_configs_are_bounded_by_their_size(loader, monkeypatch):
    """A sweep over a large user layout keeps no more checked configs for its launcher than
    the size budget allows (Hydra's own path holds one at a time); the jobs still get their
    own configs, derived again."""
    ld, _ = loader
    blocks = [{"name": f"b{i}", "x": 0.06 * (i % 10), "y": 0.06 * (i // 10)} for i in range(300)]
    userfiles.register("layout", "rv_big", {"name": "rv_big", "blocks": blocks}, "/nowhere")
    base = [*BASE, "layout=rv_big"]
    master = hydracompose._original(ld, "config", [*base, "seed=0,1,2,3"], RunMode.MULTIRUN)
    one = len(OmegaConf.to_yaml(hydracompose._original(ld, "config", [*base, "seed=0"],
                                                       RunMode.RUN)))
    monkeypatch.setattr(hydracompose, "HANDOVER_TEXT", 2 * one + one // 2)
    sweeper = SimpleNamespace(hydra_context=None, config_loader=ld, config=master)
    jobs = [["sim=kinematic", "layout=rv_big", f"seed={i}"] for i in range(4)]
    hydracompose._check_batch(sweeper, jobs)
    assert len(hydracompose._handover) == 2
    for i, job in enumerate(jobs):
        cfg = ld.load_sweep_config(master, job)
        assert cfg.seed == i and len(cfg.layout.blocks) == 300


def test_replaced_store_entries_are_not_kept(loader):
    """The digests of ConfigStore entries hold no entry alive (a launcher worker gets a new
    ConfigStore, with every user layout, for each job)."""
    ld, _ = loader
    userfiles.register("layout", "rv_gone", {"name": "rv_gone", "blocks": []}, "/nowhere")
    _compose(ld, [*BASE, "layout=rv_gone", "seed=0"], full=False)
    gone = weakref.ref(ConfigStore.instance().repo["layout"]["rv_gone.yaml"])
    userfiles.register("layout", "rv_gone", {"name": "rv_gone", "blocks": []}, "/nowhere")
    _compose(ld, [*BASE, "layout=rv_gone", "seed=1"], full=False)
    gc.collect()
    assert gone() is None


@pytest.mark.parametrize("value", ["1", "0", ""])
def test_full_compose_variable_set_to_anything(monkeypatch, value):
    """ICARUS_FULL_COMPOSE set, to any value (an empty one too), is Hydra's own path."""
    monkeypatch.setenv(hydracompose.OFF_VARIABLE, value)
    assert hydracompose.install() is False
