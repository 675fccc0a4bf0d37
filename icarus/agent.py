"""The ICARUS agent: memories and the cognitive cycle.

Each :meth:`Agent.step`: perceive -> infer beliefs -> (if no action is under way) select a
skill path top-down from the current goal, or problem-solve at an impasse -> put the
path's actions in the motor buffer and start them. The goal is a conjunction of literals,
positive or negated (one literal is a one-goal conjunction); :attr:`Agent.goal_status`
reports each goal's text and whether it holds. Without a goal the knowledge gives them:
its ``create-goals`` (one conjunction), else its ``create-problems`` solved in order, as
the v3.1 interpreter selects its active problem (a problem that holds when its turn comes is
passed over; the run succeeds when the last one holds). Returns an immutable
:class:`~icarus.record.CycleRecord`; performs no I/O and reads no clock.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from . import strategies
from .budget import DEFAULT_BUDGET, Budget
from .domain import NEUTRAL, Domain
from .env import Action, Environment, Status
from .events import (
    ActionFailed,
    ActionSucceeded,
    EndCause,
    Event,
    EventKind,
    Failure,
    Grounded,
    Loop,
    Problem,
    RetryLimit,
    VariablesAsConstants,
)
from .execute import Executor, Path
from .goalmatch import holds
from .goals import as_goals, goals_text, ground
from .infer import Inference
from .learning import Learner
from .match import BeliefIndex, PerceptIndex
from .record import ActionReport, BeliefTexts, CycleRecord, PathStep
from .solver import Outcome, ProblemSolver
from .terms import Knowledge, Literal, Skill, Var
from .unparse import literal_text, skill_text

GROUNDINGS = ("none", "name", "random")
MAX_REPEATS = 3  # starts of one skill instance in one world state before it is banned
MAX_ACTION_ATTEMPTS = 3  # failures of one action (skill instance) before the run ends
RETRY_LIMIT = "action failed past its retry limit"


@dataclass(frozen=True)
class SolverConfig:
    variant: str = "extended"  # a registered strategy (icarus.strategies): original | extended | ...
    grounding: str = "none"  # none | name | random: bind goal variables up front
    seed: int = 0  # for grounding=random
    depth_limit: int = 12

    def __post_init__(self):
        strategies.get(self.variant)  # a registered strategy, or ValueError listing them
        if self.grounding not in GROUNDINGS:
            raise ValueError(f"unknown grounding {self.grounding!r}; known: {', '.join(GROUNDINGS)}")
        if self.depth_limit < 1:
            raise ValueError("depth_limit must be >= 1")


@dataclass(frozen=True)
class AgentConfig:
    solver: SolverConfig = field(default_factory=SolverConfig)
    tolerance: float | None = None  # numeric comparisons in :tests; None: the domain's
    learning: bool = True
    # join rows one cycle's matching (inference and skill matching) may explore; more is an
    # icarus.budget.InferenceBudgetError naming the concept (see icarus.budget)
    inference_budget: int = DEFAULT_BUDGET
    # beliefs kept from cycle to cycle, only what depends on changed percepts recomputed
    # (icarus.incremental: the same beliefs); False: every belief from scratch every cycle
    incremental: bool = True

    def __post_init__(self):
        Budget(self.inference_budget)  # a positive whole number, or ValueError


class Agent:
    def __init__(self, knowledge: Knowledge, goal: Literal | tuple[Literal, ...] | None = None,
                 config: AgentConfig = AgentConfig(), domain: Domain = NEUTRAL):
        """``goal``: one literal, a sequence of literals (a conjunction), or None for the
        knowledge's ``create-goals`` or else its ``create-problems`` (in order). ``domain``:
        what the solver may ask of the domain (:mod:`icarus.domain`)."""
        self.knowledge = knowledge
        self.config = config
        self.domain = domain
        tol = self.tolerance = domain.tolerance if config.tolerance is None else config.tolerance
        if goal is None and not knowledge.goals and knowledge.problems:
            self.problems = tuple(as_goals(p) for p in knowledge.problems)
        else:
            self.problems = (as_goals(goal, knowledge.goals),)
        self.problem = 0  # the problem worked on
        self._finished_goals: tuple[Literal, ...] = ()  # of the problems before it
        self.goals: tuple[Literal, ...] = self.problems[0]
        self.goal = self.goals[0]  # the first goal (the only one, as most runs have)
        # (goal text, holds) per goal, in the last cycle's state
        self.goal_status: tuple[tuple[str, bool], ...] = ()
        self.inference = Inference(knowledge.concepts, tol, config.inference_budget,
                                   config.incremental)
        self.executor = Executor(knowledge, tol)
        self.learner = Learner(self.executor, config.learning)
        self.solver = ProblemSolver(
            self.executor, knowledge.concepts, config.solver.variant,
            config.solver.depth_limit, tol, self.learner, domain,
        )
        self.cycle = 0
        self.moves = 0
        self.problem_solving_cycles = 0
        self.done = False
        self.success: bool | None = None
        self.failure_reason = ""
        self.end_cause: EndCause | None = None  # set when the run ends
        self._path: Path = ()
        self._last_action: Action | None = None
        self._last_inst = None
        self._handled = True
        self._started = False
        self._constants: tuple[str, ...] = ()
        self._starts: dict = {}
        self._failures: dict = {}  # action key -> failures so far
        self._failed_in: dict = {}  # banned (index, bindings) -> the state it failed in
        self._belief_texts = BeliefTexts()  # the record's, kept from cycle to cycle

    @property
    def learned_skills(self) -> tuple[Skill, ...]:
        return self.learner.learned

    # -- the cycle ------------------------------------------------------------------------

    def step(self, env: Environment) -> CycleRecord:
        """One cognitive cycle: perceive and infer, take in how the last action went, then
        (unless an action is under way or the run is over) decide and act."""
        self.cycle += 1
        percepts = env.percepts()
        status = env.status()
        pi = PerceptIndex(percepts)
        budget = Budget(self.config.inference_budget)
        self.executor.budget = budget
        bi = self.inference.infer(pi, budget)
        self.solver.observe(percepts)
        events: list[Event] = []
        learned_before = len(self.learned_skills)
        self._lift_bans(percepts)
        waiting = self._action_outcome(status, percepts, events, pi, bi)
        if not self._started:
            self._start(pi, bi, events)
        met = self._report_goals(bi)
        actions: tuple[Action, ...] = ()
        solving = False
        n_before = len(events)
        if self.done or waiting:
            pass
        elif met:
            self.solver.decide(pi, bi, self._path, events)  # pops frames, learns
            if not self._next_problem(events):
                self._finish(True, "", EndCause.GOAL_ACHIEVED)
        else:
            actions = self._act(self.solver.decide(pi, bi, self._path, events), percepts, env,
                                events)
            solving = any(e.kind.decision for e in events[n_before:])
            if solving:
                self.problem_solving_cycles += 1
        impasse = next((e.goal for e in events if e.kind is EventKind.IMPASSE), None) \
            if solving else None
        return self._record(env, percepts, bi, status, actions, events, learned_before,
                            impasse, solving)

    def _action_outcome(self, status, percepts, events: list[Event], pi, bi) -> bool:
        """Take in the world's report on the last action started (once); whether it is
        still under way."""
        if self._handled or status.action != self._last_action:
            return False
        if status.status is Status.SUCCEEDED:
            self._handled = True
            if self._last_action and self.domain.is_move(self._last_action.name):
                self.moves += 1
            events.append(ActionSucceeded(self._last_action.to_sexpr()))
        elif status.status is Status.FAILED:
            self._handled = True
            self._path = ()
            events.append(ActionFailed(self._last_action.to_sexpr(), status.reason))
            self._action_failed(percepts, status.reason, events, pi, bi)
        return status.status is Status.ONGOING

    def _report_goals(self, bi: BeliefIndex) -> bool:
        """:attr:`goal_status` in these beliefs; whether the current problem's goals hold."""
        later = tuple(g for p in self.problems[self.problem + 1:] for g in p)
        ok = {g: holds(g, bi) for g in self._finished_goals + self.goals + later}
        self.goal_status = tuple(dict.fromkeys((literal_text(g), h) for g, h in ok.items()))
        return all(ok[g] for g in self.goals)

    def _act(self, outcome: Outcome, percepts, env: Environment,
             events: list[Event]) -> tuple[Action, ...]:
        """What the solver decided: end the run, go on to the next problem, or start the
        path's actions (none when the path loops)."""
        if outcome.failure is not None:
            failure = outcome.failure
            if self._constants:
                failure = Failure(
                    "goal unsatisfiable: the original problem solver treats the goal's "
                    f"variables ({' '.join(self._constants)}) as constants, and no objects "
                    f"have those names ({failure.text})", EndCause.UNSATISFIABLE_GOAL)
            self._finish(False, failure.text, failure.cause)
        elif outcome.done and not self._next_problem(events):
            self._finish(True, "", EndCause.GOAL_ACHIEVED)
        elif outcome.path and self._looping(percepts, outcome.path[-1], events):
            self._path = ()
        elif outcome.path:
            self._path = outcome.path
            inst = outcome.path[-1]
            actions = self.executor.actions(inst)
            for a in actions:
                env.start(a)
            if actions:
                self._last_action, self._last_inst, self._handled = actions[-1], inst, False
            return actions
        return ()

    def _record(self, env, percepts, bi, status, actions, events, learned_before, impasse,
                solving) -> CycleRecord:
        return CycleRecord(
            cycle=self.cycle,
            sim_time=env.sim_time,
            percepts=tuple((p.type, p.name, p.attrs) for p in percepts),
            beliefs=self._belief_texts(bi),  # kept from cycle to cycle
            goal_stack=self.solver.goal_stack(),
            skill_path=tuple(self._path_steps(self._path)),
            impasse=impasse,
            actions=tuple(a.to_sexpr() for a in actions),
            action_status=ActionReport(status.action.to_sexpr() if status.action else None,
                                       status.status, status.reason),
            events=tuple(events),
            learned=tuple(skill_text(s) for s in self.learned_skills[learned_before:]),
            moves=self.moves,
            problem_solving=solving,
            done=self.done,
            success=self.success,
            failure_reason=self.failure_reason,
        )

    def _action_failed(self, percepts, reason: str, events: list[Event], pi, bi) -> None:
        """A failed action is not retried in the state it failed in (banned until the world
        changes); failing a second time, the solver gives up the binding set it serves for
        another; the same action failing MAX_ACTION_ATTEMPTS times ends the run."""
        inst = self._last_inst
        # the skill on the same objects, whatever coordinates (noise) its bindings hold
        key = (inst.index, tuple((v, x) for v, x in inst.bindings if isinstance(x, str)))
        n = self._failures.get(key, 0) + 1
        self._failures[key] = n
        if n >= MAX_ACTION_ATTEMPTS:
            events.append(RetryLimit(self._last_action.to_sexpr(), n))
            self._finish(False, f"{RETRY_LIMIT} ({MAX_ACTION_ATTEMPTS} attempts): "
                         f"{self._last_action.to_sexpr()}: {reason}", EndCause.ACTION_RETRY_LIMIT)
            return
        if n == MAX_ACTION_ATTEMPTS - 1:
            self.solver.action_failed(pi, bi, reason, events)
        ban = (inst.index, inst.bindings)
        if self.solver.ban(ban):
            self._failed_in[ban] = _attrs(percepts)

    def _lift_bans(self, percepts) -> None:
        """Re-perceive: an action that failed may be tried again once the world has changed
        by more than the tolerance (an object moved, appeared or changed status). Noise
        within the tolerance does not lift a ban: the same spot would fail again."""
        if not self._failed_in:
            return
        now = _attrs(percepts)
        tol = self.tolerance
        for ban, state in list(self._failed_in.items()):
            if _changed(state, now, tol):
                del self._failed_in[ban]
                self.solver.unban(ban)

    def _looping(self, percepts, inst, events: list[Event]) -> bool:
        """The same primitive skill instance started again in the same world state (to the
        millimetre) for the third time: a livelock (e.g. grasp, fail, put back). Ban the
        instance so the solver chooses otherwise."""
        key = (_coarse(percepts), inst.index, inst.bindings)
        n = self._starts.get(key, 0) + 1
        self._starts[key] = n
        if n < MAX_REPEATS:
            return False
        self.solver.ban((inst.index, inst.bindings))
        events.append(Loop(literal_text(inst.goal), n,
                           "same action in the same state again; instance banned"))
        return True

    def _start(self, pi: PerceptIndex, bi: BeliefIndex, events: list[Event]) -> None:
        """Ground or constantize the positive goals' variables as the solver config says
        (a negated goal's variables are universal and stay)."""
        self._started = True
        sc = self.config.solver
        goals = []
        for goal in self.goals:
            if goal.vars() and not goal.negated and sc.grounding != "none":
                grounded, b = ground(goal, self.knowledge.concepts, pi, bi, self.domain,
                                     sc.seed if sc.grounding == "random" else None)
                events.append(Grounded(literal_text(goal), sc.grounding,
                                       tuple((str(k), v) for k, v in b.items()),
                                       literal_text(grounded)))
                goal = grounded
            elif goal.vars() and not goal.negated and self.solver.strategy.constants:
                consts = tuple(str(a) if isinstance(a, Var) else a for a in goal.args)
                self._constants += tuple(str(v) for v in dict.fromkeys(goal.vars()))
                events.append(VariablesAsConstants(
                    literal_text(goal), "the original solver treats goal variables as constants"))
                goal = Literal(goal.pred, consts)
            goals.append(goal)
        self.goals = tuple(goals)
        self.goal = self.goals[0]
        self.solver.reset(self.goals)

    def _next_problem(self, events: list[Event]) -> bool:
        """The current problem holds: start on the next one (next cycle), if any."""
        if self.problem + 1 >= len(self.problems):
            return False
        self.problem += 1
        self._finished_goals += self.goals
        self.goals = self.problems[self.problem]
        self.goal = self.goals[0]
        self._started, self._path = False, ()
        events.append(Problem(self.problem, goals_text(self.goals)))
        return True

    def stop(self, reason: str, cause: EndCause) -> None:
        """End the run unsuccessfully from outside (the runner's cycle limit)."""
        self._finish(False, reason, cause)

    def _finish(self, success: bool, reason: str, cause: EndCause) -> None:
        self.done, self.success, self.failure_reason = True, success, reason
        self.end_cause = cause
        self._path = ()

    def _path_steps(self, path: Path):
        for inst in path:
            yield PathStep(literal_text(inst.goal), inst.index,
                           tuple((str(v), _jsonable(x)) for v, x in inst.bindings))

    def learned_skills_text(self) -> str:
        if not self.learned_skills:
            return ";; no skills learned\n"
        return "(create-skills\n " + "\n\n ".join(skill_text(s) for s in self.learned_skills) + ")\n"


def _attrs(percepts) -> dict:
    return {(p.type, p.name): dict(p.attrs) for p in percepts}


def _changed(then: dict, now: dict, tol: float) -> bool:
    """Whether percepts differ by more than ``tol`` in a number, or in anything else."""
    if then.keys() != now.keys():
        return True
    for key, a in then.items():
        b = now[key]
        if a.keys() != b.keys():
            return True
        for k, v in a.items():
            w = b[k]
            num = isinstance(v, (int, float)) and isinstance(w, (int, float))
            if (abs(v - w) > tol) if num else v != w:
                return True
    return False


def _coarse(percepts) -> tuple:
    return tuple(
        (p.type, p.name, tuple((k, round(v, 3) if isinstance(v, float) else v) for k, v in p.attrs))
        for p in percepts
    )


def _jsonable(x):
    return x if isinstance(x, (str, int, float, bool)) or x is None else repr(x)
