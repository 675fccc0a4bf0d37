"""Knowledge objects -> text in the same syntax; ``parse(unparse(k)) == k``.

Each skill prints in its own dialect (Stanford or v3.1); ``t`` and ``nil`` are symbols
(legacy Python ``True``/``None`` constants print as ``t``/``nil``)."""

from __future__ import annotations

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .terms import (  # noqa: F401 - term_text and literal_text re-exported
    V31,
    Call,
    Concept,
    Expr,
    Knowledge,
    Literal,
    PerceptPattern,
    Skill,
    literal_text,
    term_text,
)


def expr_text(e: Expr, quote: bool = True) -> str:
    if isinstance(e, Call):
        return "(" + " ".join([e.fn, *(expr_text(a) for a in e.args)]) + ")"
    if isinstance(e, str) and quote:
        return "'" + e
    return term_text(e)


def percept_text(p: PerceptPattern) -> str:
    parts = [p.type, term_text(p.name)]
    for k, v in p.attrs:
        parts += [k, term_text(v)]
    return "(" + " ".join(parts) + ")"


def _field(key: str, items: list[str]) -> str:
    return f"\n   {key} (" + "\n      ".join(items) + ")" if items else ""


def concept_text(c: Concept) -> str:
    return (
        f"({literal_text(c.head)}"
        + _field(":percepts", [percept_text(p) for p in c.percepts])
        + _field(":relations", [literal_text(r) for r in c.relations])
        + _field(":tests", [expr_text(t) for t in c.tests])
        + ")"
    )


def skill_text(s: Skill) -> str:
    if s.dialect == V31:
        return _v31_skill_text(s)
    return (
        f"({literal_text(s.head)}"
        + _field(":percepts", [percept_text(p) for p in s.percepts])
        + _field(":start", [literal_text(x) for x in s.start])
        + _field(":requires", [literal_text(x) for x in s.requires])
        + _field(":subgoals", [literal_text(x) for x in s.subgoals])
        + _field(":actions", [expr_text(a, quote=False) for a in s.actions])
        + ")"
    )


def _v31_skill_text(s: Skill) -> str:
    if s.actions:
        (call,) = s.actions
        last = f"\n   :action {expr_text(call, quote=False)}"
    else:  # :subskills, maybe empty (nothing left to do)
        last = _field(":subskills", [literal_text(x) for x in s.subskills]) or "\n   :subskills ()"
    return (
        f"({literal_text(s.head)}"
        + _field(":percepts", [percept_text(p) for p in s.percepts])
        + _field(":tests", [expr_text(t) for t in s.tests])
        + _field(":conditions", [literal_text(x) for x in s.start])
        + _field(":effects", [literal_text(x) for x in s.effects])
        + last
        + ")"
    )


def problem_text(problem: tuple[Literal, ...]) -> str:
    return "(" + " ".join(literal_text(g) for g in problem) + ")"


def unparse(k: Knowledge) -> str:
    out = []
    if k.concepts:
        out.append("(create-concepts\n " + "\n\n ".join(concept_text(c) for c in k.concepts) + ")")
    if k.skills:
        out.append("(create-skills\n " + "\n\n ".join(skill_text(s) for s in k.skills) + ")")
    if k.goals:
        out.append("(create-goals\n " + "\n ".join(literal_text(g) for g in k.goals) + ")")
    if k.problems:
        out.append("(create-problems\n " + "\n ".join(problem_text(p) for p in k.problems) + ")")
    return "\n\n".join(out) + "\n"
