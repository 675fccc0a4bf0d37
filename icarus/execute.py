"""Teleoreactive skill selection: find an executable skill path top-down from a goal.

Start conditions are checked when a skill instance is first selected; ``:requires`` holds
throughout. Satisfied subgoals are skipped; the current path is preferred while it still
applies. Goals may hold variables; matching binds them against beliefs.

A skill is retrieved for a positive goal by its head; for a negated goal ``(not P)`` by an
effect ``(not P')`` that unifies with it (a skill with an ``effects`` view, as the v3.1
dialect states them), or else through a concept whose definition excludes it (a path for
``(clear a)`` serves ``(not (on ?any a))``). No instance of a negated goal's variables may
hold (universal).
"""

from __future__ import annotations

if __name__ == "__main__":  # a library module, not a script
    raise SystemExit(f"error: {__file__} is a library module, not a script; "
                     "the commands: icarus, icarus-run, icarus-replay, icarus-compare")

from collections.abc import Iterable
from dataclasses import dataclass

from .budget import Budget, OverBudget, budget_error
from .env import Action
from .errors import KnowledgeError, Pos
from .goals import excluders
from .interp import compile_expr
from .match import BeliefIndex, PerceptIndex, located, plan, solve, substitute
from .terms import Knowledge, Literal, Skill, Var
from .unparse import literal_text

MAX_BINDINGS = 64  # binding sets tried per skill per goal before giving up on that skill


@dataclass(frozen=True, slots=True)
class SkillInstance:
    """A skill with its bindings: what goes into the motor buffer or a path."""

    index: int  # position of the skill in the skill memory
    goal: Literal  # the head, instantiated
    bindings: tuple[tuple[Var, object], ...]

    def binding_dict(self) -> dict[Var, object]:
        return dict(self.bindings)


Path = tuple[SkillInstance, ...]


class Executor:
    """Skill memory compiled for matching."""

    def __init__(self, knowledge: Knowledge, tol: float):
        self.tol = tol
        self.budget: Budget | None = None  # the cycle's join budget (set by the agent)
        self.skills: list[Skill] = []
        self.by_pred: dict[str, list[int]] = {}
        self.deleters: dict[str, list[tuple[int, Literal]]] = {}  # pred -> (skill, P of (not P))
        self._plans: dict[tuple, tuple] = {}
        self.concepts: dict[str, list] = {}
        for c in knowledge.concepts:
            self.concepts.setdefault(c.head.pred, []).append(c)
        self._excluders: dict[Literal, list[Literal]] = {}
        for s in knowledge.skills:
            self.add(s)
        self.given = len(self.skills)  # skills after these were learned in the run

    def add(self, skill: Skill) -> int:
        i = len(self.skills)
        self.skills.append(skill)
        self.by_pred.setdefault(skill.head.pred, []).append(i)
        for e in getattr(skill, "effects", ()):
            if e.negated:
                self.deleters.setdefault(e.pred, []).append((i, e.positive()))
        return i

    def retrieve(self, goal: Literal) -> list[tuple[int, Literal]]:
        """The skills for ``goal``, each with the literal of it that unifies with the goal
        (its head for a positive goal, the positive form of a deleting effect otherwise)."""
        if goal.negated:
            return list(self.deleters.get(goal.pred, ()))
        return [(i, self.skills[i].head) for i in self.by_pred.get(goal.pred, ())]

    # -- matching -----------------------------------------------------------------------

    def _plan(self, i: int, which: str, bound: frozenset[Var]):
        key = (i, which, bound)
        p = self._plans.get(key)
        if p is None:
            s = self.skills[i]
            lits = {"requires": s.requires, "percepts": ()}.get(which, s.start + s.requires)
            p = plan(s.percepts, lits, (), bound, self.tol)
            self._plans[key] = p
        return p

    def instances(
        self, i: int, goal: Literal, pi: PerceptIndex, bi: BeliefIndex, which: str = "start",
        via: Literal | None = None,
    ) -> Iterable[dict[Var, object]]:
        """Bindings under which skill ``i`` applies to ``goal``: its percepts and ``which``
        conditions ("start" = start and requires, "requires", or "percepts" alone). ``via``:
        the skill's literal unified with the goal (default its head)."""
        b0 = unify_head(via or self.skills[i].head, goal)  # the sign is not compared
        if b0 is None:
            return ()
        return self._solve(i, self._plan(i, which, frozenset(b0)), pi, bi, b0)

    def _solve(self, i: int, steps, pi: PerceptIndex, bi: BeliefIndex, b0: dict):
        try:
            return solve(steps, pi, bi, b0, self.tol, budget=self.budget)
        except OverBudget:
            s = self.skills[i]
            raise budget_error(f"skill {literal_text(s.head)}", s.pos, self.budget) from None

    def percept_matches(self, i: int, goal: Literal, pi: PerceptIndex, bi: BeliefIndex,
                        via: Literal | None = None):
        """Bindings under which skill ``i``'s head and percepts match (start ignored)."""
        return self.instances(i, goal, pi, bi, "percepts", via)

    # -- paths --------------------------------------------------------------------------

    def find_path(
        self,
        goal: Literal,
        pi: PerceptIndex,
        bi: BeliefIndex,
        previous: Path = (),
        banned: frozenset = frozenset(),
        protected: frozenset = frozenset(),
        max_depth: int = 12,
    ) -> Path | None:
        """An executable path for ``goal``, or None (an impasse); () if it already holds.

        ``banned``: skill instances (index, bindings) not to use (their action failed).
        ``protected``: objects no primitive action may act on (its first argument)."""
        if holds(goal, bi):
            return ()
        prev = {(p.index, p.bindings) for p in previous}
        return self._find(goal, pi, bi, previous, prev, banned, protected, 0, (), max_depth)

    def _find(self, goal, pi, bi, previous, prev, banned, protected, depth, on_path, max_depth):
        if depth > max_depth:
            return None
        for i, via in self.retrieve(goal):
            s = self.skills[i]
            for b in self._candidates(i, goal, pi, bi, previous, prev, via):
                inst = _instance(i, s, b)
                key = (inst.index, inst.bindings)
                if key in banned or key in on_path:
                    continue
                if s.primitive:
                    if protected and any(
                        a.args and a.args[0] in protected for a in self.actions(inst)
                    ):
                        continue
                    return (inst,)
                sub = None
                for sg in s.subgoals:
                    g = substitute(sg, b)
                    if holds(g, bi):
                        continue
                    sub = self._find(g, pi, bi, previous, prev, banned, protected, depth + 1,
                                     on_path + (key,), max_depth)
                    break  # only the first unsatisfied subgoal is worked on
                if sub:
                    return (inst,) + sub
        if goal.negated:  # a path for a concept that excludes it
            if goal not in self._excluders:
                self._excluders[goal] = excluders(goal, self.concepts)
            for lit in self._excluders[goal]:
                if holds(lit, bi):
                    continue
                sub = self._find(lit, pi, bi, previous, prev, banned, protected, depth + 1,
                                 on_path, max_depth)
                if sub:
                    return sub
        return None

    def _candidates(self, i, goal, pi, bi, previous: Path, prev: set, via=None):
        for p in previous:  # the current path first, checked on :requires only
            if p.index == i and not goal.negated and _matches_goal(p.goal, goal):
                b0 = p.binding_dict()
                steps = self._plan(i, "requires", frozenset(b0))
                if next(self._solve(i, steps, pi, bi, b0), None) is not None:
                    yield b0
        n = 0
        for b in self.instances(i, goal, pi, bi, via=via):
            if (i, tuple(sorted(b.items(), key=_key))) in prev:
                continue
            yield b
            n += 1
            if n >= MAX_BINDINGS:
                return

    def actions(self, inst: SkillInstance) -> tuple[Action, ...]:
        s = self.skills[inst.index]
        b = inst.binding_dict()
        return tuple(
            Action(a.fn, tuple(located(compile_expr(x, self.tol), a, "action")(b) for x in a.args))
            for a in s.actions
        )


