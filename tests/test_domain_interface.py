"""What a solver needs of a domain comes through icarus.domain.Domain; solver variants are
registered strategies (icarus.strategies). A world of lamps written here: with no domain
declared (the neutral one) the extended solver still runs; what a domain declares
(interchangeable objects, free and preferred objects, moves, tolerance, a strategy of its
own) changes what the solver does, with no edit of the core."""

from __future__ import annotations

import pytest

from domains.blocks import DOMAIN as BLOCKS
from domains.blocks import Optimal
from domains.stacking import KNOWLEDGE as STACKING
from domains.stacking import StackingWorld
from icarus import strategies
from icarus.agent import Agent, AgentConfig, SolverConfig
from icarus.bindings import BindingSet, Selection
from icarus.domain import NEUTRAL, Domain
from icarus.env import Action, ActionStatus, Percept, Status
from icarus.errors import ActionError
from icarus.infer import Inference
from icarus.knowledge import load_knowledge, parse_goal
from icarus.match import PerceptIndex
from icarus.parser import parse_knowledge
from icarus.runner import run_episode
from tests.core_helpers import StepWorld, knowledge

LAMPS = """
(create-concepts
 ((lit ?l) :percepts ((lamp ?l state on)))
 ((handy ?l) :percepts ((lamp ?l place desk)))
 ((spare ?l) :percepts ((lamp ?l use none)))
 ((dark ?l) :percepts ((lamp ?l level ?v)) :tests ((= ?v 0)))
 ((pair ?a ?b) :percepts ((lamp ?a) (lamp ?b)) :relations ((lit ?a) (lit ?b))))
(create-skills
 ((lit ?l) :percepts ((lamp ?l state off)) :actions ((*plug ?l) (*switch ?l))))
"""
PAIR = "(pair ?x ?y)"


class Lamps(StepWorld):
    """Lamps, on or off, each on a desk or a shelf. ``*plug L`` and ``*switch L`` (in one
    cycle, the plug first) turn L on."""

    def __init__(self, lit=("l1",), desk=(), spare=(), levels=None, n=4):
        self.names = [f"l{i}" for i in range(1, n + 1)]
        self.lit, self.desk, self.spare = set(lit), set(desk), set(spare)
        self.levels = levels or {}
        self.actions: list[str] = []

    def percepts(self):
        return tuple(Percept("lamp", n, (
            ("state", "on" if n in self.lit else "off"),
            ("place", "desk" if n in self.desk else "shelf"),
            ("use", "none" if n in self.spare else "lit"),
            ("level", self.levels.get(n, 1.0)))) for n in self.names)

    def start(self, action: Action):
        if action.name not in ("*plug", "*switch"):
            raise ActionError(action.name, ("*plug", "*switch"))
        if action.name == "*switch":
            self.lit.add(action.args[0])
        self.actions.append(action.to_sexpr())
        self._status = ActionStatus(action, Status.SUCCEEDED)


def run(world, domain=NEUTRAL, variant="extended", goal=PAIR):
    agent = Agent(parse_knowledge(LAMPS, "lamps"), parse_goal(goal),
                  AgentConfig(SolverConfig(variant)), domain)
    recs = list(run_episode(agent, world, 40))
    return agent, recs


def test_neutral_domain_runs_the_extended_solver():
    """No domain declared: the underspecified goal is decomposed, the lit lamp anchors it,
    the other variable gets the first lamp by name; every succeeded action is a move."""
    world = Lamps(lit=("l3",))
    agent, recs = run(world)
    assert agent.success, agent.failure_reason
    assert world.actions == ["(*plug l1)", "(*switch l1)"]
    assert agent.moves == 1  # the last action of the cycle's path is the one watched
    kinds = [e["kind"] for r in recs for e in r.to_json()["events"]]
    assert "decompose" in kinds and "bindings" in kinds


def test_declared_objects_free_and_preferred_order_the_instantiation():
    """The domain's ``preferred`` lamps (on the desk) come first, then its ``free`` ones;
    a domain that declares the lamps interchangeable instantiates in that order."""
    world = Lamps(lit=("l1",), desk=("l4", "l3"), spare=("l4",))
    dom = Domain("lamps", objects=("lamp",), free="spare", preferred="handy")
    agent, _ = run(world, dom)
    assert agent.success and world.actions == ["(*plug l4)", "(*switch l4)"]
    k = parse_knowledge(LAMPS, "lamps")
    pi = PerceptIndex(world.percepts())
    bi = Inference(k.concepts, 0.0).infer(pi)
    assert dom.instantiation_order(pi, bi) == ["l4", "l3", "l1", "l2"]
    assert Domain("x", objects=("lamp",), free="spare").instantiation_order(pi, bi) == [
        "l4", "l1", "l2", "l3"]
    assert NEUTRAL.instantiation_order(pi, bi) == []


