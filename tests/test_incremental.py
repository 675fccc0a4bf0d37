"""Incremental inference (issue 16): cycle by cycle, on seeded random traces of percept
changes, the beliefs kept from cycle to cycle equal a full recomputation, in every domain;
and a run records the same bytes either way."""

from __future__ import annotations

import functools
import hashlib
import random

import pytest

from domains.blocks.world import KinematicWorld
from domains.delivery import KNOWLEDGE as DELIVERY
from domains.delivery import DeliveryWorld
from domains.hanoi import KNOWLEDGE as HANOI
from domains.hanoi import HanoiWorld
from domains.stacking import KNOWLEDGE as STACKING
from domains.stacking import StackingWorld
from domains.subtraction import KNOWLEDGE as SUBTRACTION
from domains.subtraction import SubtractionWorld
from experiments import pipeline, spec
from experiments.bench_inference import big_layout, move_all, move_block
from icarus.env import Percept
from icarus.errors import EvalError
from icarus.infer import Inference
from icarus.knowledge import load_knowledge, load_text, parse_goal
from icarus.match import BeliefIndex, PerceptIndex
from tests.core_helpers import ROOT
from tests.exp_helpers import compose_cfg

BLOCKS = [ROOT / "conf/knowledge" / f for f in ("blocks.lisp", "moves.lisp", "letters.lisp")]

# a positive loop (above), negation over it and over an existential variable
RECURSIVE = """
(create-concepts
 ((on ?a ?b) :percepts ((blk ?a below ?b) (blk ?b)))
 ((above ?a ?b) :relations ((on ?a ?b)))
 ((above ?a ?c) :relations ((on ?a ?b) (above ?b ?c)))
 ((top ?a) :percepts ((blk ?a)) :relations ((not (on ?x ?a))))
 ((alone ?a) :percepts ((blk ?a)) :relations ((not (above ?a ?b)) (not (above ?c ?a))))
 ((tall ?a ?n) :percepts ((blk ?a size ?n)) :relations ((top ?a)) :tests ((> ?n 1))))
"""


# tests relating attributes of both patterns (the range look-ups of icarus.bounds)
LINEAR = """
(create-concepts
 ((near ?a ?b) :percepts ((p ?a x ?x w ?w) (p ?b x ?ox w ?ow))
  :tests ((> ?ox (- ?x ?w ?w)) (< (- ?ox ?ow) (+ ?x ?w))))
 ((far ?a ?b) :percepts ((p ?a x ?x w ?w) (p ?b x ?ox w ?ow))
  :tests ((>= (- 1 ?x) (- ?ox 2 ?w)) (<= (* 2 ?x) (+ ?ox (/ ?w 2))) (= (- ?ox ?x) ?ow)))
 ((lone ?a) :percepts ((p ?a)) :relations ((not (near ?a ?b)))))
"""


def _linear_percepts(seed: int) -> list[Percept]:
    rng = random.Random(seed)
    return [Percept("p", f"q{i}", (("x", round(rng.uniform(0, 1), 2)),
                                   ("w", rng.choice([0.1, 0.2, 0.25, 0.5]))))
            for i in range(45)]  # icarus.incremental.WIDEN_AT and more


@pytest.mark.parametrize("seed", range(4))
def test_ranges_between_attributes(seed):
    k = load_text(LINEAR, "linear.lisp")
    assert _trace(k.concepts, _linear_percepts(seed), seed, 50) > 15


def _recursive_percepts() -> list[Percept]:
    names = [f"k{i}" for i in range(8)]
    return [Percept("blk", n, (("below", names[i - 1] if i % 3 else None), ("size", i % 4)))
            for i, n in enumerate(names)]


