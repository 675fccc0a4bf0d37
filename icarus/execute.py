"""Teleoreactive skill selection: find an executable skill path top-down from a goal.

Start conditions are checked when a skill instance is first selected; ``:requires`` holds
throughout. Satisfied subgoals are skipped; the current path is preferred while it still
applies. Goals may hold variables; matching binds them against beliefs.

A skill is retrieved for a positive goal by its head (Stanford) or by a positive effect
(v3.1) that unifies with it; for a negated goal ``(not P)`` by an effect ``(not P')`` that
unifies with it, or else through a concept whose definition excludes it (a path for
``(clear a)`` serves ``(not (on ?any a))``). No instance of a negated goal's variables may
hold (universal).

v3.1 skills (:mod:`icarus.terms`, ``dialect == V31``) execute as the v3.1 interpreter runs an
intention: ``:conditions`` are checked when the skill instance is first selected (as a
Stanford ``:start``), ``:tests`` filter its bindings, ``:action`` is its one primitive
call, and ``:subskills`` are an ordered list of calls, each resolved to the v3.1 skills of
that name and arity (by head unification, then their conditions). The list is worked
through with a pointer that never moves back while the instance stays on the path (the
step is carried in :attr:`SkillInstance.step`): each cycle, from the pointer on, a call
whose effects all hold already is passed over (a call of a skill with no effects once its
one action has run), and the first other call is the one worked on; a call that has no
executable path leaves the instance without one (an impasse). A macro whose calls are all
done is complete when its effects hold. (Re-evaluating the list from its first call every
cycle instead would undo recursive solutions: the Tower of Hanoi's third step takes apart
the tower the first one built.) When the path is lost (an action failed), the next
selection starts from the first call whose effects do not hold.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field, replace

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .budget import Budget, OverBudget, budget_error
from .env import Action
from .errors import KnowledgeError, Pos
from .goalmatch import holds, unify_head
from .goals import excluders
from .interp import compile_expr
from .match import BeliefIndex, PerceptIndex, located, plan, solve, substitute
from .terms import V31, Knowledge, Literal, Skill, Var, canonical_bindings, expr_vars
from .unparse import literal_text

MAX_BINDINGS = 64  # binding sets tried per skill per goal before giving up on that skill


@dataclass(frozen=True, slots=True)
class SkillInstance:
    """A skill with its bindings: what goes into the motor buffer or a path."""

    index: int  # position of the skill in the skill memory
    goal: Literal  # the head, instantiated
    bindings: tuple[tuple[Var, object], ...]
    # the subskill call a v3.1 macro works on (its pointer into :subskills); not identity
    step: int = field(default=0, compare=False, hash=False)

    def binding_dict(self) -> dict[Var, object]:
        return dict(self.bindings)


Path = tuple[SkillInstance, ...]


@dataclass(frozen=True, slots=True)
class _Search:
    """What one path search reads: the state, the previous path (and each of its
    instances' position in it), and the instances it may not use."""

    pi: PerceptIndex
    bi: BeliefIndex
    previous: Path
    prev: dict  # (index, bindings) -> position in previous
    banned: frozenset
    protected: frozenset
    max_depth: int
    reserved: frozenset = frozenset()  # objects the goal's own variables may not take


class Executor:
    """Skill memory compiled for matching."""

    def __init__(self, knowledge: Knowledge, tol: float):
        self.tol = tol
        self.budget: Budget | None = None  # the cycle's join budget (set by the agent)
        self.skills: list[Skill] = []
        self.by_pred: dict[str, list[int]] = {}  # Stanford skills by the concept of their head
        self.adders: dict[str, list[tuple[int, Literal]]] = {}  # pred -> (v3.1 skill, effect)
        self.ops: dict[str, list[int]] = {}  # v3.1 skills by name, for :subskills calls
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
        if skill.dialect == V31:
            self.ops.setdefault(skill.head.pred, []).append(i)
        else:
            self.by_pred.setdefault(skill.head.pred, []).append(i)
        for e in skill.effects:
            table = self.deleters if e.negated else self.adders
            table.setdefault(e.pred, []).append((i, e.positive()))
        return i

    def retrieve(self, goal: Literal) -> list[tuple[int, Literal]]:
        """The skills for ``goal``, in skill-memory order, each with the literal of it that
        unifies with the goal: a Stanford skill's head or a v3.1 skill's positive effect
        for a positive goal, the positive form of a deleting effect for a negated one."""
        if goal.negated:
            return list(self.deleters.get(goal.pred, ()))
        out = [(i, self.skills[i].head) for i in self.by_pred.get(goal.pred, ())]
        out += [(i, e) for i, e in self.adders.get(goal.pred, ()) if e.arity == goal.arity]
        return sorted(out, key=lambda x: x[0])

    def callees(self, call: Literal) -> list[tuple[int, Literal]]:
        """The v3.1 skills a subskill call names (same name and arity), each with its head."""
        return [(i, self.skills[i].head) for i in self.ops.get(call.pred, ())
                if self.skills[i].head.arity == call.arity]

    def call_done(self, call: Literal, bi: BeliefIndex) -> bool:
        """Whether a subskill call has nothing left to do: the effects of a skill it names
        (instantiated through the call) all hold. A skill with no effects is never done
        this way (it is done once its action has run)."""
        for i, head in self.callees(call):
            b = unify_head(head, call)
            effects = self.skills[i].effects
            if b is not None and effects and all(holds(substitute(e, b), bi) for e in effects):
                return True
        return False

    def pending(self, i: int, b: dict, bi: BeliefIndex) -> list[Literal]:
        """The next goal a non-primitive skill instance works on, for the problem solver
        to push when it has no path: a Stanford skill's first unsatisfied subgoal; for a
        v3.1 skill, the first effect that does not hold of its first call not yet done."""
        s = self.skills[i]
        if s.dialect != V31:
            return [g for g in (substitute(x, b) for x in s.subgoals) if not holds(g, bi)][:1]
        for c in s.subskills:
            call = substitute(c, b)
            if self.call_done(call, bi):
                continue
            for j, head in self.callees(call):
                hb = unify_head(head, call)
                if hb is None:
                    continue
                unmet = [g for g in (substitute(e, hb) for e in self.skills[j].effects)
                         if not holds(g, bi)]
                if unmet:
                    return unmet[:1]
        return []

    # -- matching -----------------------------------------------------------------------

    def _plan(self, i: int, which: str, bound: frozenset[Var]):
        key = (i, which, bound)
        p = self._plans.get(key)
        if p is None:
            s = self.skills[i]
            lits = {"requires": s.requires, "percepts": ()}.get(which, s.start + s.requires)
            known = set(bound) | {v for x in s.percepts for v in x.vars()} | {
                v for x in lits if not x.negated for v in x.vars()}
            tests = tuple(t for t in s.tests if all(v in known for v in expr_vars(t)))
            p = plan(s.percepts, lits, tests, bound, self.tol)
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
        reserved: frozenset = frozenset(),
    ) -> Path | None:
        """An executable path for ``goal``, or None (an impasse); () if it already holds.

        ``banned``: skill instances (index, bindings) not to use (their action failed).
        ``protected``: objects no primitive action may act on (its first argument).
        ``reserved``: objects the goal's variables may not be bound to (they serve another
        goal)."""
        if holds(goal, bi):
            return ()
        ctx = _Search(pi, bi, previous, {(p.index, p.bindings): k for k, p in enumerate(previous)},
                      banned, protected, max_depth, reserved)
        return self._find(goal, ctx, 0, ())

    def _find(self, goal: Literal, ctx: _Search, depth: int, on_path: tuple,
              call: bool = False) -> Path | None:
        """A path for ``goal`` (a concept goal), or for a v3.1 subskill ``call`` (then ()
        when the called skill, one with no effects, has nothing left to do)."""
        if depth > ctx.max_depth:
            return None
        for i, via in (self.callees(goal) if call else self.retrieve(goal)):
            s = self.skills[i]
            for b, step in self._candidates(i, goal, ctx, via):
                inst = _instance(i, s, b)
                key = (inst.index, inst.bindings)
                if key in ctx.banned or key in on_path:
                    continue
                if depth == 0 and ctx.reserved and _takes(goal, substitute(via, b), ctx.reserved):
                    continue
                if s.primitive:
                    if ctx.protected and any(
                        a.args and a.args[0] in ctx.protected for a in self.actions(inst)
                    ):
                        continue
                    return (inst,)
                if s.dialect == V31:
                    step, sub = self._calls(inst, s, b, step, ctx, depth, on_path + (key,))
                    if sub == () and call and not s.effects:
                        return ()  # a macro with no effects, all its calls done
                    inst = replace(inst, step=step)
                else:
                    sub = self._subgoals(s, b, ctx, depth, on_path + (key,))
                if sub:
                    return (inst,) + sub
        if goal.negated and not call:  # a path for a concept that excludes it
            if goal not in self._excluders:
                self._excluders[goal] = excluders(goal, self.concepts)
            for lit in self._excluders[goal]:
                if holds(lit, ctx.bi):
                    continue
                sub = self._find(lit, ctx, depth + 1, on_path)
                if sub:
                    return sub
        return None

    def _subgoals(self, s: Skill, b: dict, ctx: _Search, depth: int, on_path) -> Path | None:
        """A Stanford skill: only the first unsatisfied subgoal is worked on."""
        for sg in s.subgoals:
            g = substitute(sg, b)
            if not holds(g, ctx.bi):
                return self._find(g, ctx, depth + 1, on_path)
        return None

    def _calls(self, inst: SkillInstance, s: Skill, b: dict, step: int, ctx: _Search,
               depth: int, on_path) -> tuple[int, Path | None]:
        """A v3.1 macro: (the call worked on, its path); (n, ()) when every call is done."""
        ran = self._ran_last(inst, step, ctx)
        for k in range(step, len(s.subskills)):
            c = substitute(s.subskills[k], b)
            if (k == step and ran) or self.call_done(c, ctx.bi):
                continue
            sub = self._find(c, ctx, depth + 1, on_path, call=True)
            if sub != ():
                return k, sub
        return len(s.subskills), ()

    def _ran_last(self, inst: SkillInstance, step: int, ctx: _Search) -> bool:
        """Whether the previous path had this instance work on call ``step`` through a
        primitive skill with no effects (its one action has run: the call is done)."""
        k = ctx.prev.get((inst.index, inst.bindings))
        if k is None or k + 1 >= len(ctx.previous) or ctx.previous[k].step != step:
            return False
        nxt = self.skills[ctx.previous[k + 1].index]
        return nxt.primitive and not nxt.effects and nxt.dialect == V31

    def _candidates(self, i, goal, ctx: _Search, via=None):
        """(bindings, subskill pointer) of skill ``i`` for ``goal``: the current path's
        instance first, checked on :requires only, then new instances (start checked)."""
        for p in ctx.previous:
            if p.index != i or goal.negated:
                continue
            b0 = p.binding_dict()  # the literal retrieved by (a v3.1 skill: an effect)
            if _matches_goal(substitute(via, b0) if via is not None else p.goal, goal):
                steps = self._plan(i, "requires", frozenset(b0))
                if next(self._solve(i, steps, ctx.pi, ctx.bi, b0), None) is not None:
                    yield b0, p.step
        n = 0
        for b in self.instances(i, goal, ctx.pi, ctx.bi, via=via):
            if (i, canonical_bindings(b)) in ctx.prev:
                continue
            yield b, 0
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


def _takes(goal: Literal, lit: Literal, objects: frozenset) -> bool:
    """Whether ``lit`` binds a variable of ``goal`` to one of ``objects``."""
    return any(isinstance(g, Var) and x in objects
               for g, x in zip(goal.args, lit.args, strict=True))


def _matches_goal(head: Literal, goal: Literal) -> bool:
    return head.pred == goal.pred and all(
        isinstance(g, Var) or h == g for h, g in zip(head.args, goal.args, strict=True)
    )


def _instance(i: int, s: Skill, b: dict[Var, object]) -> SkillInstance:
    head = substitute(s.head, b)
    return SkillInstance(i, head, canonical_bindings(b))


def achieved(s: Skill, b: dict[Var, object], goal: Literal) -> Literal:
    """What an instance of ``s`` (bindings ``b``) achieves of ``goal``: a Stanford skill's
    head; a v3.1 skill's first positive effect that unifies with the goal."""
    if s.dialect == V31:
        for e in s.adds:
            lit = substitute(e, b)
            if lit.pred == goal.pred and unify_head(lit, goal) is not None:
                return lit
    return substitute(s.head, b)
