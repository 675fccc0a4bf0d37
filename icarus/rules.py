"""One concept compiled for incremental maintenance (:mod:`icarus.incremental`): its seeded
plans, the solutions kept of it, and the indexes of what each solution depends on."""

from __future__ import annotations

from collections.abc import Callable
from operator import itemgetter

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .joins import needs, tuple_of
from .plans import Plan, plan
from .terms import Concept, Var


class Rule:
    """One concept compiled for maintenance: its plans, its solutions and their indexes.
    A solution is the tuple of its positive variables' values (sorted by name)."""

    def __init__(self, c: Concept, tol: float):
        self.concept, self.tol = c, tol
        pos = sorted({v for p in c.percepts for v in p.vars()}
                     | {v for r in c.relations if not r.negated for v in r.vars()},
                     key=lambda v: v.name)
        self.vars = tuple(pos)
        at = {v: i for i, v in enumerate(pos)}
        self.head = _spec(c.head.args, at)
        self.pids = tuple((p.type, _spec((p.name,), at)[0]) for p in c.percepts)
        # per percept pattern: its type and the attributes it reads (a change of others
        # leaves its matches as they are)
        self.reads = tuple((p.type, frozenset(a for a, _ in p.attrs)) for p in c.percepts)
        self.lits = tuple(r for r in c.relations if not r.negated)
        self.facts = tuple((r.pred, _spec(r.args, at)) for r in self.lits)
        self.negs = tuple(r for r in c.relations if r.negated)
        self.neg_keys = tuple(_neg_key(r, at) for r in self.negs)
        self.watch = watch(self.reads)
        self.preds = frozenset(r.pred for r in c.relations)
        # per percept pattern: (index, type, attributes read, its name if a constant)
        self.patterns = tuple((j, p.type, self.reads[j][1], None if isinstance(p.name, Var)
                               else p.name) for j, p in enumerate(c.percepts))
        # per positive relation: (index, pred, what _matching keeps of its facts)
        self.lit_sigs = tuple((j, r.pred, _signature(r.args)) for j, r in enumerate(self.lits))
        self._head = tuple_of(self.head)
        self.need = needs([p.type for p in c.percepts])
        self._keyfns: tuple = ()  # (index, sol -> key), once the indexes exist
        self.main = self._plan(frozenset(), None)
        self._seeded: dict[tuple[str, int], tuple[Plan, Callable]] = {}
        self.cost = 1  # join rows its full plan took last time
        self.sols: dict[tuple, tuple] = {}  # solution -> head arguments
        self.by_pid: dict[tuple, set[tuple]] = {}
        self.by_fact: dict[tuple, set[tuple]] = {}
        self.by_neg: dict[tuple, set[tuple]] = {}
        self._keyfns = self._key_functions()

    def _plan(self, bound: frozenset[Var], first, widen=False) -> tuple[Plan, Callable]:
        c = self.concept
        pl = _compiled(c, self.tol, bound, first, widen)
        slots = [pl.slots[v] for v in self.vars]
        if len(slots) > 1:
            return pl, itemgetter(*slots)
        return pl, (lambda env, s=slots[0]: (env[s],)) if slots else (lambda env: ())

    def seeded(self, kind: str, j: int, widen: bool) -> tuple[Plan, Callable]:
        """The plan joined from percept pattern ``j`` ("p"), positive relation ``j`` ("l")
        or with negated relation ``j``'s looked-up variables bound ("n"); ``widen``: with
        the range look-ups of :mod:`icarus.bounds`. Built once."""
        key = (kind, j, widen)
        if key not in self._seeded:
            if kind == "p":
                self._seeded[key] = self._plan(frozenset(), self.concept.percepts[j], widen)
            elif kind == "l":
                self._seeded[key] = self._plan(frozenset(), self.lits[j], widen)
            else:
                self._seeded[key] = self._plan(frozenset(self.neg_keys[j][2]), None, widen)
        return self._seeded[key]

    def _key_functions(self) -> tuple:
        """(index, sol -> key) of what a solution depends on (see :meth:`keys`)."""
        out = []
        for j, (ptype, (isvar, x)) in enumerate(self.pids):
            out.append((self.by_pid, _keyed((j, ptype), tuple_of(((True, x),))) if isvar
                        else (lambda sol, k=(j, ptype, x): k)))
        for pred, spec in self.facts:
            out.append((self.by_fact, _keyed((pred,), tuple_of(spec), nested=True)))
        for pred, mask, _, spec in self.neg_keys:
            out.append((self.by_neg, _keyed((pred, mask), tuple_of(spec), nested=True)))
        return tuple(out)

    def keys(self, sol: tuple):
        """What ``sol`` depends on: (index, key) pairs."""
        return [(index, fn(sol)) for index, fn in self._keyfns]

    def add(self, sol: tuple) -> tuple | None:
        """Keep ``sol``: its head, or None when it was kept already."""
        if sol in self.sols:
            return None
        head = self.sols[sol] = self._head(sol)
        for index, fn in self._keyfns:
            key = fn(sol)
            s = index.get(key)
            if s is None:
                index[key] = {sol}
            else:
                s.add(sol)
        return head

    def drop(self, sol: tuple) -> tuple:
        head = self.sols.pop(sol)
        for index, fn in self._keyfns:
            key = fn(sol)
            s = index.get(key)
            if s is not None:
                s.discard(sol)
                if not s:
                    del index[key]
        return head


_PLANS: dict[tuple, Plan] = {}  # (concept, its place, tol, bound, first) -> seeded plan
MAX_PLANS = 4096  # then the cache starts anew


def _compiled(c: Concept, tol: float, bound: frozenset[Var], first, widen: bool) -> Plan:
    """The seeded plan of ``c``'s conditions, compiled once per process for each concept
    (by value and place: a knowledge file loaded again finds the plans of the last load)."""
    key = (c, c.pos, tol, bound, first, widen)
    pl = _PLANS.get(key)
    if pl is None:
        if len(_PLANS) >= MAX_PLANS:
            _PLANS.clear()
        pl = _PLANS[key] = plan(c.percepts, c.relations, c.tests, bound, tol, first, widen)
    return pl


def watch(reads) -> frozenset:
    """The percept changes that concern patterns reading ``reads``: (type, attribute), and
    (type, None) for a percept of the type that came or went."""
    return frozenset({(t, a) for t, attrs in reads for a in attrs} | {(t, None) for t, _ in reads})


def _spec(args, at: dict[Var, int]) -> tuple:
    return tuple((True, at[a]) if isinstance(a, Var) else (False, a) for a in args)


def _keyed(prefix: tuple, of, nested: bool = False):
    """sol -> ``prefix`` followed by what ``of`` takes of it (as one element if ``nested``)."""
    if nested:
        return lambda sol: (*prefix, of(sol))
    return lambda sol: prefix + of(sol)


def _signature(args) -> tuple:
    """(arity, ((position, constant), ...)) of a literal's ``args``."""
    return len(args), tuple((i, a) for i, a in enumerate(args) if not isinstance(a, Var))


def _neg_key(r, at: dict[Var, int]) -> tuple:
    """(pred, mask, variables, spec): a negated relation looks up the beliefs of ``pred``
    agreeing with it at ``mask`` (its constants and positive variables, as planned)."""
    mask = tuple(i for i, a in enumerate(r.args) if not isinstance(a, Var) or a in at)
    spec = _spec(tuple(r.args[i] for i in mask), at)
    return r.pred, mask, frozenset(a for a in r.args if isinstance(a, Var) and a in at), spec
