"""What the symbolic worlds of domains/ share: one action per cycle, dispatched by name.

A world subclasses :class:`SymbolicWorld`, fills :attr:`ARITY` (action name -> number of
arguments) and implements ``_do(name, args) -> reason`` (``""`` = done); it provides
``percepts()``. The rest of :class:`icarus.env.Environment` is here: ``start`` (an unknown
name raises :class:`icarus.errors.ActionError`, a wrong argument count or a refused action
is a FAILED status with its reason); ``status``, ``advance`` and ``sim_time`` come from
:class:`domains.stepworld.StepWorld`.
"""

from __future__ import annotations

from domains.stepworld import StepWorld
from icarus.env import Action
from icarus.errors import ActionError

CYCLE_TIME = 1.0  # [s] of simulated time per cognitive cycle


class SymbolicWorld(StepWorld):
    ARITY: dict[str, int] = {}

    def __init__(self, cycle_time: float = CYCLE_TIME):
        self.cycle_time = float(cycle_time)
        self.actions_done: list[str] = []  # the actions that succeeded, in order

    @classmethod
    def action_names(cls) -> tuple[str, ...]:
        return tuple(cls.ARITY)

    def _do(self, name: str, args: tuple) -> str:
        raise NotImplementedError

    def start(self, action: Action) -> None:
        n = self.ARITY.get(action.name)
        if n is None:
            raise ActionError(action.name, tuple(self.ARITY))
        if len(action.args) != n:
            reason = f"{action.name} takes {n} argument(s), got {len(action.args)}"
        else:
            reason = self._do(action.name, tuple(action.args))
        if not reason:
            self.actions_done.append(action.to_sexpr())
        self._finished(action, reason)
