"""Skill learning from problem-solving traces (the paper's Section III-A).

- Skill chaining on goal G with precondition P gives ``(G :subgoals (P G))``, with the
  chained skill's other start conditions (those that held) as its ``:start``.
- Concept chaining on G whose subgoals were achieved in the order A, C, B gives
  ``(G :start (P) :subgoals (A C B))`` with P = P_A u (P_C - A) u (P_B - A - C) as in the
  paper's footnote. We read "- A" as "minus what achieving A made true": a precondition of a
  later subgoal enters P only if it already held when work on G began. Subgoals of G that
  held from the start also enter P (the learned ordering relies on them). A subgoal
  achieved more than once is ordered by its last achievement.
Object constants become variables; a skill equal to a known one up to variable renaming
is not added twice. :class:`Learner` applies these rules to a goal-stack frame the problem
solver achieved (:mod:`icarus.frames`) and adds the new skills to the skill memory.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .events import Event, Learned
from .execute import Executor, achieved
from .frames import Chain, Decomposition, GoalFrame, SkillStep
from .goalmatch import holds
from .match import BeliefIndex, PerceptIndex, substitute
from .terms import Literal, PerceptPattern, Skill, Var
from .unparse import skill_text


class Snapshot:
    """Membership of ground literals in a belief snapshot (what held when work began)."""

    def __init__(self, bi: BeliefIndex | None):
        self.bi = bi

    def __contains__(self, lit: Literal) -> bool:
        return self.bi is not None and holds(lit, self.bi)


def object_pattern(p: PerceptPattern, b: Mapping) -> PerceptPattern:
    """The object of a percept pattern, instantiated; attributes dropped (a learned skill
    names objects, not their coordinates)."""
    name = b.get(p.name, p.name) if isinstance(p.name, Var) else p.name
    return PerceptPattern(p.type, name)


def generalize(
    head: Literal,
    percepts: Sequence[PerceptPattern],
    start: Sequence[Literal],
    subgoals: Sequence[Literal],
    objects: Mapping[str, str],
    names: Mapping[object, str] | None = None,
) -> Skill:
    """Replace object constants (name -> percept type in ``objects``) by variables."""
    names = dict(names or {})
    mapping: dict[object, Var] = {}
    taken: set[str] = set(names.values())

    def var_for(c) -> Var:
        if c not in mapping:
            name = names.get(c)
            if name is None or name in {v.name for v in mapping.values()}:
                i = len(mapping) + 1
                name = f"o{i}"
                while name in taken:
                    i += 1
                    name = f"o{i}"
            taken.add(name)
            mapping[c] = Var(name)
        return mapping[c]

    def lit(x: Literal) -> Literal:
        return Literal(
            x.pred,
            tuple(var_for(a) if isinstance(a, str) and a in objects else a for a in x.args),
            x.negated,
        )

    def term(t):
        return var_for(t) if isinstance(t, str) and t in objects else t

    h = lit(head)
    sub = tuple(lit(x) for x in subgoals)
    st = tuple(dict.fromkeys(lit(x) for x in start))
    pats = [
        PerceptPattern(p.type, term(p.name), tuple((a, term(v)) for a, v in p.attrs))
        for p in percepts
    ]
    have = {p.name for p in pats}
    for c, v in list(mapping.items()):
        if v not in have:
            pats.append(PerceptPattern(objects[c], v))
            have.add(v)
    return Skill(h, tuple(pats), st, (), sub, ())


def from_skill_chain(
    goal: Literal,
    precondition: Literal,
    percepts: Sequence[PerceptPattern],
    objects: Mapping[str, str],
    names: Mapping[object, str] | None = None,
    start: Sequence[Literal] = (),
) -> Skill:
    """``(G :subgoals (P G))``; ``start``: the chained skill's other start conditions that
    held when chaining began, so the learned skill is no more general than the one it
    chains (P_P u (P_G - P), the footnote's rule for a sequence of two)."""
    return generalize(goal, percepts, start, (precondition, goal), objects, names)


def from_concept_chain(
    goal: Literal,
    achieved: Sequence[tuple[Literal, Sequence[Literal]]],
    held_at_start: set[Literal],
    initially_true_subgoals: Sequence[Literal],
    objects: Mapping[str, str],
    names: Mapping[object, str] | None = None,
) -> Skill:
    """``achieved``: (subgoal, preconditions of the skill that achieved it), in order. A
    subgoal achieved again (another undid it) takes the place of its last achievement: the
    order in which the subgoals finally came to hold (with the first, a teleoreactive skill
    would redo it before the subgoal that undoes it, forever)."""
    start: list[Literal] = list(initially_true_subgoals)
    done: set[Literal] = set()
    for sg, pre in achieved:
        for p in pre:
            if p not in done and p in held_at_start:
                start.append(p)
        done.add(sg)
    order = [sg for sg, _ in achieved]
    order = [sg for k, sg in enumerate(order) if sg not in order[k + 1:]]
    return generalize(goal, (), start, order, objects, names)


def canonical(s: Skill) -> Skill:
    """The skill with variables renamed by order of first appearance."""
    order: dict[Var, Var] = {}

    def v(t):
        if isinstance(t, Var):
            if t not in order:
                order[t] = Var(f"v{len(order)}")
            return order[t]
        return t

    def lit(x: Literal) -> Literal:
        return Literal(x.pred, tuple(v(a) for a in x.args), x.negated)

    head = lit(s.head)
    pats = tuple(
        PerceptPattern(p.type, v(p.name), tuple((a, v(t)) for a, t in p.attrs))
        for p in s.percepts
    )
    return Skill(
        head,
        pats,
        tuple(lit(x) for x in s.start),
        tuple(lit(x) for x in s.requires),
        tuple(lit(x) for x in s.subgoals),
        s.actions,
    )


def is_known(s: Skill, known: Iterable[Skill]) -> bool:
    c = canonical(s)
    return any(canonical(k) == c for k in known)


class Learner:
    """Learns from the frames the problem solver achieved into ``executor``'s skill memory;
    ``learned``: the skills learned so far, in order."""

    def __init__(self, executor: Executor, enabled: bool = True):
        self.executor = executor
        self.enabled = enabled
        self.learned: tuple[Skill, ...] = ()

    def __call__(self, f: GoalFrame, pi: PerceptIndex, bi: BeliefIndex,
                 events: list[Event]) -> None:
        if not self.enabled:
            return
        objects = {p.name: p.type for p in pi.percepts}
        if isinstance(f.work, SkillStep) and (f.chain or f.chains):
            # one skill per chaining step whose precondition came true, the last one last
            chains = [c for c in f.chains if c != f.chain] + ([f.chain] if f.chain else [])
            for chain in chains:
                self._add(self._from_chain(f, chain, objects), events)
        elif isinstance(f.work, Decomposition) and f.work.binding is not None:
            d = f.work
            goal = substitute(d.concept.head, d.binding.as_dict())
            names = {o: v.name for v, o in d.binding.bindings if isinstance(o, str)}
            new = from_concept_chain(goal, d.achieved, Snapshot(d.held_at_start),
                                     d.initially_true, objects, names)
            self._add(new, events)

    def _from_chain(self, f: GoalFrame, chain: Chain, objects: dict) -> Skill:
        i, bt, pre = chain
        s = self.executor.skills[i]
        b = dict(bt)
        goal = achieved(s, b, f.goal)  # a v3.1 skill: the effect chained on, not its name
        pats = [object_pattern(p, b) for p in s.percepts]
        names = {o: v.name for v, o in bt if isinstance(o, str)}
        held = Snapshot(f.held_at_chain.get(chain))
        others = [x for x in (substitute(c, b) for c in s.start) if x != pre and x in held]
        return from_skill_chain(goal, pre, pats, objects, names, others)

    def _add(self, new: Skill, events: list[Event]) -> None:
        if not new.subgoals or is_known(new, self.executor.skills):
            return
        self.executor.add(new)
        self.learned = self.learned + (new,)
        events.append(Learned(skill_text(new)))
