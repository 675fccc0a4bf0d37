"""What the per-cycle speed-ups of issue 16 keep: clauses that need more percepts of a type
than there are still mean what they meant, belief texts kept from cycle to cycle follow their
values' types, and the compiled JSON form of a cycle record is the one its rules give."""

from __future__ import annotations

import dataclasses
import enum
import types
import typing
from typing import Annotated

import pytest

from domains.blocks import DOMAIN as BLOCKS
from domains.blocks.world import KinematicWorld
from experiments.bench_inference import T_GOAL, K, big_layout
from icarus.agent import Agent, AgentConfig
from icarus.env import Percept
from icarus.infer import Inference
from icarus.jsonform import _LEAVES, OBJECT, Pairs, fields_of, to_json
from icarus.knowledge import load_knowledge, load_text, parse_goal
from icarus.match import BeliefIndex
from icarus.record import BeliefTexts, CycleRecord
from icarus.runner import run_episode

THREE = """
(create-concepts
 ((three ?a ?b ?c) :percepts ((p ?a) (p ?b) (p ?c)))
 ((two-and-q ?a ?b ?q) :percepts ((p ?a) (q ?q) (p ?b)))
 ((none-left ?q) :percepts ((q ?q)) :relations ((not (three ?a ?b ?c)))))
"""


def _ps(n_p: int, n_q: int) -> list[Percept]:
    return ([Percept("p", f"p{i}", ()) for i in range(n_p)]
            + [Percept("q", f"q{i}", ()) for i in range(n_q)])


@pytest.mark.parametrize("incremental", [False, True])
def test_patterns_match_different_percepts_however_few(incremental):
    """With fewer percepts of a type than patterns of it there is no solution (the clause is
    not searched); with as many, every assignment of different percepts is one; the same when
    percepts come and go from cycle to cycle."""
    inf = Inference(load_text(THREE, "three.lisp").concepts, incremental=incremental)
    for n_p, n_q in ((2, 1), (3, 1), (1, 2), (3, 0), (2, 2), (4, 1), (2, 1)):
        bi = inf.infer(_ps(n_p, n_q))
        three = bi.facts.get("three", set())
        assert len(three) == (n_p * (n_p - 1) * (n_p - 2)), (n_p, n_q)
        assert all(len(set(args)) == 3 for args in three)
        assert len(bi.facts.get("two-and-q", set())) == n_p * (n_p - 1) * n_q
        assert len(bi.facts.get("none-left", set())) == (n_q if n_p < 3 else 0)


def test_belief_texts_follow_the_values_types():
    """1, 1.0 and t are equal in Python but not as text: a kept text is not reused for an
    equal belief of other types; the same index gives the same tuple."""
    texts = BeliefTexts()
    cases = [({"p": {(1,)}, "q": {("a", "b")}}, ("(p 1)", "(q a b)")),
             ({"p": {(1.0,)}, "q": {("a", "b")}}, ("(p 1.0)", "(q a b)")),
             ({"p": {(True,)}, "q": {("a", "b")}}, ("(p t)", "(q a b)")),
             ({"p": {(1,)}}, ("(p 1)",))]
    for facts, want in cases:
        bi = BeliefIndex(facts)
        assert texts(bi) == want
        assert texts(bi) is texts(bi)


def _rules_json(value, hint):
    """The rules of icarus/jsonform.py, applied as written (the reference)."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is Annotated:
        if OBJECT in args[1:]:
            (vtype,) = typing.get_args(typing.get_args(args[0])[0])[1:]
            return {k: _rules_json(v, vtype) for k, v in value}
        return _rules_json(value, args[0])
    if isinstance(value, enum.Enum):
        return value.value
    if value is None or isinstance(value, (str, bool, int, float)):
        return value
    if type(value) in _LEAVES:
        return value.to_json()
    if dataclasses.is_dataclass(value):
        out = {"kind": type(value).KIND.value} if hasattr(type(value), "KIND") else {}
        for attr, name, h, optional in fields_of(type(value)):
            v = getattr(value, attr)
            if not (v is None and optional):
                out[name] = _rules_json(v, h)
        return out
    if origin in (typing.Union, types.UnionType):
        (rest,) = [a for a in args if a is not type(None)]
        return _rules_json(value, rest)
    if len(args) == 2 and args[1] is Ellipsis:
        return [_rules_json(v, args[0]) for v in value]
    return [_rules_json(v, t) for v, t in zip(value, args, strict=True)]


def test_record_json_is_the_rules():
    """Every record of a letter-T episode among 25 blocks: the compiled JSON form equals the
    rules' (and a pairs field that holds no pairs is refused as before)."""
    k = load_knowledge(K)
    agent = Agent(k, parse_goal(T_GOAL), AgentConfig(), BLOCKS)
    recs = list(run_episode(agent, KinematicWorld(big_layout(25)), 60))
    assert len(recs) > 3 and any(r.events for r in recs)
    for rec in recs:
        assert rec.to_json() == _rules_json(rec, CycleRecord)
    with pytest.raises((TypeError, ValueError)):
        to_json(None, Pairs[int])
    assert to_json((("a", 1), ("b", None)), Pairs[int | None]) == {"a": 1, "b": None}
