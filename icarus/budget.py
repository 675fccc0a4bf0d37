"""The work one cognitive cycle's matching may do: a budget of join rows.

Every candidate a plan step tries costs 1 (a look-up by a bound name yields at most one row
per row before it, so only look-ups by type, by range and of beliefs are charged); every
solution a plan emits costs :data:`SOLUTION_COST` (solutions are held in memory until their
concept is done). Work is counted, never timed, so running out is deterministic. The shipped
knowledge spends about 4e5 rows a cycle on 1000 touching blocks (3e4 on 100); a combinatorial
concept (six free block patterns on 100 blocks: 1e12 rows) runs out in about a second,
holding at most 1e6 solutions. Incremental inference (:mod:`icarus.incremental`) charges
the joins it does: a cycle where one percept changed spends a small part of a full one's
rows, a cycle where none changed spends none.
"""

from __future__ import annotations

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .errors import IcarusError

DEFAULT_BUDGET = 10_000_000  # join rows per cycle
SOLUTION_COST = 10  # rows charged per solution


class Budget:
    """The join work allowed in one cognitive cycle: ``limit`` rows, ``spent`` so far.
    Shared by every match of the cycle (inference and skill matching)."""

    __slots__ = ("limit", "spent")

    def __init__(self, limit: int = DEFAULT_BUDGET):
        if isinstance(limit, bool) or not isinstance(limit, int) or limit < 1:
            raise ValueError(
                f"inference_budget must be a positive whole number of join rows, got {limit!r}")
        self.limit = limit
        self.spent = 0


class OverBudget(IcarusError):
    """A match ran out of its cycle's :class:`Budget`; callers say what was being matched."""


def charge(budget: Budget, rows: int = 1) -> None:
    """Spend ``rows`` of ``budget`` (a binding search's work, :mod:`icarus.bindings`):
    :class:`OverBudget` once it is exceeded."""
    budget.spent += rows
    if budget.spent > budget.limit:
        raise OverBudget(f"join budget of {budget.limit} rows per cycle exhausted")


class InferenceBudgetError(IcarusError):
    """One cycle's matching explored more join rows than its budget allows."""


def budget_error(what: str, pos, budget: Budget, beliefs: int | None = None) -> InferenceBudgetError:
    """The error for running out of ``budget`` while matching ``what`` (defined at ``pos``)."""
    where = f"{pos}: " if pos else ""
    made = f", {beliefs} beliefs inferred so far" if beliefs is not None else ""
    return InferenceBudgetError(
        f"{where}inference budget exhausted while matching {what}: more than {budget.limit} "
        f"join rows in one cycle (a solution counts {SOLUTION_COST}){made}; its patterns "
        "join too many combinations (constrain them by relations or tests on bound variables), "
        f"or raise the budget (config key inference_budget, AgentConfig.inference_budget; "
        f"default {DEFAULT_BUDGET})"
    )