def action_uses(knowledge: Knowledge) -> tuple[tuple[str, Pos | None, Skill], ...]:
    """Every action the knowledge can issue: (name, where the skill uses it, the skill), in
    file order. Learned skills only reuse these (icarus.learning), so this is all of them."""
    return tuple((a.fn, a.pos or s.pos, s) for s in knowledge.skills for a in s.actions)


def check_actions(knowledge: Knowledge, registered, world: str = "the world") -> None:
    """Raise :class:`KnowledgeError` at the first action ``registered`` (the world's action
    names, e.g. ``KinematicWorld.action_names()``) lacks: its name, file:line:col, the
    registered names. Call before the world is built."""
    known = {str(n).lower() for n in registered}
    for name, pos, s in action_uses(knowledge):
        if name.lower() not in known:
            raise KnowledgeError(
                f"unknown action {name!r} in skill {literal_text(s.head)}: {world} registers "
                f"only {', '.join(sorted(known)) or 'no actions'}", pos)


def unify_head(head: Literal, goal: Literal) -> dict[Var, object] | None:
    """Bindings of the head's variables to the goal's constants, or None if they clash.
    Goal variables stay unbound, for matching to bind."""
    if head.arity != goal.arity:
        return None
    b: dict[Var, object] = {}
    for h, g in zip(head.args, goal.args, strict=True):
        if isinstance(g, Var):
            continue
        if isinstance(h, Var):
            if b.setdefault(h, g) != g:
                return None
        elif h != g:
            return None
    return b


def holds(goal: Literal, bi: BeliefIndex) -> bool:
    """Whether some belief matches ``goal`` (its variables existential)."""
    mask = tuple(i for i, a in enumerate(goal.args) if not isinstance(a, Var))
    key = tuple(goal.args[i] for i in mask)
    for fact in bi.lookup(goal.pred, mask, key):
        if _consistent(goal.args, fact):
            result = True
            break
    else:
        result = False
    return (not result) if goal.negated else result


def _consistent(args, fact) -> bool:
    seen: dict[Var, object] = {}
    for a, v in zip(args, fact, strict=False):
        if isinstance(a, Var):
            if seen.setdefault(a, v) != v:
                return False
    return len(args) == len(fact)


def _matches_goal(head: Literal, goal: Literal) -> bool:
    return head.pred == goal.pred and all(
        isinstance(g, Var) or h == g for h, g in zip(head.args, goal.args, strict=True)
    )


def _key(item):
    return (item[0].name, repr(item[1]))


def _instance(i: int, s: Skill, b: dict[Var, object]) -> SkillInstance:
    head = substitute(s.head, b)
    return SkillInstance(i, head, tuple(sorted(b.items(), key=_key)))
