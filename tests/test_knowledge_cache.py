"""A sweep's jobs in one process parse their knowledge once, keyed by the files' content hash:
an unchanged file is not parsed again, an edited one is."""

from __future__ import annotations

import shutil

from experiments import pipeline, spec
from tests.exp_helpers import CONF, compose_cfg


def _spec(path):
    return spec.make_spec(compose_cfg(["sim=kinematic", f"knowledge.files=[{path}]"]))


def _concepts(k) -> set[str]:
    return {c.head.pred for c in k.concepts}


def test_unchanged_knowledge_is_parsed_once(tmp_path, monkeypatch):
    f = tmp_path / "k.lisp"
    shutil.copy(CONF / "knowledge/blocks.lisp", f)
    calls = []
    real = pipeline.load_knowledge
    monkeypatch.setattr(pipeline, "load_knowledge", lambda p: calls.append(p) or real(p))
    first = pipeline.load_knowledge_files(_spec(f))
    again = pipeline.load_knowledge_files(_spec(f))
    assert again is first and len(calls) == 1


def test_edited_knowledge_is_read_again(tmp_path):
    f = tmp_path / "k.lisp"
    text = (CONF / "knowledge/blocks.lisp").read_text()
    f.write_text(text)
    before = pipeline.load_knowledge_files(_spec(f))
    assert "on-table-cached-test" not in _concepts(before)
    # same path, same size class, new content: a new concept
    f.write_text(text + "\n(create-concepts ((on-table-cached-test ?b) :percepts ((block ?b))))\n")
    after = pipeline.load_knowledge_files(_spec(f))
    assert after is not before and "on-table-cached-test" in _concepts(after)
    # and back: the first text's parse, from the cache
    f.write_text(text)
    assert pipeline.load_knowledge_files(_spec(f)) is before


def test_cache_is_bounded(tmp_path):
    pipeline._KNOWLEDGE_CACHE.clear()
    text = (CONF / "knowledge/blocks.lisp").read_text()
    for i in range(pipeline.KNOWLEDGE_CACHE_SIZE + 3):
        f = tmp_path / f"k{i}.lisp"
        f.write_text(text + f"\n; variant {i}\n")
        pipeline.load_knowledge_files(_spec(f))
    assert len(pipeline._KNOWLEDGE_CACHE) == pipeline.KNOWLEDGE_CACHE_SIZE
