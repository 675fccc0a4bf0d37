"""The indexes matching reads: percepts by type, name and sorted attribute; beliefs by
predicate, with hash indexes per bound-argument mask (kept up to date from one cycle's
beliefs to the next by :meth:`BeliefIndex.fork` and :meth:`BeliefIndex.apply`)."""

from __future__ import annotations

from bisect import insort
from collections.abc import Mapping, Sequence

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .env import Percept
from .terms import lisp_value


class PerceptIndex:
    """The perceptual buffer of one cycle, indexed by type, name and sorted attributes."""

    def __init__(self, percepts: Sequence[Percept]):
        self.percepts = tuple(percepts)
        # values as the language sees them: None/False -> nil, True -> t (never 1 or 0)
        self.attrs = [{k: lisp_value(v) for k, v in p.attrs} for p in self.percepts]
        self.by_type: dict[str, list[int]] = {}
        self.by_name: dict[tuple[str, str], int] = {}
        for i, p in enumerate(self.percepts):
            self.by_type.setdefault(p.type, []).append(i)
            self.by_name.setdefault((p.type, p.name), i)
        self._sorted: dict[tuple[str, str], tuple[list[float], list[int]]] = {}

    def sorted_attr(self, ptype: str, attr: str) -> tuple[list[float], list[int], list[int]]:
        """Numeric values of ``attr`` sorted, with their percepts; and the percepts whose
        ``attr`` is not a number (range look-ups keep those: their tests decide)."""
        key = (ptype, attr)
        if key not in self._sorted:
            pairs, other = [], []
            for i in self.by_type.get(ptype, ()):
                if attr not in self.attrs[i]:
                    continue
                v = self.attrs[i][attr]
                if isinstance(v, (int, float)) and not isinstance(v, bool):
                    pairs.append((v, i))
                else:
                    other.append(i)
            pairs.sort()
            self._sorted[key] = ([v for v, _ in pairs], [i for _, i in pairs], other)
        return self._sorted[key]


class BeliefIndex:
    """Beliefs by predicate, with hash indexes built on demand per bound-argument mask.

    Indexes of a predicate are dropped when a belief of it is added (during inference);
    afterwards the index is read-only for the rest of the cycle."""

    def __init__(self, beliefs: Mapping[str, set[tuple]] | None = None):
        self.facts: dict[str, set[tuple]] = {k: set(v) for k, v in (beliefs or {}).items()}
        self._idx: dict[str, dict[tuple[int, ...], dict[tuple, list[tuple]]]] = {}
        self._items: list[tuple[str, tuple]] | None = None  # sorted_items, once asked
        # a fork's: the sorted items of the index it forked, and (pred, args) added, removed
        self._base: tuple[list, set, set] | None = None

    def add(self, pred: str, args: tuple) -> bool:
        s = self.facts.get(pred)
        if s is None:
            s = self.facts[pred] = set()
        elif args in s:
            return False
        s.add(args)
        if pred in self._idx:
            del self._idx[pred]
        self._items = self._base = None
        return True

    def fork(self) -> BeliefIndex:
        """A copy sharing this index's belief sets and hash indexes; :meth:`apply` on the
        copy replaces what it changes, so this index never changes."""
        new = BeliefIndex.__new__(BeliefIndex)
        new.facts = dict(self.facts)
        new._idx = {p: dict(m) for p, m in self._idx.items()}
        new._items = self._items
        new._base = None if self._items is None else (self._items, set(), set())
        return new

    def apply(self, pred: str, added: set[tuple], removed: set[tuple]) -> None:
        """Beliefs of ``pred`` added (none held) and removed (all held): its set and hash
        indexes are replaced by updated copies (a :meth:`fork` shares the old ones)."""
        facts = (self.facts.get(pred, set()) - removed) | added
        self._items = None
        if self._base is not None:
            _, plus, minus = self._base
            for f in removed:
                _net((pred, f), plus, minus)
            for f in added:
                _net((pred, f), minus, plus)
        if not facts:  # as a fresh index: no entry for a predicate without beliefs
            self.facts.pop(pred, None)
            self._idx.pop(pred, None)
            return
        self.facts[pred] = facts
        by_mask = self._idx.get(pred)
        if by_mask:
            self._idx[pred] = {m: _updated(idx, m, added, removed) for m, idx in by_mask.items()}

    def holds(self, pred: str, args: tuple) -> bool:
        return args in self.facts.get(pred, ())

    def lookup(self, pred: str, mask: tuple[int, ...], key: tuple) -> Sequence[tuple]:
        facts = self.facts.get(pred)
        if not facts:
            return ()
        by_mask = self._idx.get(pred)
        if by_mask is None:
            by_mask = self._idx[pred] = {}
        idx = by_mask.get(mask)
        if idx is None:
            idx = {}
            for f in sorted(facts, key=_sort_key):
                idx.setdefault(tuple(f[i] for i in mask), []).append(f)
            by_mask[mask] = idx
        return idx.get(key, ())

    def sorted_items(self) -> list[tuple[str, tuple]]:
        """Every belief as (pred, args), in :func:`_sort_key` order (a fork updates the
        order of the index it forked rather than sorting anew)."""
        if self._items is None:
            if self._base is not None and len(self._base[1]) + len(self._base[2]) < 64:
                items, plus, minus = self._base
                items = [x for x in items if x not in minus] if minus else list(items)
                for x in plus:
                    insort(items, x, key=_sort_key)
            else:
                items = sorted(((p, a) for p, s in self.facts.items() for a in s), key=_sort_key)
            self._items, self._base = items, None
        return list(self._items)


def _sort_key(x):
    return repr(x)


def _net(x, undone: set, done: set) -> None:
    """Record the change ``x`` in ``done``, or cancel it against ``undone`` (a belief
    removed then added again, or added then removed, is no change to the base order)."""
    if x in undone:
        undone.discard(x)
    else:
        done.add(x)


def _updated(idx: dict[tuple, list[tuple]], mask: tuple[int, ...], added, removed) -> dict:
    """A copy of the hash index ``idx`` with ``removed`` taken out and ``added`` put in,
    each key's beliefs still in :func:`_sort_key` order (lists of ``idx`` are not touched)."""
    new = dict(idx)
    own: set[tuple] = set()  # keys whose list is this copy's
    for f in removed:
        k = tuple(f[i] for i in mask)
        lst = new[k] if k in own else list(new[k])
        lst.remove(f)
        if lst:
            new[k] = lst
            own.add(k)
        else:
            del new[k]
            own.discard(k)
    for f in added:
        k = tuple(f[i] for i in mask)
        lst = new.get(k)
        if lst is None:
            new[k] = [f]
        else:
            if k not in own:
                lst = new[k] = list(lst)
            insort(lst, f, key=_sort_key)
        own.add(k)
    return new