def _mutate(rng: random.Random, ps: list[Percept], cycle: int) -> None:
    """One random change: an attribute takes another percept's value (or a number of
    another type, or nil), a percept vanishes, comes back renamed, or the order changes."""
    if len(ps) != len({(q.type, q.name) for q in ps}) and rng.random() < 0.5:
        ps[:] = list({(q.type, q.name): q for q in ps}.values())  # the duplicate goes
        return
    r = rng.random()
    i = rng.randrange(len(ps))
    p = ps[i]
    if r < 0.55 and p.attrs:
        k = rng.randrange(len(p.attrs))
        attr, was = p.attrs[k]
        donors = [v for q in ps if q.type == p.type for a, v in q.attrs if a == attr]
        if not isinstance(was, (int, float)) or isinstance(was, bool):
            donors += [q.name for q in ps] + [None, True]
        v = rng.choice(donors)
        if isinstance(v, (int, float)) and not isinstance(v, bool) and rng.random() < 0.2:
            v = float(v) if isinstance(v, int) else v  # 1 -> 1.0: another value's type
        attrs = list(p.attrs)
        attrs[k] = (attrs[k][0], v)
        ps[i] = Percept(p.type, p.name, tuple(attrs))
    elif r < 0.7 and len(ps) > 2:
        del ps[i]
    elif r < 0.85:
        ps.append(Percept(p.type, f"{p.name}-{cycle}", p.attrs))
    elif r < 0.9:
        ps.append(p)  # a duplicate type and name: inferred in full that cycle
    else:
        rng.shuffle(ps)


def _facts(bi: BeliefIndex) -> dict:
    return {p: set(s) for p, s in bi.facts.items() if s}


def _check_lookups(bi: BeliefIndex) -> None:
    """Every hash index the incremental beliefs kept answers as a freshly built one."""
    fresh = BeliefIndex(bi.facts)
    for pred, by_mask in bi._idx.items():
        for mask, idx in by_mask.items():
            for key in idx:
                assert list(bi.lookup(pred, mask, key)) == list(fresh.lookup(pred, mask, key))


def _trace(concepts, percepts, seed: int, cycles: int, mutate=_mutate) -> int:
    """Random changes, cycle by cycle: the incremental beliefs equal the full ones.
    Returns how many cycles changed some belief (the trace exercised something)."""
    full = Inference(concepts, incremental=False)
    inc = Inference(concepts, incremental=True)
    rng = random.Random(seed)
    ps = list(percepts)
    changed, last = 0, None
    for cycle in range(cycles):
        if cycle:
            mutate(rng, ps, cycle)
        try:
            got = full.infer(ps)
            want = _facts(got)
        except EvalError:  # a test on a value of the wrong type: incremental fails too
            with pytest.raises(EvalError):
                inc.infer(PerceptIndex(ps))
            continue
        pi = PerceptIndex(ps)
        bi = inc.infer(pi)
        assert _facts(bi) == want, f"seed {seed}, cycle {cycle}"
        assert bi.sorted_items() == got.sorted_items()  # updated from the last cycle's
        fresh = PerceptIndex(ps)
        for key, entry in pi._sorted.items():  # carried over from the last cycle's
            assert entry == fresh.sorted_attr(*key), (seed, cycle, key)
        for pred in list(bi.facts)[:6]:  # the lookups the next cycle's joins make
            bi.lookup(pred, (0,), (next(iter(bi.facts[pred]))[0],))
        _check_lookups(bi)
        changed += want != last
        last = want
    return changed


@pytest.mark.parametrize("seed", range(3))
def test_blocks_random_traces(seed):
    k = load_knowledge(BLOCKS)
    world = KinematicWorld(big_layout(12, seed))
    assert _trace(k.concepts, world.percepts(), seed, 60) > 20


@pytest.mark.parametrize("seed", range(3))
def test_blocks_moves_traces(seed):
    """Blocks moved to touch others (relations appear and vanish), added and removed; on
    20 blocks and on 50 (the looser range look-ups of icarus.bounds from 40 percepts on)."""
    k = load_knowledge(BLOCKS)
    world = KinematicWorld(big_layout(50 if seed else 20, seed))

    def mutate(rng, ps, cycle):
        r = rng.random()
        if r < 0.1:
            ps[:] = move_all(ps, rng)  # many changes: recomputed in full
        elif r < 0.8:
            ps[:] = move_block(ps, rng)
        else:
            _mutate(rng, ps, cycle)

    assert _trace(k.concepts, world.percepts(), seed, 60, mutate) > 20


