"""Facts written once (issue 14): the letter task's knowledge files and its T goal live in
``domains.blocks``; the config and the schema say the same."""

from __future__ import annotations

import yaml

from domains.blocks import KNOWLEDGE_DIR, KNOWLEDGE_FILES, T_GOAL, knowledge_paths, letter_goal
from experiments import schema
from icarus.knowledge import load_knowledge


def test_shipped_knowledge_list_is_the_configs():
    conf = yaml.safe_load((KNOWLEDGE_DIR / "default.yaml").read_text())
    assert tuple(conf["files"]) == KNOWLEDGE_FILES
    assert all(p.is_file() for p in knowledge_paths())


def test_letter_goals_match_the_letter_concepts():
    k = load_knowledge([str(p) for p in knowledge_paths()])
    arity = {c.head.pred: len(c.head.args) for c in k.concepts}
    assert T_GOAL == "(letter-t ?b1 ?b2 ?b3 ?b4 ?b5 ?b6 ?b7)" and arity["letter-t"] == 7
    assert letter_goal("I", arity["letter-i"]) == "(letter-i ?b1 ?b2 ?b3 ?b4 ?b5)"
    assert schema.compose([]).goal == T_GOAL
