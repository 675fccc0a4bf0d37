"""Means-ends problem solving over a goal stack, interleaved with execution.

Invoked when no executable skill path exists for the current goal. Skill chaining first
(a skill for the goal whose start conditions are unmet: push one of them), concept chaining
otherwise (decompose the goal with its definition and push a subconcept). The variants
differ only in how a decomposed goal's variables get their bindings:

- ``original``: goal variables are constants (the published solver), so an
  underspecified goal is unsatisfiable; ``grounding`` binds them up front instead.
- ``extended``: the paper's Section III-B (:func:`icarus.bindings.select_extended`).
- ``optimal``: fewest moves over placements of the letter (:mod:`icarus.optimal`).

Every decision is an event (a plain dict with ``kind``); the solver never does I/O.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from .bindings import BindingSet, Selection, select_extended
from .execute import Executor, Path, holds, unify_head
from .match import BeliefIndex, PerceptIndex, substitute
from .optimal import select_optimal
from .terms import Concept, Literal, Var
from .unparse import literal_text

VARIANTS = ("original", "extended", "optimal")
MAX_DECISIONS = 200  # per cycle, before the solver yields
MAX_RIVALS_SHOWN = 10
MAX_PUSHES = 3  # a subgoal pushed this often without coming to hold counts as failed


@dataclass(eq=False)
class Frame:
    goal: Literal
    depth: int
    kind: str = "new"  # new | skill | concept
    # skill chaining
    chain: tuple | None = None  # (skill index, bindings tuple, precondition)
    tried: set = field(default_factory=set)
    concept_tried: bool = False
    # concept chaining
    concept: Concept | None = None
    subgoals: list[Literal] = field(default_factory=list)
    binding: BindingSet | None = None
    alternatives: list[BindingSet] = field(default_factory=list)
    initially_true: list[Literal] = field(default_factory=list)
    held_at_start: BeliefIndex | None = None
    failed_sub: set = field(default_factory=set)
    achieved: list[tuple[Literal, tuple[Literal, ...]]] = field(default_factory=list)
    pre: list[Literal] = field(default_factory=list)  # starts of skills first run for it
    protected: frozenset = frozenset()
    tried_bindings: set = field(default_factory=set)
    pushes: dict = field(default_factory=dict)  # subgoal -> times pushed
    why: str = ""  # why decomposition found no bindings, for the failure reason
    solved: bool = False  # problem solving worked on this frame


@dataclass(frozen=True)
class Outcome:
    path: Path | None = None
    done: bool = False
    failure: str = ""


class ProblemSolver:
    def __init__(
        self,
        executor: Executor,
        concepts: tuple[Concept, ...],
        variant: str,
        depth_limit: int,
        tol: float,
        learn: Callable[[Frame, PerceptIndex, BeliefIndex, list], None],
    ):
        self.ex = executor
        self.concepts: dict[str, list[Concept]] = {}
        for c in concepts:
            self.concepts.setdefault(c.head.pred, []).append(c)
        self.variant = variant
        self.depth_limit = depth_limit
        self.tol = tol
        self.learn = learn
        self.stack: list[Frame] = []
        self.banned: set = set()
        # goals that failed, per world state (the percepts): a state seen again is not
        # searched again the same way, so grasp / put-back loops end
        self.memos: dict[object, set[Literal]] = {}
        self.state: object = None

    @property
    def memo(self) -> set[Literal]:
        return self.memos.setdefault(self.state, set())

    # -- the cycle's decision -------------------------------------------------------------

    def decide(
        self, pi: PerceptIndex, bi: BeliefIndex, previous: Path, events: list[dict]
    ) -> Outcome:
        self._pop_satisfied(pi, bi, events)
        for _ in range(MAX_DECISIONS):
            if not self.stack:
                return Outcome(done=True)
            top = self.stack[-1]
            if holds(top.goal, bi):
                self._achieved(pi, bi, events)
                continue
            path = self.ex.find_path(
                top.goal, pi, bi, previous, frozenset(self.banned), self._protected(),
                self.depth_limit,
            )
            if path:
                if not top.pre:
                    first = self.ex.skills[path[0].index]
                    b = path[0].binding_dict()
                    top.pre = [substitute(x, b) for x in first.start]
                return Outcome(path=path)
            if len(self.stack) == 1 and top.kind == "new" and not top.solved:
                events.append({"kind": "impasse", "goal": literal_text(top.goal)})
            failure = self._solve_step(top, pi, bi, events)
            if failure:
                return Outcome(failure=failure)
        events.append({"kind": "thinking", "note": f"{MAX_DECISIONS} problem-solving steps "
                       "without an executable skill; continuing next cycle"})
        return Outcome()

    def action_failed(self, pi, bi, reason: str, events) -> None:
        """The same action failed again: give up the binding set of the nearest concept
        frame for another one chosen afresh (as a failed subgoal would), so the solver stops
        returning to a spot or block that does not work. Without another binding set (a
        ground goal) nothing changes: the action is retried up to the agent's limit."""
        for i in range(len(self.stack) - 1, -1, -1):
            f = self.stack[i]
            if f.kind == "concept" and f.binding is not None:
                nxt = self._next_binding(f, pi, bi)
                if nxt is None:
                    return
                while len(self.stack) > i + 1:
                    g = self.stack.pop()
                    events.append({"kind": "popped", "goal": literal_text(g.goal),
                                   "why": "an action under it failed again"})
                self._backtrack(f, nxt, f"an action failed again: {reason}", bi, events)
                return

    def _pop_satisfied(self, pi, bi, events) -> None:
        for i, f in enumerate(self.stack):
            if holds(f.goal, bi):
                while len(self.stack) > i + 1:
                    if holds(self.stack[-1].goal, bi):
                        self._achieved(pi, bi, events)
                        continue
                    g = self.stack.pop()
                    events.append({"kind": "popped", "goal": literal_text(g.goal),
                                   "why": "an enclosing goal holds"})
                return

    def _achieved(self, pi, bi, events) -> None:
        f = self.stack.pop()
        events.append({"kind": "achieved", "goal": literal_text(f.goal), "depth": f.depth})
        if f.solved:
            self.learn(f, pi, bi, events)
        if self.stack:
            parent = self.stack[-1]
            if parent.kind == "concept":
                parent.achieved.append((f.goal, tuple(f.pre)))
                if parent.binding is not None and self.variant != "original":
                    parent.protected = parent.protected | {
                        a for a in f.goal.args if isinstance(a, str)}
            parent.pre.extend(p for p in f.pre if p not in parent.pre)

    # -- one problem-solving step on the top frame ----------------------------------------

    def _solve_step(self, top: Frame, pi, bi, events) -> str:
        if top.kind == "concept":
            return self._next_subgoal(top, pi, bi, events)
        if top.depth >= self.depth_limit:
            return self._fail(top, f"depth limit {self.depth_limit} reached", pi, bi, events)
        if self.variant != "original" and not top.concept_tried and _has_vars(top.goal):
            # An underspecified goal: skill chaining would bind its variables by percept
            # order (a learned letter skill's start conditions on b1, b2, ...), which is the
            # grounding the extension replaces; decompose with chosen bindings first.
            top.concept_tried = True
            if self._concept_chain(top, pi, bi, events):
                return ""
        if self._skill_chain(top, pi, bi, events):
            return ""
        if not top.concept_tried:
            top.concept_tried = True
            if self._concept_chain(top, pi, bi, events):
                return ""
        reason = top.why or (
            f"no skill achieves {literal_text(top.goal)} and no definition decomposes it"
        )
        return self._fail(top, reason, pi, bi, events)

    def _protected(self) -> frozenset:
        """Objects the nearest concept-chaining frame keeps in place (its anchors and the
        objects of subgoals achieved since)."""
        for f in reversed(self.stack):
            if f.kind == "concept" and f.binding is not None:
                return f.protected
        return frozenset()

    def _touches_protected(self, i: int, b: dict) -> bool:
        protected = self._protected()
        if not protected:
            return False
        s = self.ex.skills[i]
        for a in s.actions:
            arg = a.args[0] if a.args else None
            if isinstance(arg, Var):
                arg = b.get(arg)
            if arg in protected:
                return True
        return False

    def _on_stack(self, lit: Literal) -> bool:
        return any(f.goal == lit for f in self.stack)

    def _skill_chain(self, top: Frame, pi, bi, events) -> bool:
        """Push an unmet start condition of a skill for the goal. Among the skills and
        bindings, the one with the fewest unmet start conditions goes first (then skill
        order, then binding order): the closest to executable."""
        options = []
        for i in self.ex.by_pred.get(top.goal.pred, ()):
            s = self.ex.skills[i]
            if not s.start:
                continue
            for n, b in enumerate(self.ex.percept_matches(i, top.goal, pi, bi)):
                if n >= 16:
                    break
                if s.primitive and self._touches_protected(i, b):
                    continue
                bt = tuple(sorted(b.items(), key=lambda kv: kv[0].name))
                unmet = [substitute(c, b) for c in s.start]
                unmet = [c for c in unmet if not holds(c, bi)]
                for pre in unmet:
                    if pre.negated or self._on_stack(pre) or (i, bt, pre) in top.tried \
                            or pre in self.memo:
                        continue
                    options.append((len(unmet), len(options), i, bt, pre))
                    break
        if not options:
            return False
        _, _, i, bt, pre = min(options)
        s = self.ex.skills[i]
        top.tried.add((i, bt, pre))
        top.kind, top.chain, top.solved = "skill", (i, bt, pre), True
        if top.held_at_start is None:
            top.held_at_start = bi
        events.append({
            "kind": "skill-chain", "goal": literal_text(top.goal),
            "skill": literal_text(s.head), "skill_index": i,
            "precondition": literal_text(pre), "alternatives": len(options) - 1,
        })
        self._push(pre, top, events)
        return True

    def _concept_chain(self, top: Frame, pi, bi, events) -> bool:
        for c in self.concepts.get(top.goal.pred, ()):
            rels = [r for r in c.relations if not r.negated]
            if not rels:
                continue
            initial = unify_head(c.head, top.goal)
            if initial is None:
                continue
            selection = self._select(c, initial, top.goal, pi, bi)
            events.append({
                "kind": "decompose", "goal": literal_text(top.goal), "variant": self.variant,
                "subgoals": [literal_text(r) for r in rels],
                "counts": _pred_counts(rels),
            })
            if selection.chosen is None:
                top.why = selection.reason
                events.append({"kind": "no-bindings", "goal": literal_text(top.goal),
                               "reason": selection.reason})
                continue
            top.kind, top.concept, top.solved = "concept", c, True
            top.alternatives = list(selection.rivals)
            top.held_at_start = bi
            self._instantiate(top, selection.chosen, bi, events, selection)
            return True
        return False

    def _select(self, c: Concept, initial, goal: Literal, pi, bi,
                exclude: frozenset = frozenset()) -> Selection:
        ground = not any(isinstance(a, Var) for a in goal.args)
        free = _free_order(pi, bi)
        if ground and all(v in initial for r in c.relations for v in r.vars()):
            b = tuple(sorted(initial.items(), key=lambda kv: kv[0].name))
            rels = [r for r in c.relations if not r.negated]
            sat = tuple(i for i, r in enumerate(rels) if holds(substitute(r, initial), bi))
            left = tuple(i for i in range(len(rels)) if i not in sat)
            return Selection(BindingSet(b, sat, left), ())
        if self.variant == "optimal":
            return select_optimal(c, initial, pi, self.tol, free, exclude, self.ex.budget)
        return select_extended(c, initial, pi, bi, free, self.tol, exclude, self.ex.budget)

    def _instantiate(self, top: Frame, chosen: BindingSet, bi, events, selection=None) -> None:
        b = chosen.as_dict()
        rels = [r for r in top.concept.relations if not r.negated]
        top.binding = chosen
        top.protected = frozenset(chosen.anchors)
        top.subgoals = [substitute(r, b) for r in rels]
        top.initially_true = [sg for sg in top.subgoals if holds(sg, bi)]
        top.failed_sub = set()
        ev = {
            "kind": "bindings", "goal": literal_text(top.goal), "chosen": chosen.to_json(),
            "satisfied": [literal_text(top.subgoals[i]) for i in chosen.satisfied],
            "satisfied_counts": _pred_counts([rels[i] for i in chosen.satisfied]),
            "left_out": [literal_text(top.subgoals[i]) for i in chosen.left_out],
            "rivals": [r.to_json() for r in top.alternatives[:MAX_RIVALS_SHOWN]],
            "rival_count": len(top.alternatives),
        }
        events.append(ev)
        bound_by_beliefs = {v for i in chosen.satisfied for v in rels[i].vars()}
        inst = {f"?{v.name}": o for v, o in chosen.bindings if v not in bound_by_beliefs}
        if inst:
            events.append({"kind": "instantiate", "goal": literal_text(top.goal),
                           "free_objects": inst})

    def _next_binding(self, f: Frame, pi, bi) -> BindingSet | None:
        """Another binding set, chosen afresh in the current state, not tried before."""
        f.tried_bindings.add(f.binding.bindings)
        initial = unify_head(f.concept.head, f.goal) or {}
        sel = self._select(f.concept, initial, f.goal, pi, bi, frozenset(f.tried_bindings))
        for bs in ((sel.chosen,) if sel.chosen else ()) + sel.rivals:
            if bs.bindings not in f.tried_bindings:
                f.alternatives = [r for r in sel.rivals if r.bindings not in f.tried_bindings]
                return bs
        return None

    def _next_subgoal(self, top: Frame, pi, bi, events) -> str:
        for sg, n in top.pushes.items():
            if n >= MAX_PUSHES and sg not in top.failed_sub:
                top.failed_sub.add(sg)
                events.append({"kind": "failed", "goal": literal_text(sg),
                               "reason": f"worked on {n} times without holding"})
        unsat = [
            (i, sg) for i, sg in enumerate(top.subgoals)
            if not holds(sg, bi) and sg not in top.failed_sub and not self._on_stack(sg)
            and sg not in self.memo
        ]
        if len(top.achieved) > 4 * len(top.subgoals) + 4:
            return self._fail(top, "its subgoals keep undoing each other", pi, bi, events)
        if not unsat:
            if any(not holds(sg, bi) for sg in top.subgoals):
                return self._fail(top, "every remaining subgoal failed", pi, bi, events)
            return self._fail(top, "all subgoals hold but the goal does not", pi, bi, events)
        if self.variant != "original":
            # work outward from what stays in place: a subgoal joining an anchored object
            # to a free one first; one with no anchored object only when none is left
            # (a relation that holds outside the chosen consistent part is in the wrong
            # place: its objects are not anchors, it will be broken and redone)
            anch = set(top.protected)

            def category(sg):
                n = sum(1 for a in sg.args if a in anch)
                return 0 if n == 1 else (1 if n == 0 else 2)

            best = min(category(sg) for _, sg in unsat)
            unsat = [(i, sg) for i, sg in unsat if category(sg) == best]
        choice = unsat[0]
        now = False
        for i, sg in unsat:
            if self.ex.find_path(sg, pi, bi, (), frozenset(self.banned), self._protected(),
                                 self.depth_limit):
                choice, now = (i, sg), True
                break
        top.pushes[choice[1]] = top.pushes.get(choice[1], 0) + 1
        events.append({"kind": "subgoal", "goal": literal_text(top.goal),
                       "subgoal": literal_text(choice[1]), "achievable_now": now,
                       "candidates": [literal_text(sg) for _, sg in unsat]})
        self._push(choice[1], top, events)
        return ""

    def _push(self, lit: Literal, parent: Frame, events) -> None:
        self.stack.append(Frame(lit, parent.depth + 1))
        events.append({"kind": "push", "goal": literal_text(lit), "depth": parent.depth + 1})

    def _backtrack(self, f: Frame, nxt: BindingSet, reason: str, bi, events) -> None:
        events.append({"kind": "backtrack", "goal": literal_text(f.goal), "reason": reason,
                       "next": nxt.to_json()})
        self._instantiate(f, nxt, bi, events)
        f.achieved = []
        f.pushes = {}

    def _fail(self, f: Frame, reason: str, pi, bi, events) -> str:
        assert self.stack and self.stack[-1] is f
        if f.kind == "concept" and f.binding is not None:
            nxt = self._next_binding(f, pi, bi)
            if nxt is not None:
                self._backtrack(f, nxt, reason, bi, events)
                return ""
        self.stack.pop()
        self.memo.add(f.goal)
        events.append({"kind": "failed", "goal": literal_text(f.goal), "reason": reason})
        if not self.stack:
            return f"goal {literal_text(f.goal)} failed: {reason}"
        parent = self.stack[-1]
        if parent.kind == "concept":
            parent.failed_sub.add(f.goal)
            if self.variant != "original" and parent.binding is not None:
                # every subgoal is needed: these bindings cannot succeed; choose others now
                return self._fail(parent, f"subgoal {literal_text(f.goal)} failed: {reason}",
                                  pi, bi, events)
        elif parent.kind == "skill":
            parent.kind = "new"  # try another precondition, another skill, or concepts
        return ""


def _pred_counts(lits) -> dict[str, int]:
    out: dict[str, int] = {}
    for r in lits:
        out[r.pred] = out.get(r.pred, 0) + 1
    return out


def _free_order(pi: PerceptIndex, bi: BeliefIndex) -> list[str]:
    """Objects for instantiation: free ones (in no relation) first, then by name; blocks
    out of the robot's reach (no ``in-reach`` belief) after all the others."""
    names = sorted({p.name for p in pi.percepts if p.type == "block"})
    free = {a[0] for a in bi.facts.get("free", ())}
    reach = {a[0] for a in bi.facts.get("in-reach", ())}
    return sorted(names, key=lambda n: (n not in reach, n not in free))


def _has_vars(lit: Literal) -> bool:
    return any(isinstance(a, Var) for a in lit.args)