@pytest.mark.parametrize("knowledge, world", [
    (HANOI, lambda: HanoiWorld(4)),
    (STACKING, StackingWorld),
    (SUBTRACTION, SubtractionWorld),
    (DELIVERY, DeliveryWorld),
], ids=["hanoi", "stacking", "subtraction", "delivery"])
@pytest.mark.parametrize("seed", range(3))
def test_domain_random_traces(knowledge, world, seed):
    k = load_knowledge([knowledge])
    assert _trace(k.concepts, world().percepts(), seed, 80) > 10


@pytest.mark.parametrize("seed", range(4))
def test_recursive_and_negated_strata(seed):
    k = load_text(RECURSIVE, "recursive.lisp")
    assert _trace(k.concepts, _recursive_percepts(), seed, 120) > 30


def test_nothing_changed_returns_the_same_beliefs():
    k = load_knowledge(BLOCKS)
    inc = Inference(k.concepts, incremental=True)
    ps = KinematicWorld(big_layout(30, 0)).percepts()
    first = inc.infer(ps)
    again = inc.infer([Percept(p.type, p.name, p.attrs) for p in ps])  # equal, not the same
    assert again is first


def test_budget_bounds_incremental_work():
    """The incremental path charges its joins: a cycle with one change spends a little of
    the budget, none when nothing changed, and running out is the usual error."""
    from icarus.budget import Budget, InferenceBudgetError

    k = load_knowledge(BLOCKS)
    inc = Inference(k.concepts, incremental=True)
    ps = list(KinematicWorld(big_layout(60, 0)).percepts())
    full = Budget()
    inc.infer(ps, full)
    moved = move_block(ps, random.Random(0))
    one = Budget()
    inc.infer(moved, one)
    assert 0 < one.spent < full.spent / 5
    none = Budget()
    inc.infer(moved, none)
    assert none.spent == 0
    with pytest.raises(InferenceBudgetError, match="inference budget exhausted"):
        inc.infer(move_block(moved, random.Random(1)), Budget(max(1, one.spent // 10)))
    assert _facts(inc.infer(moved)) == _facts(Inference(k.concepts).infer(moved))


def _sha(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_recording_is_the_same_with_and_without(tmp_path, monkeypatch):
    """run.mcap of the kinematic partial_L run is byte-identical, incremental or not."""
    over = ["sim=kinematic", "layout=partial_L"]
    pipeline.execute(spec.make_spec(compose_cfg(over)), tmp_path / "on")
    made = []

    def full_config(*a, **kw):
        made.append(1)
        return pipeline_config(*a, **dict(kw, incremental=False))

    pipeline_config = pipeline.AgentConfig
    monkeypatch.setattr(pipeline, "AgentConfig", functools.wraps(pipeline_config)(full_config))
    pipeline.execute(spec.make_spec(compose_cfg(over)), tmp_path / "off")
    assert made
    assert _sha(tmp_path / "on" / "run.mcap") == _sha(tmp_path / "off" / "run.mcap")


@pytest.mark.parametrize("knowledge, world, goal", [
    (HANOI, lambda: HanoiWorld(3), None),
    (STACKING, StackingWorld, ("(on a b)", "(on b c)")),
    (SUBTRACTION, SubtractionWorld, None),
    (DELIVERY, DeliveryWorld, None),
], ids=["hanoi", "stacking", "subtraction", "delivery"])
def test_domain_episodes_are_the_same(knowledge, world, goal):
    """A whole episode per domain: every cycle's record equal, incremental or not."""
    from icarus.agent import Agent, AgentConfig
    from icarus.runner import run_episode

    k = load_knowledge([knowledge])
    runs = []
    for incremental in (False, True):
        agent = Agent(k, tuple(parse_goal(g) for g in goal) if goal else None,
                      AgentConfig(incremental=incremental))
        runs.append([(r.beliefs, r.actions, r.goal_stack)
                     for r in run_episode(agent, world(), 300)])
        assert agent.success
    assert runs[0] == runs[1]
    assert len({r[0] for r in runs[0]}) > 2  # the beliefs changed along the way
