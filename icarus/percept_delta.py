"""What changed between two cycles' percepts, and the sorted attribute indexes carried over.

Percepts are told apart by type and name (:mod:`icarus.incremental` infers in full when two
share them); a percept whose attributes differ, in value or in type, changed.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right, insort

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .match import PerceptIndex

MAX_CARRIED = 64  # changed percepts of a type up to which a sorted index is updated, not rebuilt


def percept_changes(prev: PerceptIndex, pi: PerceptIndex) -> tuple[dict, dict]:
    """What changed from ``prev`` to ``pi``: ``gone``, (type, name) -> the attributes that
    changed (None: vanished) of the percepts of ``prev`` that changed or vanished; ``fresh``,
    type -> (index in ``pi``, attributes that changed or None: new) of those changed or
    new. An attribute changes when it differs in value or in type (1, 1.0 and t differ)."""
    gone: dict[tuple, frozenset | None] = {}
    fresh: dict[str, list[tuple[int, frozenset | None]]] = {}
    old, by_name = prev.percepts, prev.by_name
    added = 0
    for i, p in enumerate(pi.percepts):
        j = by_name.get((p.type, p.name))
        if j is None:
            added += 1
            change = None
        else:
            q = old[j]
            if q is p or (q.attrs == p.attrs and all(
                    type(a) is type(b) for (_, a), (_, b) in zip(q.attrs, p.attrs, strict=True))):
                continue
            change = gone[(p.type, p.name)] = _changed_attrs(q.attrs, p.attrs)
        fresh.setdefault(p.type, []).append((i, change))
    if len(pi.percepts) - added < len(old):  # some vanished
        gone.update((k, None) for k in by_name if k not in pi.by_name)
    return gone, fresh


def _changed_attrs(a, b) -> frozenset:
    """The attributes whose value (the last given, as indexed) or type differs."""
    da, db = dict(a), dict(b)
    return frozenset(k for k in da.keys() | db.keys()
                     if k not in da or k not in db or da[k] != db[k]
                     or type(da[k]) is not type(db[k]))


def inherit_sorted(prev: PerceptIndex, pi: PerceptIndex, fresh: dict) -> None:
    """Give ``pi`` the sorted attribute indexes ``prev`` built, updated for the percepts
    that changed (``fresh``, as :func:`percept_changes` gives it), when both list the same
    percepts in the same order (their indexes are the same); the others ``pi`` builds
    when asked (:meth:`~icarus.match.PerceptIndex.sorted_attr`)."""
    if prev.by_name != pi.by_name:  # (type, name) -> index: the same order
        return
    for key, entry in prev._sorted.items():
        ptype, attr = key
        moved = [i for i, ch in fresh.get(ptype, ()) if attr in ch]
        if not moved:
            pi._sorted[key] = entry  # read only: shared
        elif len(moved) <= MAX_CARRIED:
            entry = _carried(entry, moved, attr, prev.attrs, pi.attrs)
            if entry is not None:
                pi._sorted[key] = entry


def _carried(entry, moved: list[int], attr: str, old_attrs, new_attrs):
    """``entry`` (values, their percepts, the non-numbers) with the ``moved`` percepts'
    values of ``attr`` updated, in the order a fresh sort gives; None if a value is NaN."""
    vals, idx, other = list(entry[0]), list(entry[1]), list(entry[2])
    for i in moved:
        for attrs, put in ((old_attrs[i], False), (new_attrs[i], True)):
            if attr not in attrs:
                continue
            v = attrs[attr]
            if not isinstance(v, (int, float)) or isinstance(v, bool):
                if put:
                    insort(other, i)
                else:
                    other.remove(i)
                continue
            if v != v:  # NaN: no order to keep
                return None
            lo, hi = bisect_left(vals, v), bisect_right(vals, v)
            at = bisect_left(idx, i, lo, hi)  # pairs sort by (value, index)
            if put:
                vals.insert(at, v)
                idx.insert(at, i)
            else:
                del vals[at], idx[at]
    return vals, idx, other