def test_declared_moves_count_only_those_actions():
    world = Lamps(lit=())
    agent, _ = run(world, Domain("lamps", moves=frozenset({"*switch"})))
    assert agent.success and agent.moves == 2 and len(world.actions) == 4
    agent, _ = run(Lamps(lit=()), Domain("lamps", moves=frozenset({"*unplug"})))
    assert agent.success and agent.moves == 0


def test_tolerance_is_the_domains_exact_by_default():
    """0.004 is 0 for a domain with a 5 mm tolerance, not for the neutral one; the config's
    tolerance, when given, wins."""
    def dark(domain, tol=None):
        agent = Agent(parse_knowledge(LAMPS, "lamps"), parse_goal("(dark l2)"),
                      AgentConfig(tolerance=tol), domain)
        rec = agent.step(Lamps(levels={"l2": 0.004}))
        return "(dark l2)" in rec.beliefs

    assert not dark(NEUTRAL)
    assert dark(Domain("lamps", tolerance=0.005))
    assert dark(BLOCKS) and BLOCKS.tolerance == 0.005
    assert not dark(BLOCKS, tol=0.001)
    assert dark(NEUTRAL, tol=0.005)


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf"), "5mm"])
def test_domain_refuses_a_bad_tolerance(bad):
    with pytest.raises(ValueError, match="tolerance"):
        Domain("x", tolerance=bad)


def test_unknown_variant_lists_the_registered_ones():
    with pytest.raises(ValueError) as e:
        strategies.get("fastest")
    assert str(e.value).startswith("unknown solver variant 'fastest'; known: original, extended")
    assert "optimal" in str(e.value)  # registered by the blocks domain (imported above)
    with pytest.raises(ValueError, match="already registered"):
        strategies.register(type("Other", (strategies.Strategy,), {"name": "extended"})())
    assert strategies.register(Optimal()) is strategies.get("optimal")  # again: a no-op


class LastByName(strategies.Strategy):
    """A strategy of a test domain: the free variables get the last lamps by name."""

    name = "test-last-by-name"

    def select(self, req: strategies.Request) -> Selection:
        c = super().select(req).chosen
        anchors = set(c.anchors)
        spare = sorted((p.name for p in req.pi.percepts if p.name not in anchors), reverse=True)
        b = tuple((v, o if o in anchors else spare.pop(0)) for v, o in c.bindings)
        return Selection(BindingSet(b, c.satisfied, c.left_out, c.anchors), ())


def test_a_registered_strategy_is_used_with_no_edit_of_the_solver(monkeypatch):
    monkeypatch.setattr(strategies, "_REGISTRY", dict(strategies._REGISTRY))  # undone after
    strategies.register(LastByName())
    world = Lamps(lit=("l2",))
    agent, recs = run(world, variant="test-last-by-name")
    assert agent.success and world.actions == ["(*plug l4)", "(*switch l4)"]
    assert any(e.get("variant") == "test-last-by-name" for r in recs for e in r.to_json()["events"])


def test_stacking_runs_with_no_domain_declared():
    """domains/stacking declares nothing: the neutral domain, the default solver."""
    k = load_knowledge([STACKING])
    world = StackingWorld("a c; b")
    agent = Agent(k, (parse_goal("(on a b)"), parse_goal("(on b c)")))
    list(run_episode(agent, world, 100))
    assert agent.success and world.towers() == [["c", "b", "a"]]
    assert agent.moves == world.moves  # the neutral domain counts every action


def test_blocks_domain_declares_its_placements():
    concepts = {c.head.pred: c for c in knowledge().concepts}
    pi = PerceptIndex(())
    assert BLOCKS.placer(concepts["free"], pi, 0.005) is None  # no shape
    placer = BLOCKS.placer(concepts["letter-t"], pi, 0.005)
    assert placer is not None and len(placer.variables) == 7 and not placer.locates("b1")
    assert NEUTRAL.placer(concepts["letter-t"], pi, 0.005) is None
    assert BLOCKS.is_move("*release") and not BLOCKS.is_move("*grasp")
