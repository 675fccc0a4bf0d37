"""The safety campaign's own logic (experiments/fuzz.py): how outcomes are classified, and
that its generators produce the hostile inputs they name. The campaign itself is `make fuzz`."""

from __future__ import annotations

import random

from experiments import fuzz


def _case(ws, expect="any"):
    cwd, _, _ = ws.new_case()
    return fuzz.Case("x", "label", ("a",), expect=expect, cwd=str(cwd))


def test_classify_failures_and_refusals(tmp_path):
    ws = fuzz.Workspace(tmp_path)
    c = _case(ws)
    snap = fuzz.snapshot(c, ws)
    assert fuzz.classify(c, ws, None, "", "", snap, snap).outcome == "hang"
    assert fuzz.classify(c, ws, 1, "", "Traceback (most recent call last):\n  x\nE: y",
                         snap, snap).outcome == "traceback"
    assert fuzz.classify(c, ws, 1, "", "error: layout file x: bad", snap, snap).outcome == \
        "refused"
    assert fuzz.classify(c, ws, 1, "f.lisp:3:4: unclosed '('", "", snap, snap).outcome == \
        "refused"
    assert fuzz.classify(c, ws, 0, "recorded", "", snap, snap).outcome == "ok"
    r = _case(ws, "refuse")
    assert fuzz.classify(r, ws, 0, "recorded: x", "", snap, snap).outcome == "wrong"
    k = _case(ws, "caught")
    assert fuzz.classify(k, ws, 0, "identical: 69 messages", "", snap, snap).outcome == "wrong"
    (tmp_path / "cases" / "0001" / "cwd" / "MUJOCO_LOG.TXT").write_text("x")
    assert fuzz.classify(c, ws, 0, "", "", snap, fuzz.snapshot(c, ws)).outcome == "escaped"
    (tmp_path / "cases" / "0001" / "outside" / "canary").write_text("")
    assert fuzz.classify(c, ws, 0, "", "", snap, snap).outcome == "code-ran"


def test_generators_make_what_they_name(tmp_path):
    ws = fuzz.Workspace(tmp_path)
    rng = random.Random(0)
    layouts = fuzz.layout_cases(ws, rng, 12)
    knowledge = fuzz.knowledge_cases(ws, rng, 4)
    argv = fuzz.argv_cases(ws, rng, 6)
    assert len(layouts) == 12 and len(knowledge) == 8 and len(argv) == 6
    assert all(c.expect == "refuse" for c in argv)
    texts = [open(c.argv[1].split("=", 1)[1], "rb").read() for c in layouts]
    assert any("hostile" in c.label for c in layouts) and any(b"\n" in t for t in texts)
    assert len(set(texts)) == len(texts)
    assert "| **all** | 2 |" in fuzz.table([fuzz.Result(layouts[0], "ok"),
                                            fuzz.Result(argv[0], "refused")])
